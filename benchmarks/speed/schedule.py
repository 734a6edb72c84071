"""Whether the order in which ``reproduce`` starts its trainings costs wall time on 2 cores.

Usage: ``python benchmarks/speed/schedule.py [--workers 2] [--out benchmarks/speed/results/<cpu>_<date>]``

A cold ``reproduce`` hands every training of every stored experiment to a pool of workers in the
order of ``runner.queued_jobs`` (its rough cost model, longest first). This replays that queue with
each training's duration as its sidecar recorded it (CPU seconds on one core, so a replay, not a
measurement of the pool) and compares the makespan with two bounds: the ideal (total / workers)
and the true longest-first order. If the three agree, the workers' imbalance at the end of the queue
is not where a cold ``reproduce`` loses time. Nothing is trained or timed. Writes
``<out>/schedule.json``.
"""

from __future__ import annotations

import json

import _common  # benchmarks/_common.py

from hnnbook import runner, store
from hnnbook.experiments import registry


def makespan(order: list, seconds: dict, workers: int) -> float:
    """Wall seconds of a greedy pool that starts each job of ``order`` on the first free worker."""
    free = [0.0] * workers
    for j in order:
        i = min(range(workers), key=free.__getitem__)
        free[i] += seconds[j]
    return max(free)


def main() -> None:
    ap = _common.parser(__doc__, 1)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    jobs = runner.queued_jobs(list(registry.EXPERIMENTS))  # reproduce's cold queue, in its order
    seconds, missing = {}, []
    for j in jobs:
        side = store.sidecar_path(j.location()[0])
        if side.exists():
            seconds[j] = json.loads(side.read_text())["train_seconds"]
        else:
            missing.append(j.label)
    jobs = [j for j in jobs if j in seconds]
    total = sum(seconds.values())
    out = {"trainings": len(jobs), "missing": missing, "workers": args.workers, "cpu_min": total / 60,
           "ideal_min": total / args.workers / 60,
           "reproduce_order_min": makespan(jobs, seconds, args.workers) / 60,
           "longest_first_min": makespan(sorted(jobs, key=seconds.get, reverse=True), seconds, args.workers) / 60}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "schedule.json").write_text(json.dumps(out, indent=1) + "\n")
    print(f"{len(jobs)} trainings, {total / 60:.1f} CPU-min ({len(missing)} not stored); on {args.workers} workers: "
          f"ideal {out['ideal_min']:.1f} min, reproduce's order {out['reproduce_order_min']:.1f} min, "
          f"longest first {out['longest_first_min']:.1f} min")


if __name__ == "__main__":
    main()
