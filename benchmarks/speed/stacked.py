"""A run's seeds rolled out one by one against all together (:func:`hnnbook.models.inference.stack`),
interleaved: what stacking buys the test-orbit rollouts, and the batch where it stops paying
(:data:`hnnbook.models.inference.STACK_ROWS`).

Usage: ``python benchmarks/speed/stacked.py [--repeats 7] [--steps 200] [--out DIR]``, or
``python benchmarks/speed/stacked.py --experiments pendulum henon_heiles [--repeats 2] [--against revision3]``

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
store holding the store's models) two ways in turn, ``--repeats`` times: with ``--against
stacking`` (the default, at the current inference revision) with stacking off (``STACK_ROWS =
0``) and on; with ``--against revision3`` at inference revision 3 and 4 (the SympNets' maps by
torch and by NumPy). It prints the seconds of each, how many arrays differ and by how much
(``stacked_experiments.jsonl``).
"""

from __future__ import annotations

import contextlib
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


@contextlib.contextmanager
def _stack_rows(n: int):
    """Inside the block, :data:`hnnbook.models.inference.STACK_ROWS` is ``n`` (0: nothing stacks)."""
    keep, inference.STACK_ROWS = inference.STACK_ROWS, n
    try:
        yield
    finally:
        inference.STACK_ROWS = keep


#: What ``--experiments`` compares, ``--against`` it: (before, now) as (label, context) pairs.
AGAINST = {"stacking": (("apart", lambda: _stack_rows(0)), ("together", contextlib.nullcontext)),
           "revision3": (("revision 3", lambda: inference.at_revision(3)),
                         ("revision 4", lambda: inference.at_revision(4)))}


def experiments(names: list[str], repeats: int, out, against: str) -> None:
    """Each experiment evaluated whole both ways of ``AGAINST[against]``, in turn (module docstring)."""
    import statistics
    import time

    from hnnbook import reproduction
    from hnnbook.experiments import registry

    rows = []
    for name in names:
        exp = registry.get(name)
        sides = AGAINST[against]
        per, arrays = {label: [] for label, _ in sides}, {}
        for _ in range(repeats):
            for label, context in sides:
                with reproduction.scratch_store() as scratch, context():
                    t = time.perf_counter()
                    arrays[label] = exp.run(exp.preset(), root=scratch, progress=False).arrays
                    per[label].append(time.perf_counter() - t)
        a, b = arrays.values()
        differ = reproduction.differing(a, b)
        rel = reproduction._largest_difference(a, b, differ)[0] if differ else 0.0
        before, now = (statistics.median(v) for v in per.values())
        rows.append({"name": f"{name}/{against}", "experiment": name, "against": against, "before_s": per[sides[0][0]],
                     "now_s": per[sides[1][0]], "before_over_now": before / now, "arrays_differ": len(differ),
                     "max_relative_difference": rel})
        print(f"{name:<22} {sides[0][0]} {before:7.1f} s   {sides[1][0]} {now:7.1f} s   {before / now:5.2f}×   "
              f"{len(differ)} of {len(a)} arrays differ, at most {rel:.1e} relative   (rounds: {per})", flush=True)
    out.mkdir(parents=True, exist_ok=True)
    _common.write_rows(out / "stacked_experiments.jsonl", rows, partial=True)


def main() -> None:
    ap = _common.parser(__doc__, 7)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--experiments", nargs="+")
    ap.add_argument("--against", choices=sorted(AGAINST), default="stacking")
    args = ap.parse_args()
    _common.one_thread()
    if args.experiments:
        return experiments(args.experiments, args.repeats, args.out, args.against)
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
