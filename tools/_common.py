"""What the tools share: their command line (``--out``, the folder their JSON goes to)."""

from __future__ import annotations

import argparse
from pathlib import Path

#: Where the reproducibility probes write (``host_dependence.py``, ``fresh_vs_committed.py``).
RESULTS = Path(__file__).parent / "results"
#: Where the studies the book reads write: the committed store's ``studies/`` (:mod:`hnnbook.studies`).
STUDIES = Path(__file__).resolve().parents[1] / "data" / "studies"


def parser(doc: str, out: Path) -> argparse.ArgumentParser:
    """``--out`` (default ``out``)."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--out", type=Path, default=out)
    return ap
