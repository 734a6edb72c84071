"""The chapters as files: which ones the book lists, and writing each one's executed notebook.

:func:`chapters` reads ``_toc.yml``; :func:`notebooks` is what ``python -m hnnbook notebooks``
runs. Writing the committed notebooks is refused under a profile other than ``full`` (they hold
the paper protocol's outputs).
"""

from __future__ import annotations

import hashlib
import os
import sys
import tempfile
from pathlib import Path

from tqdm import tqdm

from hnnbook import config as C


def chapters(root: Path) -> list[Path]:
    """The chapters listed in ``_toc.yml``, in book order (its root, then every part's chapters):
    the Jupytext notebooks, not the plain pages (the references)."""
    import yaml

    toc = yaml.safe_load((root / "_toc.yml").read_text())
    files = [toc["root"]]
    for part in toc.get("parts", [{"chapters": toc.get("chapters", [])}]):
        files += [c["file"] for c in part.get("chapters", [])]
    paths = [root / f"{f}.md" for f in files]
    return [p for p in paths if "\njupytext:" in p.read_text().split("\n---", 1)[0]]  # notebooks, not plain pages


def check_profile() -> None:
    """Raises ValueError under a profile other than ``full``: the committed notebooks hold the
    paper protocol's outputs."""
    if C.profile() != "full":
        raise ValueError(f"HNNBOOK_PROFILE={C.profile()!r} is invalid for `notebooks`: allowed 'full' (the "
                         "committed notebooks hold the full protocol's outputs; open a chapter in Jupyter to run "
                         "it under another profile)")


class ChapterFailed(ValueError):
    """A chapter's cell raised while ``notebooks`` executed it (one line: the chapter, the error)."""


def notebooks(root: Path, names: list[str]) -> None:
    """Write each chapter's paired ``.ipynb`` from its ``.md`` and execute it in place.

    Cell ids are derived from position and source and execution timestamps are dropped, so
    executing an unchanged chapter again writes the same bytes (timing cells aside).

    Raises:
        ValueError: under a profile other than ``full`` (the committed notebooks hold the paper
            protocol's outputs; execute a chapter in Jupyter instead).
        ChapterFailed: a cell raised, naming the chapter and the error.
    """
    import jupytext
    import nbclient
    from jupyter_client import KernelManager

    check_profile()
    paths = [p for p in chapters(root) if not names or p.stem in names]
    # The kernels import the hnnbook this command runs, not whichever checkout an editable install
    # points at (that mismatch once stored another checkout's outputs).
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(Path(__file__).resolve().parent.parent), *filter(None, [os.environ.get("PYTHONPATH")])]))
    for path in tqdm(paths, desc="executing", unit="chapter", file=sys.stderr):
        nb = jupytext.read(path)
        # over IPC sockets in a private folder: a TCP kernel warns that it runs unencrypted
        with tempfile.TemporaryDirectory() as d:
            km = KernelManager(kernel_name="python3", transport="ipc", ip=os.path.join(d, "kernel"))
            try:
                nbclient.NotebookClient(nb, km=km, timeout=3600,
                                        resources={"metadata": {"path": str(path.parent)}}).execute(env=env)
            except nbclient.exceptions.CellExecutionError as e:
                raise ChapterFailed(f"notebooks: {path.name}: a cell failed ({e.ename}: {e.evalue}); its .ipynb "
                                    "is left as it was") from None
            finally:
                if km.has_kernel:
                    km.shutdown_kernel(now=True)
        for i, cell in enumerate(nb.cells):  # same inputs and outputs, same bytes: no random ids, no clock
            cell.id = hashlib.sha1(f"{i}\n{cell.source}".encode()).hexdigest()[:12]
            cell.metadata.pop("execution", None)
        jupytext.write(nb, path.with_suffix(".ipynb"), fmt="ipynb")


#: JupyterLab settings of the book: a double-click opens a chapter's ``.md`` (Markdown or MyST)
#: as a notebook, through the Jupytext extension, instead of in the text editor.
JUPYTERLAB_OVERRIDES = {"@jupyterlab/docmanager-extension:plugin": {
    "defaultViewers": {"markdown": "Jupytext Notebook", "myst": "Jupytext Notebook"}}}


def jupyterlab_settings_path() -> Path:
    """Where this environment's JupyterLab reads the book's settings: a namespaced file in its
    application settings' ``overrides.d`` (other packages' overrides and the user's own are kept)."""
    from jupyterlab.commands import get_app_dir

    return Path(get_app_dir()) / "settings" / "overrides.d" / "hnnbook.json"


def install_jupyterlab_settings() -> Path:
    """Write :data:`JUPYTERLAB_OVERRIDES` where this environment's JupyterLab reads them; returns
    the file. (An editable install cannot ship them as data files, so the README's install runs
    this through ``python -m hnnbook jupyter-settings``.)"""
    import json

    from hnnbook.store import atomic_write_bytes

    path = jupyterlab_settings_path()
    atomic_write_bytes(path, (json.dumps(JUPYTERLAB_OVERRIDES, indent=2) + "\n").encode())
    path.chmod(0o644)
    return path
