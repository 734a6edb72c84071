"""The floor under ``verify --reevaluate``: the matrix products of the two ensembles' rollouts.

Usage: ``python benchmarks/speed/reevaluate_floor.py [--repeats 7] [--out DIR]``

The ensembles (``data_draws``, ``kepler_draws``) roll every model of every draw out over its test
orbits and its fresh set with RK4, four field evaluations a step. A field evaluation of a batch
of B orbits costs at least its matrix products: for each layer ``(in, out)`` of the network a
``(B, in) @ (in, out)`` product, and for the HNN the same again for its input gradient (the
backward pass through the same layers). This times those products for the ensembles' shapes
(one thread, float64, the batch of a fresh set), multiplies by the steps, evaluations, models,
seeds and draws, and prints the wall time those products alone take on one core and spread over
the machine's cores: a floor no batching or scheduling of the rollouts can go under (tanh, the
RK4 combinations and the metrics come on top). Beside it, one whole evaluation of each model's
NumPy field at inference revision 1 (the stored draws' revision: ``np.tanh``), and ``np.tanh``
alone over its hidden units: what the evaluation that the bit check must repeat costs, products
and ``tanh`` together. Writes ``<out>/reevaluate_floor.json``.
"""

from __future__ import annotations

import json
import os
import statistics
import time

import _common
import numpy as np

from hnnbook import config as C
from hnnbook import systems


def product_seconds(batch: int, layers: list[tuple[int, int]], repeats: int) -> float:
    """Median seconds of one pass of ``(batch, in) @ (in, out)`` over ``layers``."""
    rng = np.random.default_rng(0)
    xs = [rng.standard_normal((batch, i)) for i, _ in layers]
    ws = [rng.standard_normal((i, o)) for i, o in layers]
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(20):
            for x, w in zip(xs, ws, strict=True):
                x @ w
        times.append((time.perf_counter() - t) / 20)
    return statistics.median(times)


def field_seconds(m_cfg, dim: int, batch: int, repeats: int) -> tuple[float, float]:
    """Median seconds of one NumPy inference-field evaluation of a ``batch`` of states at revision
    1 (``np.tanh``, the revision of the stored draws' results), for the model of ``m_cfg``
    initialised from seed 0; and of ``np.tanh`` alone over its hidden units (``batch`` rows)."""
    import torch

    from hnnbook import models
    from hnnbook.models import inference

    model = models.build(m_cfg, dim, generator=torch.Generator().manual_seed(0))
    with inference.at_revision(1):
        field = models.fast(model)
    x = np.random.default_rng(0).standard_normal((batch, 2 * dim)) * 0.5
    h = np.random.default_rng(1).standard_normal((batch, sum(m_cfg.sizes)))
    times = {"field": [], "tanh": []}
    for _ in range(repeats):
        for k, f in (("field", lambda: field.field_numpy(x)), ("tanh", lambda: np.tanh(h, out=h))):
            t = time.perf_counter()
            for _ in range(20):
                f()
            times[k].append((time.perf_counter() - t) / 20)
    return statistics.median(times["field"]), statistics.median(times["tanh"])


def main() -> None:
    ap = _common.parser(__doc__, 7)
    args = ap.parse_args()
    _common.one_thread()
    rows, total, field_total = [], 0.0, 0.0
    for label, cfg in (("data_draws", C.data_draws()), ("kepler_draws", C.kepler_draws())):
        e = cfg.experiment
        dim = systems.get(e.data.system).dim
        steps = round(e.t_max / e.data.dt)
        batch = cfg.fresh  # the fresh set (the test orbits, rolled out apart, are a few more)
        for m in e.models:
            sizes = (2 * dim, *m.sizes, 1 if m.kind == "hnn" else 2 * dim)
            layers = list(zip(sizes[:-1], sizes[1:], strict=True))
            passes = 2 if m.kind == "hnn" else 1  # the HNN's input gradient runs the layers backwards
            per_eval = product_seconds(batch, layers, args.repeats) * passes
            field_s, tanh_s = field_seconds(m, dim, batch, args.repeats)
            rollouts = len(cfg.data_seeds) * len(e.seeds)
            seconds = per_eval * 4 * steps * rollouts
            total += seconds
            field_total += field_s * 4 * steps * rollouts
            rows.append({"ensemble": label, "kind": m.kind, "sizes": list(sizes),
                         "batch": batch, "steps": steps, "rollouts": rollouts, "eval_s": per_eval,
                         "products_s": seconds, "field_eval_rev1_s": field_s, "np_tanh_s": tanh_s})
            print(f"{label:12s} {m.kind:4s} {rollouts} rollouts × {steps} steps × 4 evals × {per_eval * 1e6:7.1f} µs "
                  f"= {seconds / 60:5.1f} min on one core; the whole field at revision 1 {field_s * 1e6:7.1f} µs "
                  f"(np.tanh of its hidden units {tanh_s * 1e6:6.1f} µs)", flush=True)
    cores = os.cpu_count() or 1
    print(f"the ensembles' matrix products alone: {total / 60:.1f} min on one core, {total / 60 / cores:.1f} min "
          f"on {cores} cores (a floor: tanh, RK4's sums and the metrics come on top); their whole field evaluations at "
          f"revision 1: {field_total / 60:.1f} min on one core, {field_total / 60 / cores:.1f} min on {cores} cores")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "reevaluate_floor.json").write_text(json.dumps({"rows": rows, "one_core_s": total, "fields_rev1_one_core_s": field_total,
                                                                "cores": cores},
                                                               indent=1) + "\n")


if __name__ == "__main__":
    main()
