"""Command line: ``python -m hnnbook reproduce [EXPERIMENT ...] [--jobs N]`` and
``python -m hnnbook notebooks [CHAPTER ...]``.

``reproduce`` regenerates the committed artifacts of the named experiments (all by default), in a
local process pool or, with ``--scheduler tcp://HOST:PORT``, on a Dask cluster
(:mod:`hnnbook.runner` does the work; this module parses, reports and exits). ``notebooks`` writes each chapter's paired, executed ``.ipynb``
(what nbval checks). Every expected failure is one line and an exit code (:data:`EXIT`).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from hnnbook import cluster, host, store, training, upkeep
from hnnbook import config as C
from hnnbook.cli_parser import EXIT
from hnnbook.cli_parser import parser as build_parser
from hnnbook.experiments import registry
from hnnbook.notebooks import chapters, check_profile, install_jupyterlab_settings, notebooks
from hnnbook.runner import UsageError, dry_run, reevaluate, reproduce

#: The book's root: its _toc.yml and chapters/.
BOOK = Path(__file__).resolve().parent.parent


def main(argv: list[str] | None = None) -> int:
    """Run the command line; every expected failure is one line on stderr and an exit code of
    :data:`EXIT` (bad arguments, configuration, environment or cluster: 2; an unusable store or a
    bad artifact: 3; a diverged training: 4; Ctrl-C: 130, finished models kept)."""
    try:
        return _main(argv)
    except (UsageError, cluster.ClusterError, ValueError) as e:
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


def _parser() -> argparse.ArgumentParser:
    """The command line, naming the registered experiments and the devices in ``reproduce --help``."""
    return build_parser(list(registry.EXPERIMENTS), C.DEVICES)


def _main(argv: list[str] | None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    C.profile()  # a bad HNNBOOK_PROFILE is one line, before any work
    store.root()  # so is a store the profile may not use
    if args.command == "list":
        width = max(map(len, registry.EXPERIMENTS))
        for name, exp in registry.EXPERIMENTS.items():
            js = exp.jobs(exp.preset())
            done = sum(j.done() for j in js)
            print(f"{name:{width}s} {len(js):3d} trainings ({done} stored)  {exp.summary}")
    if args.command == "jupyter-settings":
        try:
            path = install_jupyterlab_settings()
        except ImportError:
            parser.error("jupyter-settings needs JupyterLab: pip install -e '.[jupyter]'")
        print(f"jupyter-settings: wrote {path} (double-click opens a chapter's .md as a notebook)", file=sys.stderr)
        from hnnbook import lab

        server = lab.install_server_config()
        print(f"jupyter-settings: wrote {server} (a save that would put another profile's outputs or changed "
              f"settings into a committed chapter goes to {lab.SCRATCH}/ instead)", file=sys.stderr)
    if args.command == "notebooks":
        _notebooks(parser, args.chapters)
    if args.command == "pdf":
        from hnnbook import pdf

        html, out = (p if p.is_absolute() else BOOK / p for p in (Path(args.html), Path(args.out)))
        try:
            titles = pdf.build(html, out, BOOK)
        except ImportError as e:
            parser.error(f"pdf needs the browser extra ({e.name} is missing): pip install -e '.[browser]'")
        except FileNotFoundError as e:
            raise UsageError(f"pdf: {e}") from None
        print(f"pdf: wrote {out} ({len(titles)} pages of the book, a bookmark each)", file=sys.stderr)
    if args.command == "reproduce":
        return _reproduce(parser, args)
    if args.command == "verify":
        return _verify(parser, args)
    return EXIT["ok"]


def _notebooks(parser, names: list[str]) -> None:
    """``notebooks``: every expected failure (the profile, a malformed ``_toc.yml``, a chapter it
    names that is missing, a failing cell) is one line."""
    root = BOOK
    check_profile()  # before the table of contents is read: the refusal comes first
    try:
        known = {p.stem for p in chapters(root)}
    except Exception as e:  # yaml's errors, a missing file, a toc of the wrong shape
        detail = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise UsageError(f"notebooks: cannot read the chapters of {root / '_toc.yml'} ({type(e).__name__}: "
                         f"{detail[:200]})") from None
    bad = [n for n in names if n not in known]
    if bad:
        parser.error(f"unknown chapter {bad[0]!r}: allowed {', '.join(sorted(known))}")
    notebooks(root, names)


def _check_experiments(parser, names, jobs: int, flag: str = "") -> None:
    """A usage error (exit 2, one line) for the first of ``names`` that is no experiment, or a
    ``--jobs`` below 1 (``flag`` heads the first message: the option that named them)."""
    bad = [n for n in names if n not in registry.EXPERIMENTS]
    if bad:
        parser.error(f"{flag}unknown experiment {bad[0]!r}: allowed {', '.join(registry.EXPERIMENTS)}")
    if jobs < 1:
        parser.error(f"--jobs={jobs} is invalid: allowed an integer >= 1")


def _reproduce(parser, args) -> int:
    names = args.experiments or list(registry.EXPERIMENTS)
    _check_experiments(parser, names, args.jobs)
    if args.yes and not args.prune:
        parser.error("--yes is invalid without --prune")
    if args.device == "cuda" and not __import__("torch").cuda.is_available():
        parser.error("--device=cuda is invalid here: no CUDA device is available")
    if args.scheduler:
        try:
            import distributed  # noqa: F401
        except ImportError:
            parser.error("--scheduler needs Dask: pip install -e '.[dask]'")
    if args.dry_run:
        for line in dry_run(names, args.jobs, args.device):
            print(line)
    else:
        with store.writing_committed():  # the one command that writes the committed store
            reproduce(names, args.jobs, scheduler=args.scheduler, device=args.device)
    return prune(yes=args.yes, dry_run=args.dry_run) if args.prune else EXIT["ok"]


def prune(*, yes: bool = False, dry_run: bool = False, root: Path | None = None) -> int:
    """``--prune``: list what :func:`hnnbook.upkeep.prune_plan` finds, and remove it where it may.

    Raises:
        UsageError: a store holding committed artifacts under a profile other than ``full``.
    """
    plan = upkeep.prune_plan(root)
    refusal = plan.refusal(yes)
    if plan.committed:
        raise UsageError(f"prune: removed nothing: {refusal}")
    for path in plan.files:
        elsewhere = plan.read_elsewhere.get(path)
        print(f"prune: {'would remove' if dry_run or refusal else 'removing'} {path}"
              + (f" (read under profile {', '.join(elsewhere)})" if elsewhere else ""), file=sys.stderr)
    if dry_run or refusal:
        print(f"prune: removed nothing from {plan.root} ({len(plan.files)} file(s) listed"
              + (f"; {refusal})" if refusal else "; --dry-run)"), file=sys.stderr)
        return EXIT["ok"]
    for path in plan.files:
        path.unlink(missing_ok=True)
    print(f"prune: {len(plan.files)} file(s) removed from {plan.root}", file=sys.stderr)
    return EXIT["ok"]


def _verify(parser, args) -> int:
    """``verify``: problems, notes, a summary; then ``--reevaluate`` (the named experiments, or all)
    and ``--retrain``, each of which says why it did not run."""
    _check_experiments(parser, args.reevaluate or (), args.jobs, flag="--reevaluate: ")
    asked = {"reevaluate": args.reevaluate is not None, "retrain": args.retrain}
    if args.fresh_seeds is not None and (args.reevaluate is None or args.fresh_seeds < 1):
        parser.error(f"--fresh-seeds={args.fresh_seeds} is invalid: allowed an integer >= 1, with --reevaluate")
    problems = upkeep.verify()
    for line in problems:
        print(line, file=sys.stderr)
    for line in upkeep.notes():
        print(f"note: {line}", file=sys.stderr)
    n = len(registry.expected_artifacts())
    print(f"verify: {n} artifacts expected, {len(problems)} problem(s)", file=sys.stderr)
    for flag in ("reevaluate", "retrain"):
        if asked[flag] and problems:
            print(f"verify --{flag}: not run: the store has {len(problems)} problem(s), listed above; "
                  "fix them first (each line names its `reproduce` command)", file=sys.stderr)
    if problems:
        return EXIT["problems"]
    from hnnbook import reproduction

    if asked["reevaluate"]:
        diffs = reevaluate(args.reevaluate or None, jobs=args.jobs, fresh_seeds=args.fresh_seeds)
        for line in diffs:
            print(f"verify --reevaluate: {line}", file=sys.stderr)
        elsewhere = [x for x in diffs if reproduction.not_promised(x)]
        if elsewhere:
            where = "on a machine like theirs (their sidecars' `platform`)"
            if any(host.forced_kernel(x) for x in elsewhere):
                where += (f", or here with OPENBLAS_CORETYPE unset (it is {os.environ.get('OPENBLAS_CORETYPE')!r}: it, "
                          "not the CPU, chose OpenBLAS's kernel; `env -u OPENBLAS_CORETYPE python -m hnnbook verify "
                          "--reevaluate ...`)")
            print(f"verify --reevaluate: {len(elsewhere)} of {len(diffs)} result(s) were computed on a platform that "
                  "does not promise this machine their bits, so a change cannot be shown to keep their numbers "
                  f"here: evaluate them again {where}", file=sys.stderr)
        if not all(reproduction.identical(x) or reproduction.not_promised(x) for x in diffs):
            if args.retrain:
                print("verify --retrain: not run: --reevaluate found differences, listed above", file=sys.stderr)
            return EXIT["problems"]
    if args.retrain:
        print("verify --retrain: retraining pendulum seed 42 (MLP and HNN, 300 epochs) ...", file=sys.stderr)
        checks = reproduction.retrain_check()
        print(reproduction.report(checks))
        held = all(c.ok for c in checks)
        print(f"verify --retrain: {'reproduced' if held else 'NOT reproduced'} "
              f"(promise: {', '.join(sorted({c.promise for c in checks}))})", file=sys.stderr)
        return EXIT["ok"] if held else EXIT["problems"]
    return EXIT["ok"]
