"""The floor under ``verify --reevaluate``: the matrix products of every fresh-set rollout.

Usage: ``python benchmarks/speed/reevaluate_floor.py [--repeats 7] [--out DIR]``

Four experiments score every model on a fresh set of 1,000 initial conditions as well as on
their test orbits (those of ``Experiment.fresh_axis``: ``data_draws``, ``kepler_draws``,
``roundoff``, ``ladder_pendulum``), each rolled out with RK4, four field evaluations a step. A
field evaluation of a batch of B orbits costs at least its matrix products: for each linear layer
``(in, out)`` between two hidden layers a ``(B, in) @ (in, out)`` product (the thin layers from and
to the state are left out, so this stays a lower bound), and for a kind whose field is the
input gradient of a scalar (the HNN, the separable HNN) the same again for that gradient (the
backward pass through the same layers). This times those products at each model's shapes (one
thread, float64, the fresh set's batch), multiplies by the steps, evaluations, models, seeds and
members, and prints the wall time those products alone take on one core and spread over the
machine's cores: a floor no batching or scheduling of the rollouts can go under (tanh, the RK4
combinations, the metrics and every experiment's test orbits come on top). Beside it, one whole
evaluation of each model's NumPy field at the inference revision that computed the stored
result (the one the bit check repeats; revision 1's ``np.tanh`` for most), and ``np.tanh`` alone
over its hidden units. Writes ``<out>/reevaluate_floor.json``.
"""

from __future__ import annotations

import functools
import json
import os
import statistics

import _common
import numpy as np

from hnnbook import systems


@functools.cache
def product_seconds(batch: int, n_in: int, n_out: int, repeats: int) -> float:
    """Seconds of one ``(batch, n_in) @ (n_in, n_out)`` product into a preallocated output (as the
    fields' workspaces do): the fastest of ``repeats`` rounds of 50, a floor being the least the
    machine took. Each shape is timed once, so models that share it share one figure."""
    rng = np.random.default_rng(0)
    x, w, out = rng.standard_normal((batch, n_in)), rng.standard_normal((n_in, n_out)), np.empty((batch, n_out))
    return min(_common.interleaved({"product": lambda: np.matmul(x, w, out=out)}, repeats, 50)["product"])


def field_seconds(m_cfg, dim: int, batch: int, repeats: int, revision: int) -> tuple[float, float]:
    """Median seconds of one NumPy inference-field evaluation of a ``batch`` of states at inference
    ``revision``, for the model of ``m_cfg`` initialised from seed 0; and of ``np.tanh`` alone over
    its hidden units (``batch`` rows)."""
    import torch

    from hnnbook import models
    from hnnbook.models import inference

    model = models.build(m_cfg, dim, generator=torch.Generator().manual_seed(0))
    with inference.at_revision(revision):
        field = models.fast(model)
    x = np.random.default_rng(0).standard_normal((batch, 2 * dim)) * 0.5
    h = np.random.default_rng(1).standard_normal((batch, sum(m_cfg.sizes) * (2 if m_cfg.kind == "separable_hnn" else 1)))
    times = _common.interleaved({"field": lambda: field.field_numpy(x), "tanh": lambda: np.tanh(h, out=h)}, repeats, 20)
    return statistics.median(times["field"]), statistics.median(times["tanh"])


#: The kinds whose field is the input gradient of a scalar network: their products run twice.
GRADIENT_KINDS = {"hnn", "separable_hnn"}
#: The kinds whose field is the network's output (or its output rearranged): their products run once.
FORWARD_KINDS = {"mlp", "second_order", "newtonian"}


def fresh_rollouts(name: str) -> tuple[object, int, int, int] | None:
    """An experiment's base config, its fresh set's size, its steps, and how many fresh-set rollouts
    each of its model kinds makes (members x seeds); None where it scores no fresh set (a ladder
    on a system outside ``LADDER_FRESH``)."""
    from hnnbook.experiments import registry
    from hnnbook.experiments.baselines import LADDER_FRESH

    cfg = registry.get(name).preset()
    if hasattr(cfg, "data_seeds"):  # a data-draw ensemble
        exp, batch, members = cfg.experiment, cfg.fresh, len(cfg.data_seeds)
    elif hasattr(cfg, "engines"):  # the round-off ensemble
        exp, batch, members = cfg.experiment, cfg.fresh, len(cfg.engines)
    elif cfg.data.system in LADDER_FRESH:  # a ladder
        exp, batch, members = cfg, LADDER_FRESH[cfg.data.system], 1
    else:
        return None
    return exp, batch, round(exp.t_max / exp.data.dt), members * len(exp.seeds)


def stored_revision(name: str) -> int:
    """The inference revision that computed ``name``'s stored result (what the bit check repeats)."""
    from hnnbook import store
    from hnnbook.experiments import registry
    from hnnbook.models import inference

    exp = registry.get(name)
    path, _ = exp.location(exp.preset())
    return inference.stored_revision(store.read_json(store.stored_sidecar(path)))


def main() -> None:
    import torch

    from hnnbook import models
    from hnnbook.experiments import registry

    ap = _common.parser(__doc__, 7)
    args = ap.parse_args()
    _common.one_thread()
    rows, total, field_total = [], 0.0, 0.0
    for name in sorted(n for n in registry.EXPERIMENTS if registry.get(n).fresh_axis is not None):
        if (got := fresh_rollouts(name)) is None:
            continue
        e, batch, steps, rollouts = got
        dim = systems.get(e.data.system).dim
        revision = stored_revision(name)
        for m in e.models:
            if m.kind not in GRADIENT_KINDS | FORWARD_KINDS:
                raise SystemExit(f"{name}: model kind {m.kind!r} has no product count here (GRADIENT_KINDS, FORWARD_KINDS)")
            net = models.build(m, dim, generator=torch.Generator().manual_seed(0))
            # the hidden-to-hidden layers alone: the thin first and last (from or to the state, or
            # to the scalar H) are cheap in flops and done in other ways than a BLAS product
            layers = [(mod.in_features, mod.out_features) for mod in net.modules()
                      if isinstance(mod, torch.nn.Linear) and min(mod.in_features, mod.out_features) > 2 * dim]
            passes = 2 if m.kind in GRADIENT_KINDS else 1
            per_eval = sum(product_seconds(batch, i, o, args.repeats) for i, o in layers) * passes
            field_s, tanh_s = field_seconds(m, dim, batch, args.repeats, revision)
            seconds = per_eval * 4 * steps * rollouts
            total += seconds
            field_total += field_s * 4 * steps * rollouts
            rows.append({"experiment": name, "kind": m.kind, "layers": layers, "batch": batch, "steps": steps,
                         "rollouts": rollouts, "eval_s": per_eval, "products_s": seconds, "revision": revision,
                         "field_eval_s": field_s, "field_s": field_s * 4 * steps * rollouts, "np_tanh_s": tanh_s})
            print(f"{name:15s} {m.kind:13s} {rollouts:2d} rollouts × {steps} steps × 4 evals × {per_eval * 1e6:6.1f} µs "
                  f"= {seconds / 60:5.1f} min on one core; its whole field at revision {revision} {field_s * 1e6:6.1f} µs "
                  f"(np.tanh of its hidden units {tanh_s * 1e6:5.1f} µs)", flush=True)
    cores = os.cpu_count() or 1
    print(f"the fresh sets' matrix products alone: {total / 60:.1f} min on one core, {total / 60 / cores:.1f} min "
          f"on {cores} cores (a floor: tanh, RK4's sums, the metrics and the test orbits come on top); their whole field "
          f"evaluations at the stored revisions: {field_total / 60:.1f} min on one core, {field_total / 60 / cores:.1f} "
          f"min on {cores} cores")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "reevaluate_floor.json").write_text(json.dumps({"rows": rows, "one_core_s": total,
                                                                "fields_one_core_s": field_total, "cores": cores},
                                                               indent=1) + "\n")


if __name__ == "__main__":
    main()
