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


def one_thread() -> None:
    """Pin torch and NumPy's BLAS to one thread for the rest of the process."""
    import torch
    from threadpoolctl import threadpool_limits

    torch.set_num_threads(1)
    threadpool_limits(1, user_api="blas")
