"""The chapters as files: which ones the book lists, and writing each one's executed notebook.

:func:`chapters` reads ``_toc.yml``; :func:`notebooks` is what ``python -m hnnbook notebooks``
runs. Writing the committed notebooks is refused under a profile other than ``full`` (they hold
the paper protocol's outputs).
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

from tqdm import tqdm

from hnnbook import config as C


def chapters(root: Path) -> list[Path]:
    """The chapters listed in ``_toc.yml``, in book order (its root, then every part's chapters)."""
    import yaml

    toc = yaml.safe_load((root / "_toc.yml").read_text())
    files = [toc["root"]]
    for part in toc.get("parts", [{"chapters": toc.get("chapters", [])}]):
        files += [c["file"] for c in part.get("chapters", [])]
    return [root / f"{f}.md" for f in files]


def notebooks(root: Path, names: list[str]) -> None:
    """Write each chapter's paired ``.ipynb`` from its ``.md`` and execute it in place.

    Cell ids are derived from position and source and execution timestamps are dropped, so
    executing an unchanged chapter again writes the same bytes (timing cells aside).

    Raises:
        ValueError: under a profile other than ``full`` (the committed notebooks hold the paper
            protocol's outputs; execute a chapter in Jupyter instead).
    """
    import jupytext
    import nbclient

    if C.profile() != "full":
        raise ValueError(f"HNNBOOK_PROFILE={C.profile()!r} is invalid for `notebooks`: allowed 'full' (the "
                         "committed notebooks hold the full protocol's outputs; open a chapter in Jupyter to run "
                         "it under another profile)")
    paths = [p for p in chapters(root) if not names or p.stem in names]
    # The kernels import the hnnbook this command runs, not whichever checkout an editable install
    # points at (that mismatch once stored another checkout's outputs).
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(Path(__file__).resolve().parent.parent), *filter(None, [os.environ.get("PYTHONPATH")])]))
    for path in tqdm(paths, desc="executing", unit="chapter", file=sys.stderr):
        nb = jupytext.read(path)
        nbclient.NotebookClient(nb, timeout=3600, kernel_name="python3",
                                resources={"metadata": {"path": str(path.parent)}}).execute(env=env)
        for i, cell in enumerate(nb.cells):  # same inputs and outputs, same bytes: no random ids, no clock
            cell.id = hashlib.sha1(f"{i}\n{cell.source}".encode()).hexdigest()[:12]
            cell.metadata.pop("execution", None)
        jupytext.write(nb, path.with_suffix(".ipynb"), fmt="ipynb")
