"""What the benchmark scripts share: their command line, and one thread for torch and for BLAS
(the thread counts every training in the book runs with)."""

from __future__ import annotations

import argparse
from pathlib import Path

from hnnbook import host


def machine_folder() -> Path:
    """``results/<cpu>_<date>``: the one layout of every result, a folder per machine and day
    (``intel_xeon_2026-12-15``), each script's file named after it (``price.jsonl``)."""
    import datetime
    import re

    cpu = host.describe()["cpu"].lower()
    vendor = next((v for v in ("amd epyc", "intel xeon", "intel core", "apple") if v in cpu.replace("(r)", "")), cpu)
    slug = re.sub(r"[^a-z0-9]+", "_", vendor).strip("_")
    return Path(__file__).parent / "results" / f"{slug}_{datetime.date.today():%Y-%m-%d}"


def parser(doc: str, repeats: int) -> argparse.ArgumentParser:
    """``--repeats`` (default ``repeats``) and ``--out`` (default :func:`machine_folder`)."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=repeats)
    ap.add_argument("--out", type=Path, default=machine_folder())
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


def kernel_inputs(m_cfg, dim: int, dt: float | None = None):
    """What a benchmark of one training-step kernel needs: ``(model, shapes, theta, P, x, y)``, the
    model of ``m_cfg`` initialised from seed 0, its parameter shapes, its flat parameters, their NumPy
    views, and one batch of 512 random states and targets (seed 1)."""
    import numpy as np
    import torch

    from hnnbook import models
    from hnnbook.models import npkernels

    model = models.build(m_cfg, dim, generator=torch.Generator().manual_seed(0), dt=dt)
    rng = np.random.default_rng(1)
    x, y = rng.standard_normal((512, 2 * dim)) * 0.5, rng.standard_normal((512, 2 * dim))
    shapes = [tuple(p.shape) for p in model.parameters()]
    theta = torch.cat([p.detach().reshape(-1) for p in model.parameters()]).numpy().copy()
    return model, shapes, theta, npkernels.views(theta, shapes), x, y


def speedup(per: dict[str, list[float]]) -> dict:
    """The ``before`` and ``now`` sides of :func:`interleaved`: their median seconds, and the median
    and interquartile range of the rounds' ratios before / now."""
    import statistics

    import numpy as np

    ratios = [b / n for b, n in zip(per["before"], per["now"], strict=True)]
    return {"before_s": statistics.median(per["before"]), "now_s": statistics.median(per["now"]),
            "speedup": statistics.median(ratios), "speedup_iqr": [float(q) for q in np.quantile(ratios, [0.25, 0.75])]}


def pendulum_model(kind: str):
    """The ``ModelConfig`` of ``kind`` in the book's pendulum experiments (the main one, and the
    separable HNN's), at its configured widths."""
    from hnnbook import config as C

    return next(m for e in (C.pendulum(), C.separable()) for m in e.models if m.kind == kind)


one_thread = host.one_thread


def write_rows(path: Path, rows: list[dict], partial: bool) -> None:
    """Write ``rows`` as JSON lines to ``path``; with ``partial`` (a run of some kinds only), the
    file's other rows are kept in their order and the rows of the same ``name`` replaced."""
    import json

    if partial and path.exists():
        new = {r["name"]: r for r in rows}
        old = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
        rows = [new.pop(r["name"], r) for r in old] + list(new.values())
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
