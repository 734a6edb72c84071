"""Command line: ``python -m hnnbook reproduce [EXPERIMENT ...] [--jobs N]`` and
``python -m hnnbook notebooks [CHAPTER ...]``.

``reproduce`` regenerates the committed artifacts of the named experiments (all by default):
independent trainings run in a local process pool (one torch thread each, so results are
bit-identical to a serial run) or, with ``--scheduler tcp://HOST:PORT``, on a Dask cluster, with
a progress bar of models done / total and time left; models already in the store are not
retrained. Then each experiment is evaluated and its
results written to the store. ``notebooks`` writes each chapter's paired, executed ``.ipynb``
(what nbval checks). Every expected failure is one line and an exit code (:data:`EXIT`).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import dataclasses
import hashlib
import multiprocessing as mp
import os
import sys
import tempfile
import time
from pathlib import Path

from tqdm import tqdm

from hnnbook import config as C
from hnnbook import store, training
from hnnbook.experiments import registry, skeleton, trained
from hnnbook.notebooks import chapters, install_jupyterlab_settings, notebooks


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


#: Experiments whose evaluation takes longest (the data draws with their fresh sets, the model x
#: integrator grid, then Hénon-Heiles' long rollouts), started first so two workers finish together.
_EVAL_FIRST = ("data_draws", "integrator_grid", "henon_heiles")


def _local(fn, items: list, n_jobs: int):
    """``fn`` over ``items``, serially or in a pool of ``n_jobs`` spawned processes, yielding each
    result as it is ready."""
    if n_jobs == 1 or len(items) == 1:
        yield from map(fn, items)
        return
    with cf.ProcessPoolExecutor(min(n_jobs, len(items)), mp_context=mp.get_context("spawn")) as pool:
        for fut in cf.as_completed([pool.submit(fn, i) for i in items]):
            yield fut.result()


def _cost(job) -> float:
    """Rough relative cost, to start the longest trainings first."""
    n = job.train.n_train_trajectories or job.data.split_counts[0]
    return n * job.train.epochs * (1.8 if job.model.kind != "mlp" else 1.0)


def _run_remote(job) -> tuple[str, float, bytes, bytes, str]:
    """Train ``job`` in a private store on whichever machine runs it; return the artifact's bytes
    (weights, sidecar) and the worker's address, so a cluster needs no shared filesystem."""
    try:
        from distributed import get_worker
        where = get_worker().address
    except (ImportError, ValueError):
        where = "local"
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        job.run(root=Path(d), progress=False)
        path, _ = job.location(Path(d))
        return job.label, time.perf_counter() - t0, path.read_bytes(), store.sidecar_path(path).read_bytes(), where


class UsageError(Exception):
    """An expected failure of the command line (exit code 2, one line)."""


#: Seconds to wait for a Dask scheduler to answer and for its first worker (``HNNBOOK_DASK_WAIT``).
def _dask_wait() -> float:
    raw = os.environ.get("HNNBOOK_DASK_WAIT", "60")
    try:
        value = float(raw)
    except ValueError:
        value = -1.0
    if not value > 0:
        raise UsageError(f"HNNBOOK_DASK_WAIT={raw!r} is invalid: allowed a number of seconds > 0")
    return value


def check_remote(job, weights: bytes, sidecar: bytes, where: str) -> None:
    """An artifact a worker returned is the one this client asked for: its sidecar parses, names
    the expected key and weights file, and the weights' checksum is the sidecar's.

    Raises:
        store.StoreError: one line naming the worker and what differs.
    """
    import json

    path, key = job.location()
    try:
        meta = json.loads(sidecar)
    except (json.JSONDecodeError, UnicodeDecodeError):
        meta = None
    if not isinstance(meta, dict):
        raise store.StoreError(path, f"worker {where} returned an unreadable sidecar for {job.label}")
    if meta.get("key") != key:
        raise store.StoreError(path, f"worker {where} returned {job.label} under key {str(meta.get('key'))[:12]}, "
                                     f"expected {key[:12]}: it runs other code or settings")
    if meta.get("weights") != path.name or meta.get("sha256") != hashlib.sha256(weights).hexdigest():
        raise store.StoreError(path, f"worker {where} returned weights for {job.label} that do not match "
                                     "their sidecar")


def queued_jobs(names: list[str], device: str = "cpu") -> list:
    """Every training the named experiments need, once each, longest first: the queue of a cold
    ``reproduce`` (``benchmarks/schedule.py`` replays it)."""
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


def connect(scheduler: str):
    """A Dask client of ``scheduler`` with at least one worker, within :func:`_dask_wait` seconds.

    Raises:
        UsageError: no scheduler answered (refused, timed out, not Dask), or it has no workers.
    """
    from distributed import Client

    wait = _dask_wait()
    try:
        client = Client(scheduler, timeout=wait)
    except Exception as e:  # refused, timed out, or not a Dask scheduler: one line, not a traceback
        detail = str(e).splitlines()[0] if str(e) else "no detail"
        raise UsageError(f"--scheduler {scheduler}: no Dask scheduler answered within {wait:.0f} s "
                         f"({type(e).__name__}: {detail[:200]})") from None
    try:
        client.wait_for_workers(1, timeout=wait)
    except Exception:
        client.close()
        raise UsageError(f"--scheduler {scheduler}: the scheduler has no workers after {wait:.0f} s "
                         "(start some with `dask worker ADDRESS`)") from None
    return client


def _train(todo: list, n_jobs: int, client):
    """Run the trainings serially, in a local process pool or through a Dask ``client``
    (:func:`connect`), yielding ``(label, seconds)`` as each one finishes (a cluster's artifacts
    are checked and written here)."""
    if client is not None:
        from distributed import as_completed

        with client:
            futures = client.map(_run_remote, todo, pure=False)
            jobs_of = {f.key: j for f, j in zip(futures, todo, strict=False)}
            for fut in as_completed(futures):
                label, secs, weights, sidecar, where = fut.result()
                job = jobs_of[fut.key]
                check_remote(job, weights, sidecar, where)
                path, _ = job.location()
                with store.locked(path):
                    store.atomic_write_bytes(path, weights)
                    store.atomic_write_bytes(store.sidecar_path(path), sidecar)
                yield label, secs
    else:
        yield from _local(_run, todo, n_jobs)


def reproduce(names: list[str], n_jobs: int, *, scheduler: str | None = None, device: str = "cpu") -> None:
    """Train what is missing (locally, or on a Dask scheduler), then evaluate each experiment.

    The store is probed for writability and cleared of leftover temporary files first."""
    store.probe_writable()
    for p in store.clean_leftovers():
        print(f"removed {p} (leftover of an interrupted write)", file=sys.stderr)
    todo = pending_jobs(names, device)
    # connected before any bar is drawn: a scheduler that cannot serve is one line
    client = connect(scheduler) if todo and scheduler else None
    if todo:
        with tqdm(total=len(todo), desc="training", unit="model", file=sys.stderr) as bar:
            for label, secs in _train(todo, n_jobs, client):
                bar.set_postfix_str(f"{label} {secs:.0f}s")
                bar.update()
    if device != "cpu":
        return  # the book's evaluated results are those of the CPU models
    order = [n for n in _EVAL_FIRST if n in names] + [n for n in names if n not in _EVAL_FIRST]
    with tqdm(total=len(order), desc="evaluating", unit="experiment", file=sys.stderr) as bar:
        for name, secs in _local(_evaluate, order, n_jobs):
            bar.set_postfix_str(f"{name} {secs:.0f}s")
            bar.update()


def orphans(root: Path | None = None) -> list[Path]:
    """Store files that ``--prune`` removes: artifacts (by the store's own names) that no current
    experiment uses, leftover temporary files of killed writers, and free lock files. Files the
    store did not name are never included."""
    root = root or store.root()
    if not root.exists():
        return []
    wanted = {q for *_, p, _ in registry.expected_artifacts(root=root) for q in (p, store.sidecar_path(p))}
    stale = [p for p in root.rglob("*") if p.is_file() and store.owned(p, root) == "artifact" and p not in wanted]
    return sorted(stale + store.leftovers(root, locks=True))


def verify(root: Path | None = None) -> list[str]:
    """Problems with the store: missing, corrupt, unloadable, inconsistent or stale artifacts, each
    with its file and reason (empty: all good). Leftover temporary files and artifacts of other
    configs are named as notes (see :func:`notes`), not problems."""
    root = root or store.root()
    problems = []
    for name, label, path, key in registry.expected_artifacts(root=root):
        fix = f"python -m hnnbook reproduce {name}"
        why = store.problem(path, key)
        if why is None:
            try:
                meta = store.read_json(store.sidecar_path(path))
                if path.suffix == ".pt":
                    trained.check_sidecar(path, meta)
                else:
                    skeleton.check_result(path, meta)
            except store.StoreError as e:
                why = e.reason
        if why is not None:
            problems.append(f"{path}: {why} ({label}); regenerate with `{fix}`")
    return problems


def notes(root: Path | None = None) -> list[str]:
    """What ``verify`` mentions without counting it a problem: what ``--prune`` would remove."""
    root = root or store.root()
    out = []
    for p in orphans(root):
        kind = store.owned(p, root)
        what = {"temporary": "leftover of an interrupted write", "lock": "unused lock file"}.get(
            kind, "an artifact no current experiment uses")
        out.append(f"{p}: {what}; `python -m hnnbook reproduce --prune` removes it")
    return out + trained.older_kernels(root)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("hnnbook")
    except PackageNotFoundError:
        return "unknown (not installed)"


#: Exit codes of ``python -m hnnbook`` (also in the README).
EXIT = {"ok": 0, "problems": 1, "usage": 2, "store": 3, "diverged": 4, "interrupted": 130}


def main(argv: list[str] | None = None) -> int:
    """Run the command line; every expected failure is one line on stderr and an exit code of
    :data:`EXIT` (bad arguments, configuration or environment: 2; an unusable store or a bad
    artifact: 3; a diverged training: 4; Ctrl-C: 130, finished models kept)."""
    try:
        return _main(argv)
    except (UsageError, ValueError) as e:
        print(f"python -m hnnbook: error: {e}", file=sys.stderr)
        return EXIT["usage"]
    except store.StoreError as e:
        print(f"python -m hnnbook: store error: {e}", file=sys.stderr)
        return EXIT["store"]
    except training.TrainingDiverged as e:
        print(f"python -m hnnbook: training diverged: {e}", file=sys.stderr)
        return EXIT["diverged"]
    except KeyboardInterrupt:
        print("python -m hnnbook: interrupted; every model finished so far is kept in the store, "
              "and the next run resumes from there", file=sys.stderr)
        return EXIT["interrupted"]


def _main(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hnnbook",
                                     description="Regenerate, check and execute the matched-integrator HNN book.")
    parser.add_argument("--version", action="version", version=f"hnnbook {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the stored experiments and what each trains")
    rep = sub.add_parser("reproduce", help="regenerate the committed artifacts")
    rep.add_argument("experiments", nargs="*", metavar="EXPERIMENT",
                     help=f"any of {', '.join(registry.EXPERIMENTS)} (default: all)")
    rep.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel trainings (default: cores)")
    rep.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                     help="run the trainings on this Dask distributed scheduler (pip install 'dask[distributed]')")
    rep.add_argument("--device", default="cpu", help="train on 'cpu' (the book's results) or 'cuda' (optional)")
    rep.add_argument("--prune", action="store_true",
                     help="afterwards, list and delete the store's own files that no current experiment uses "
                          "(never a file the store did not name)")
    ver = sub.add_parser("verify", help="check every committed artifact; exit 1 naming each bad file")
    ver.add_argument("--retrain", action="store_true",
                     help="also retrain the seed-42 pendulum models (about 2 min on 2 cores) and check them "
                          "against the reproduction promise that applies on this machine")
    ver.add_argument("--reevaluate", action="store_true",
                     help="also evaluate every stored result again from its stored models, in a scratch store, "
                          "and compare every array bit for bit (the check that a refactor kept the numbers; "
                          "about 75 min on 2 cores)")
    nbs = sub.add_parser("notebooks", help="write and execute the paired .ipynb of each chapter")
    nbs.add_argument("chapters", nargs="*", metavar="CHAPTER", help="chapter stems, e.g. 03_long_horizon (default: all)")
    sub.add_parser("jupyter-settings", help="make a double-click in this environment's JupyterLab open a chapter's "
                                            ".md as a notebook (part of the README's install)")
    args = parser.parse_args(argv)
    C.profile()  # a bad HNNBOOK_PROFILE is one line, before any work
    store.root()  # so is a store the profile may not use
    if args.command == "list":
        width = max(map(len, registry.EXPERIMENTS))
        for name, exp in registry.EXPERIMENTS.items():
            js = exp.jobs(exp.preset())
            done = sum(j.done() for j in js)
            print(f"{name:{width}s} {len(js):3d} trainings ({done} stored)  {(exp.__doc__ or '').strip().splitlines()[0]}")
    if args.command == "jupyter-settings":
        try:
            path = install_jupyterlab_settings()
        except ImportError:
            parser.error("jupyter-settings needs JupyterLab: pip install -e '.[jupyter]'")
        print(f"jupyter-settings: wrote {path} (double-click opens a chapter's .md as a notebook)", file=sys.stderr)
    if args.command == "notebooks":
        root = Path(__file__).resolve().parent.parent
        known = {p.stem for p in chapters(root)}
        bad = [n for n in args.chapters if n not in known]
        if bad:
            parser.error(f"unknown chapter {bad[0]!r}: allowed {', '.join(sorted(known))}")
        try:
            notebooks(root, args.chapters)
        except ValueError as e:
            parser.error(str(e))
    if args.command == "reproduce":
        names = args.experiments or list(registry.EXPERIMENTS)
        bad = [n for n in names if n not in registry.EXPERIMENTS]
        if bad:
            parser.error(f"unknown experiment {bad[0]!r}: allowed {', '.join(registry.EXPERIMENTS)}")
        if args.jobs < 1:
            parser.error(f"--jobs={args.jobs} is invalid: allowed an integer >= 1")
        if args.device not in C.DEVICES:
            parser.error(f"--device={args.device!r} is invalid: allowed one of {', '.join(C.DEVICES)}")
        if args.device == "cuda" and not __import__("torch").cuda.is_available():
            parser.error("--device=cuda is invalid here: no CUDA device is available")
        if args.scheduler:
            try:
                import distributed  # noqa: F401
            except ImportError:
                parser.error("--scheduler needs Dask: pip install 'dask[distributed]'")
        with store.writing_committed():  # the one command that writes the committed store
            reproduce(names, args.jobs, scheduler=args.scheduler, device=args.device)
        if args.prune:
            gone = orphans()
            for path in gone:
                print(f"prune: removing {path}", file=sys.stderr)
                path.unlink(missing_ok=True)
            print(f"prune: {len(gone)} file(s) removed from {store.root()}", file=sys.stderr)
    if args.command == "verify":
        problems = verify()
        for line in problems:
            print(line, file=sys.stderr)
        for line in notes():
            print(f"note: {line}", file=sys.stderr)
        n = len(registry.expected_artifacts())
        print(f"verify: {n} artifacts expected, {len(problems)} problem(s)", file=sys.stderr)
        if args.reevaluate and not problems:
            from hnnbook import reproduction

            diffs = reproduction.reevaluate_check()
            for line in diffs:
                print(f"verify --reevaluate: {line}", file=sys.stderr)
            if any(not line.endswith("bit-identical") for line in diffs):
                return EXIT["problems"]
        if args.retrain and not problems:
            from hnnbook import reproduction

            print("verify --retrain: retraining pendulum seed 42 (MLP and HNN, 300 epochs) ...", file=sys.stderr)
            checks = reproduction.retrain_check()
            print(reproduction.report(checks))
            held = all(c.ok for c in checks)
            print(f"verify --retrain: {'reproduced' if held else 'NOT reproduced'} "
                  f"(promise: {', '.join(sorted({c.promise for c in checks}))})", file=sys.stderr)
            return EXIT["ok"] if held else EXIT["problems"]
        return EXIT["problems"] if problems else EXIT["ok"]
    return EXIT["ok"]
