"""Command line: ``python -m hnnbook reproduce [EXPERIMENT ...] [--jobs N]``.

``reproduce`` regenerates the committed artifacts of the named experiments (all by default):
independent trainings run in a local process pool (one torch thread each, so results are
bit-identical to a serial run), with a progress bar of models done / total and time left;
models already in the store are not retrained. Then each experiment is evaluated and its
results written to the store. Bad arguments exit with code 2 and one readable line.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import multiprocessing as mp
import os
import sys
import time

from tqdm import tqdm

from hnnbook import experiments


def _run(job) -> tuple[str, float]:
    t0 = time.perf_counter()
    job.run()
    return job.label, time.perf_counter() - t0


def _cost(job) -> float:
    """Rough relative cost, to start the longest trainings first."""
    n = job.train.n_train_trajectories or job.data.split_counts[0]
    return n * job.train.epochs * (1.8 if job.model.kind != "mlp" else 1.0)


def reproduce(names: list[str], n_jobs: int) -> None:
    todo, seen = [], set()
    for name in names:
        preset, jobs, _ = experiments.EXPERIMENTS[name]
        for j in jobs(preset()):
            if j not in seen and not j.done():
                seen.add(j)
                todo.append(j)
    todo.sort(key=_cost, reverse=True)
    if todo:
        with tqdm(total=len(todo), desc="training", unit="model", file=sys.stderr) as bar:
            if n_jobs == 1:
                for j in todo:
                    _run(j)
                    bar.update()
            else:
                with cf.ProcessPoolExecutor(n_jobs, mp_context=mp.get_context("spawn")) as pool:
                    for fut in cf.as_completed([pool.submit(_run, j) for j in todo]):
                        label, secs = fut.result()
                        bar.set_postfix_str(f"{label} {secs:.0f}s")
                        bar.update()
    for name in tqdm(names, desc="evaluating", unit="experiment", file=sys.stderr):
        preset, _, run = experiments.EXPERIMENTS[name]
        run(preset())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hnnbook", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="regenerate the committed artifacts")
    rep.add_argument("experiments", nargs="*", metavar="EXPERIMENT",
                     help=f"any of {', '.join(experiments.EXPERIMENTS)} (default: all)")
    rep.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel trainings (default: cores)")
    args = parser.parse_args(argv)
    if args.command == "reproduce":
        names = args.experiments or list(experiments.EXPERIMENTS)
        bad = [n for n in names if n not in experiments.EXPERIMENTS]
        if bad:
            parser.error(f"unknown experiment {bad[0]!r}: allowed {', '.join(experiments.EXPERIMENTS)}")
        if args.jobs < 1:
            parser.error(f"--jobs={args.jobs} is invalid: allowed an integer >= 1")
        reproduce(names, args.jobs)
    return 0

