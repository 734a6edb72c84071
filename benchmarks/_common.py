"""What the benchmark scripts share: their command line, and one thread for torch and for BLAS
(the thread counts every training in the book runs with)."""

from __future__ import annotations

import argparse
from pathlib import Path


def parser(doc: str, repeats: int) -> argparse.ArgumentParser:
    """``--repeats`` (default ``repeats``) and ``--out`` (default ``benchmarks/results``)."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=repeats)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results")
    return ap


def interleaved(sides: dict, repeats: int, calls: int) -> dict[str, list[float]]:
    """Seconds per call of each of ``sides`` (name -> function of no arguments), after one warm-up
    call each: ``repeats`` rounds, each timing ``calls`` calls of every side in turn, so load that
    comes and goes falls on all sides alike."""
    import time

    for f in sides.values():
        f()
    per = {k: [] for k in sides}
    for _ in range(repeats):
        for k, f in sides.items():
            t = time.perf_counter()
            for _ in range(calls):
                f()
            per[k].append((time.perf_counter() - t) / calls)
    return per


def module_at(rev: str, path: str, name: str):
    """The package module at ``path`` (``"hnnbook/models/npkernels.py"``) as it was at git revision
    ``rev``, imported as ``name`` from a temporary folder (so Numba compiles and caches it there)."""
    import importlib
    import subprocess
    import sys
    import tempfile

    src = subprocess.run(["git", "show", f"{rev}:{path}"], capture_output=True, text=True, check=True,
                         cwd=Path(__file__).parents[1]).stdout
    folder = Path(tempfile.mkdtemp(prefix="hnnbook_rev_"))
    (folder / f"{name}.py").write_text(src)
    sys.path.insert(0, str(folder))
    return importlib.import_module(name)


def pendulum_model(kind: str):
    """The ``ModelConfig`` of ``kind`` in the book's pendulum experiments (the main one, and the
    separable HNN's), at its configured widths."""
    from hnnbook import config as C

    return next(m for e in (C.pendulum(), C.separable()) for m in e.models if m.kind == kind)


def one_thread() -> None:
    """Pin torch and NumPy's BLAS to one thread for the rest of the process."""
    import torch
    from threadpoolctl import threadpool_limits

    torch.set_num_threads(1)
    threadpool_limits(1, user_api="blas")
