"""A run's seeds rolled out one by one against all together (:func:`hnnbook.models.inference.stack`),
interleaved: what stacking buys the test-orbit rollouts, and the batch where it stops paying
(:data:`hnnbook.models.inference.STACK_ROWS`).

Usage: ``python benchmarks/speed/stacked.py [--repeats 7] [--steps 200] [--out DIR]``, or
``python benchmarks/speed/stacked.py --experiments pendulum henon_heiles [--repeats 2]``

Each row is ``--steps`` RK4 steps of ``N`` orbits under each of five seeds' models of one kind
(the pendulum ladder's kinds with a NumPy field, at their configured widths, initialised from
seeds 0-4), one torch thread and one BLAS thread: ``apart`` rolls each seed out by itself through
:meth:`HeldOut.score`'s path (``integrate`` on the model's :class:`FastField`), ``together`` rolls
the five out as one batch of ``5 N`` rows through their :class:`StackedField`. ``apart /
together`` is the median of the rounds' ratios, above 1 where stacking is faster; the last column
says whether the two gave the same bits (they must: ``tests/test_skeleton.py`` holds them to it).
``N`` = 15 is the test orbits', 1,000 a fresh set's. Writes ``<out>/stacked.jsonl`` and
``<out>/machine.json``.

With ``--experiments``, each named experiment is evaluated whole (``Experiment.run`` into a scratch
store holding the store's models, at the current inference revision), with stacking off
(``STACK_ROWS = 0``) and on, in turn, ``--repeats`` times: the seconds of each and whether every
array came out the same (``stacked_experiments.jsonl``).
"""

from __future__ import annotations

import functools
import json

import _common
import numpy as np
import torch

from hnnbook import config as C
from hnnbook import host, integrators, models
from hnnbook.models import inference

SEEDS = 5
BATCHES = (15, 64, 256, 1000)


def _roll(fields, x0, steps: int) -> list[torch.Tensor]:
    """``steps`` RK4 steps from ``x0`` under each of ``fields``."""
    return [integrators.integrate(f, x0, dt=0.01, n_steps=steps, method=integrators.RK4_METHOD).states for f in fields]


def experiments(names: list[str], repeats: int, out) -> None:
    """Each experiment evaluated whole with stacking off and on, in turn (module docstring)."""
    import statistics
    import time

    from hnnbook import reproduction
    from hnnbook.experiments import registry

    rows = []
    for name in names:
        exp = registry.get(name)
        per, arrays = {0: [], inference.STACK_ROWS: []}, {}
        for _ in range(repeats):
            for rows_max in per:
                with reproduction.scratch_store() as scratch:
                    inference.STACK_ROWS, keep = rows_max, inference.STACK_ROWS
                    try:
                        t = time.perf_counter()
                        arrays[rows_max] = exp.run(exp.preset(), root=scratch, progress=False).arrays
                        per[rows_max].append(time.perf_counter() - t)
                    finally:
                        inference.STACK_ROWS = keep
        a, b = arrays.values()
        same = a.keys() == b.keys() and all(np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind in "fc") for k in a)
        apart, together = (statistics.median(v) for v in per.values())
        rows.append({"name": name, "apart_s": per[0], "together_s": per[inference.STACK_ROWS],
                     "apart_over_together": apart / together, "same_bits": bool(same)})
        print(f"{name:<22} apart {apart:7.1f} s   together {together:7.1f} s   {apart / together:5.2f}×   "
              f"same bits: {same}   (rounds: {per[0]} / {per[inference.STACK_ROWS]})", flush=True)
    out.mkdir(parents=True, exist_ok=True)
    _common.write_rows(out / "stacked_experiments.jsonl", rows, partial=True)


def main() -> None:
    ap = _common.parser(__doc__, 7)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--experiments", nargs="+")
    args = ap.parse_args()
    _common.one_thread()
    if args.experiments:
        return experiments(args.experiments, args.repeats, args.out)
    cfg = C.ladder("pendulum")
    rows = []
    print(f"{'model':<14} {'N':>5} {'apart':>10} {'together':>10} {'apart / together [IQR]':>24} {'same bits':>10}")
    for m in cfg.models:
        ms = [models.build(m, 1, generator=torch.Generator().manual_seed(s), dt=cfg.data.dt) for s in range(SEEDS)]
        if inference.stack(ms) is None:
            continue
        for N in BATCHES:
            x0 = torch.from_numpy(np.random.default_rng(N).standard_normal((N, 2)) * 0.5)
            steps = max(args.steps * 15 // N, 4)
            apart = functools.partial(_roll, [models.fast(m) for m in ms], x0, steps)
            together = functools.partial(_roll, [inference.stack(ms)], x0.repeat(SEEDS, 1), steps)
            per = _common.interleaved({"before": apart, "now": together}, args.repeats, 1)
            a, (t,) = apart(), together()
            same = all(torch.equal(t[:, s * N:(s + 1) * N], a[s]) for s in range(SEEDS))
            r = _common.speedup(per)
            step = 1e6 / steps
            rows.append({"name": f"{m.kind}/{N}", "kind": m.kind, "rows_per_model": N, "seeds": SEEDS, "steps": steps,
                         "apart_us_per_step": r["before_s"] * step, "together_us_per_step": r["now_s"] * step,
                         "apart_over_together": r["speedup"], "iqr": r["speedup_iqr"], "same_bits": same})
            print(f"{m.kind:<14} {N:>5} {r['before_s'] * step:>8.0f}µs {r['now_s'] * step:>8.0f}µs "
                  f"{r['speedup']:>10.2f}× [{r['speedup_iqr'][0]:.2f}, {r['speedup_iqr'][1]:.2f}] {str(same):>10}")
    args.out.mkdir(parents=True, exist_ok=True)
    _common.write_rows(args.out / "stacked.jsonl", rows, partial=False)
    (args.out / "machine.json").write_text(json.dumps(host.describe(), indent=1) + "\n")
    print(f"per step of all {SEEDS} seeds' rollouts; wrote {args.out / 'stacked.jsonl'}")


if __name__ == "__main__":
    main()
