"""Saves from JupyterLab that cannot touch the committed book: a Jupyter server pre-save hook.

A chapter opened in JupyterLab is the book's own file: ``chapters/NN_name.md`` and its paired,
executed ``.ipynb`` (Jupytext writes both on every save, the ``.ipynb`` first). They hold the full
protocol's outputs under the committed settings. :func:`pre_save` refuses a save into them when

- the server runs under a profile other than ``full`` (``HNNBOOK_PROFILE``, which its kernels
  inherit), or the notebook's banner says it ran under one;
- the chapter's config cell (the cell that draws the banner) differs from the one on disk;

and saves the notebook to ``_scratch/<chapter>`` beside the book instead (ignored by git and by the
book), saying so in the refusal Lab shows. Any other save goes through, and an unchanged chapter
saved again writes the same bytes (the ``.md`` files are kept in the form Jupytext writes; a test
says so). ``python -m hnnbook jupyter-settings`` enables this module as a Jupyter server extension
in this environment (:func:`install_server_config`), which registers the hook when a server starts.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

#: The Jupyter server configuration that loads this module as a server extension, which runs
#: :func:`pre_save` before every save.
SERVER_CONFIG = {"ServerApp": {"jpserver_extensions": {"hnnbook.lab": True}}}
#: Where refused saves go, relative to the book's root (``.gitignore`` and ``_config.yml`` skip it).
SCRATCH = "_scratch"
#: The call that marks a chapter's config cell.
_BANNER = "hb.book.banner("


def _chapter(os_path: Path) -> Path | None:
    """The book's root if ``os_path`` is one of its chapters' ``.md`` or ``.ipynb`` files."""
    book = os_path.parent.parent
    if os_path.parent.name != "chapters" or os_path.suffix not in (".md", ".ipynb"):
        return None
    if not (book / "_toc.yml").exists() or not os_path.with_suffix(".md").exists():
        return None
    return book


def _cells(model: dict) -> list[dict]:
    """The notebook cells a save would write (a notebook model, or a Jupytext text model)."""
    if model.get("type") == "notebook":
        return list(model["content"].get("cells", []))
    import jupytext

    return [dict(c) for c in jupytext.reads(model.get("content") or "", fmt="md:myst").cells]


def _source(cell: dict) -> str:
    src = cell.get("source", "")
    return "".join(src) if isinstance(src, list) else src


def _config_cell(cells: list[dict]) -> str | None:
    return next((_source(c).strip() for c in cells if c.get("cell_type") == "code" and _BANNER in _source(c)), None)


def _ran_under(cells: list[dict]) -> str | None:
    """The profile a banner output names, if it is not ``full``."""
    for cell in cells:
        for out in cell.get("outputs", []) or []:
            text = out.get("data", {}).get("text/plain", "")
            text = "".join(text) if isinstance(text, list) else text
            if text.startswith("Profile: ") and not text.startswith("Profile: full"):
                return text.split()[1]
    return None


def refusal(model: dict, os_path: Path) -> str | None:
    """Why a save of ``model`` into the chapter file ``os_path`` must not happen (None: it may)."""
    import jupytext

    profile = os.environ.get("HNNBOOK_PROFILE", "full")
    if profile != "full":
        return f"this Jupyter server runs under HNNBOOK_PROFILE={profile!r}, and the committed chapter holds the " \
               "full protocol's outputs"
    cells = _cells(model)
    ran = _ran_under(cells)
    if ran:
        return f"its outputs ran under the {ran!r} profile, and the committed chapter holds the full protocol's outputs"
    committed = _config_cell([dict(c) for c in jupytext.read(os_path.with_suffix(".md")).cells])
    if _config_cell(cells) != committed:
        return "its config cell differs from the committed one (the committed chapter's outputs are the committed " \
               "settings')"
    return None


def pre_save(model: dict, path: str, contents_manager, **kwargs) -> None:
    """The Jupyter server's pre-save hook (:data:`SERVER_CONFIG`): a save into a chapter that
    :func:`refusal` names a reason for is written to ``_scratch/`` instead, and refused with an
    HTTP 409 whose message says where it went. Other saves are left alone.

    Raises:
        tornado.web.HTTPError: 409, naming the reason and the scratch copy.
    """
    from tornado.web import HTTPError

    os_path = Path(contents_manager.root_dir) / path.strip("/")
    book = _chapter(os_path)
    if book is None or model.get("type") not in ("notebook", "file"):
        return
    reason = refusal(model, os_path)
    if reason is None:
        return
    scratch = book / SCRATCH / os_path.name
    if model["type"] == "notebook":
        import nbformat

        data = nbformat.writes(nbformat.from_dict(model["content"])).encode()
    else:
        data = (model.get("content") or "").encode()
    _write(scratch, data)
    shown = scratch.relative_to(book)
    chapter = Path(path.strip("/")).with_suffix("").as_posix()
    raise HTTPError(409, f"hnnbook: not saved into {chapter} (its .md and .ipynb): {reason}. Your notebook was saved to {shown} instead "
                         f"(open it there to keep working); the committed book is unchanged.")


def _write(path: Path, data: bytes) -> None:
    """Atomically (a temporary file renamed over it), without importing the store (and torch) into
    the Jupyter server."""
    import tempfile

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


def _jupyter_server_extension_points():
    return [{"module": "hnnbook.lab"}]


def _load_jupyter_server_extension(serverapp) -> None:
    """Run :func:`pre_save` before every save of this server's contents manager, and of the one
    Jupytext's extension puts in its place when it loads after this one (it builds a new one from
    the server's configuration)."""
    serverapp.contents_manager.register_pre_save_hook(pre_save)
    serverapp.config.ContentsManager.pre_save_hook = "hnnbook.lab.pre_save"
    serverapp.log.info("hnnbook: saves into the book's chapters are checked (hnnbook.lab.pre_save)")


def server_config_path() -> Path:
    """This environment's Jupyter server configuration file for the book (a ``.d`` entry beside
    those that extensions install)."""
    import sys

    return Path(sys.prefix) / "etc" / "jupyter" / "jupyter_server_config.d" / "hnnbook.json"


def install_server_config() -> Path:
    """Write :data:`SERVER_CONFIG` where this environment's Jupyter server reads it; returns the file."""
    path = server_config_path()
    _write(path, (json.dumps(SERVER_CONFIG, indent=2) + "\n").encode())
    path.chmod(0o644)
    return path
