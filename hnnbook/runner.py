"""Regenerating the store: the trainings an experiment needs, run serially, in a local process pool
or on a Dask cluster, then each experiment evaluated (what ``python -m hnnbook reproduce`` does;
:mod:`hnnbook.cli` parses its arguments and turns its failures into one line and an exit code).

Independent trainings run one torch thread each, so results are bit-identical to a serial run;
models already in the store are not retrained; a progress bar counts models done / total and time
left on standard error.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import multiprocessing as mp
import signal
import sys
import time
from concurrent.futures.process import BrokenProcessPool

from tqdm import tqdm

from hnnbook import cluster, store, upkeep
from hnnbook.experiments import registry


def _run(job) -> tuple[str, float]:
    t0 = time.perf_counter()
    job.run(progress=False)
    return job.label, time.perf_counter() - t0


def _evaluate(name: str) -> tuple[str, float]:
    """Evaluate one experiment (its results are written to the store); what ``reproduce`` runs
    after the trainings, one experiment per worker."""
    t0 = time.perf_counter()
    exp = registry.get(name)
    exp.run(exp.preset())
    return name, time.perf_counter() - t0


def _local(fn, items: list, n_jobs: int):
    """``fn`` over ``items``, serially or in a pool of ``n_jobs`` spawned processes, yielding each
    result as it is ready.

    Ctrl-C reaches every process of the terminal's group: the pool's processes are started with
    SIGINT ignored (a spawned Python keeps an ignored SIGINT, so none prints a traceback, even
    while it imports), and the parent, on its own KeyboardInterrupt, stops them and cancels what
    is queued before it says once what was kept. A half-written artifact is a temporary file the
    next run removes.

    Raises:
        UsageError: a worker process died (killed, or out of memory), in one line.
    """
    if n_jobs == 1 or len(items) == 1:
        yield from map(fn, items)
        return
    pool = cf.ProcessPoolExecutor(min(n_jobs, len(items)), mp_context=mp.get_context("spawn"))
    try:
        before = signal.signal(signal.SIGINT, signal.SIG_IGN)  # inherited by the processes spawned now
        try:
            futures = [pool.submit(fn, i) for i in items]
        finally:
            signal.signal(signal.SIGINT, before)
        for fut in cf.as_completed(futures):
            yield fut.result()
    except BrokenProcessPool:
        raise UsageError("a worker process died (killed, or out of memory); what finished is kept in the "
                         "store, and the next run resumes from there") from None
    except BaseException:  # Ctrl-C, or the caller stopped early: stop the workers, keep nothing queued
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.terminate()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _cost(job) -> float:
    """Rough relative cost, to start the longest trainings first."""
    n = job.train.n_train_trajectories or job.data.split_counts[0]
    return n * job.train.epochs * (1.8 if job.model.kind != "mlp" else 1.0)


class UsageError(Exception):
    """An expected failure of the command line (exit code 2, one line)."""


def queued_jobs(names: list[str], device: str = "cpu") -> list:
    """Every training the named experiments need, once each, longest first: the queue of a cold
    ``reproduce`` (``benchmarks/speed/schedule.py`` replays it)."""
    jobs = []
    for name in names:
        exp = registry.get(name)
        jobs += exp.jobs(exp.preset())
    jobs = [j if j.train.device == device  # off the CPU only the torch engine runs
            else dataclasses.replace(j, train=dataclasses.replace(j.train, device=device, engine="torch")) for j in jobs]
    return sorted(dict.fromkeys(jobs), key=_cost, reverse=True)  # each once, in first-seen order before the sort


def pending_jobs(names: list[str], device: str = "cpu") -> list:
    """The trainings the named experiments need that are not in the store, longest first."""
    return [j for j in queued_jobs(names, device) if not j.done()]


def _train(todo: list, n_jobs: int, client, proven):
    """Run the trainings serially, in a local process pool or through a Dask ``client``
    (:func:`hnnbook.cluster.connect`) on its ``proven`` workers (:func:`hnnbook.cluster.prove`),
    yielding ``(label, seconds)`` as each one finishes (a cluster's artifacts are checked and
    written here)."""
    if client is not None:
        with client:
            yield from cluster.train(todo, client, proven, cluster.dask_wait())
    else:
        yield from _local(_run, todo, n_jobs)


def reproduce(names: list[str], n_jobs: int, *, scheduler: str | None = None, device: str = "cpu") -> None:
    """Train what is missing (locally, or on a Dask scheduler), then evaluate each experiment.

    The store is probed for writability and cleared of leftover temporary files first."""
    store.probe_writable()
    for p in upkeep.clean_leftovers():
        print(f"removed {p} (leftover of an interrupted write)", file=sys.stderr)
    todo = pending_jobs(names, device)
    # connected and its workers proven before any bar is drawn: a cluster that cannot serve is one line
    client = cluster.connect(scheduler) if todo and scheduler else None
    proven = cluster.prove(client, cluster.dask_wait()) if client is not None else None
    if todo:
        with tqdm(total=len(todo), desc="training", unit="model", file=sys.stderr) as bar:
            for label, secs in _train(todo, n_jobs, client, proven):
                bar.set_postfix_str(f"{label} {secs:.0f}s")
                bar.update()
    if device != "cpu":
        return  # the book's evaluated results are those of the CPU models
    order = sorted(names, key=lambda n: -registry.get(n).priority)  # stable: registration order on a tie
    with tqdm(total=len(order), desc="evaluating", unit="experiment", file=sys.stderr) as bar:
        for name, secs in _local(_evaluate, order, n_jobs):
            bar.set_postfix_str(f"{name} {secs:.0f}s")
            bar.update()


def _reevaluate_job(args) -> tuple[str, str, float]:
    from hnnbook.reproduction import _reevaluate

    name, scratch, fresh_seeds = args
    t0 = time.perf_counter()
    line = _reevaluate(name, scratch, fresh_seeds)
    return name, line, time.perf_counter() - t0


def reevaluate(names: list[str] | None = None, jobs: int = 1, fresh_seeds: int | None = None) -> list[str]:
    """``verify --reevaluate``: every stored experiment named (default: all) evaluated again from
    its stored models into a scratch store (the models copied there, no results) and compared,
    array by array, with the stored result (:func:`hnnbook.reproduction._reevaluate`), in this
    process (``jobs=1``) or a pool of ``jobs`` spawned processes (the longest first), as
    :func:`reproduce` evaluates them, so each array is computed as the stored one was; a bar on the
    terminal counts the experiments done (the last one's name and seconds beside it).
    ``fresh_seeds``: ``--fresh-seeds``, the fresh sets scored and compared for that many seeds alone.

    Returns one line per experiment, in the order named: ``"<name>: <n> arrays bit-identical;
    evaluated again in <s> s"`` or what differs (:func:`hnnbook.reproduction.identical` tells the
    two apart; :func:`hnnbook.reproduction.not_promised` tells a difference on a platform without
    the bit promise, with its size, from a failure)."""
    from hnnbook import reproduction

    names = list(names or registry.EXPERIMENTS)
    order = sorted(names, key=lambda n: -registry.get(n).priority) if jobs > 1 else names  # the longest first
    lines = {}
    with reproduction.scratch_store() as scratch, \
            tqdm(total=len(order), desc="re-evaluating", unit="experiment", file=sys.stderr) as bar:
        for name, line, secs in _local(_reevaluate_job, [(n, scratch, fresh_seeds) for n in order], max(jobs, 1)):
            lines[name] = line
            bar.set_postfix_str(f"{name} {secs:.0f}s")
            bar.update()
    return [lines[n] for n in names]


def _shape(job) -> tuple:
    """What a training's time depends on (not its seed)."""
    n = job.train.n_train_trajectories or job.data.split_counts[0]
    return job.data.system, job.model, job.train.epochs, n, job.train.device, job.train.engine


def _stored_seconds(job) -> float | None:
    """The ``train_seconds`` its stored sidecar records, None when it is not stored."""
    import json

    if not job.done():
        return None
    path, _ = job.location()
    return json.loads(store.stored_sidecar(path).read_text()).get("train_seconds")


def _makespan(seconds: list[float], n_jobs: int) -> float:
    """Wall time of ``seconds`` of trainings on ``n_jobs`` workers, longest first onto the least
    loaded worker (as the pool serves its queue)."""
    import heapq

    loads = [0.0] * max(1, min(n_jobs, len(seconds) or 1))
    for s in sorted(seconds, reverse=True):
        heapq.heapreplace(loads, loads[0] + s)
    return max(loads)


def _duration(s: float) -> str:
    return f"{s / 3600:.1f} h" if s >= 5400 else f"{s / 60:.0f} min" if s >= 90 else f"{s:.0f} s"


def dry_run(names: list[str], n_jobs: int, device: str = "cpu") -> list[str]:
    """What ``reproduce --dry-run`` prints, training nothing: per experiment, its trainings, how
    many the store holds and how many would train; then the wall time of what would train and of a
    cold run (every training again), at ``n_jobs`` workers, from the ``train_seconds`` that the
    stored sidecars record for trainings of the same shape (system, model, epochs, data; a shape
    with none stored is counted as unknown). Evaluation times are not recorded in the store."""
    queue = queued_jobs(names, device)
    stored = {j: _stored_seconds(j) for j in queue}
    by_shape: dict = {}
    for j, s in stored.items():
        if s is not None:
            by_shape.setdefault(_shape(j), []).append(s)

    def seconds(j):
        if stored[j] is not None:
            return stored[j]
        known = sorted(by_shape.get(_shape(j), []))
        return known[len(known) // 2] if known else None

    lines = []
    width = max(map(len, names))
    for name in names:
        exp = registry.get(name)
        js = list(dict.fromkeys(exp.jobs(exp.preset())))
        todo = [j for j in js if stored.get(j) is None]
        lines.append(f"{name:{width}s} {len(js):4d} trainings, {len(js) - len(todo):4d} stored, {len(todo):4d} to train")
    pending = [j for j in queue if stored[j] is None]
    for label, jobs in (("would train now", pending), ("a cold run would train", queue)):
        times = [seconds(j) for j in jobs]
        known = [t for t in times if t is not None]
        unknown = len(times) - len(known)
        lines.append(f"{label}: {len(jobs)} models, about {_duration(_makespan(known, n_jobs))} at --jobs {n_jobs}"
                     + (f" (plus {unknown} of a shape with no stored time)" if unknown else "")
                     + " by the stored sidecars' train_seconds; then each experiment is evaluated (not timed)")
    return lines
