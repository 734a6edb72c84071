"""A small Sphinx extension of the book's own (``sphinx: local_extensions`` in ``_config.yml``).

- Each script a page loads is loaded once. Jupyter Book 1.x registers every ``.js`` file under a
  static path as a page script, and some extensions register their inline configuration twice
  (``const THEBE_JS_URL`` declared twice is a console error); the vendored MathJax lives under
  ``_vendor/`` (copied by ``html_extra_path``, which Jupyter Book does not scan), and any script
  registered twice with the same file or the same body is dropped after its first load.
- Each chapter page's download menu offers the executed notebook of this build
  (``_build/jupyter_execute``), copied into ``_sources/``.
"""

from __future__ import annotations

import shutil
from pathlib import Path


def _dedupe_scripts(app, pagename, templatename, context, doctree):
    seen, kept = set(), []
    for js in context.get("script_files", []):
        filename = str(getattr(js, "filename", js) or "").split("?")[0]
        attrs = getattr(js, "attributes", {})
        key = (filename, attrs.get("body", ""), attrs.get("type", ""))  # not the priority: a repeat is a repeat
        if key == ("", "", ""):
            kept.append(js)
            continue
        if key in seen:
            continue
        seen.add(key)
        kept.append(js)
    context["script_files"] = kept


def _executed(app) -> Path:
    return Path(app.outdir).parent / "jupyter_execute"


def _offer_notebook(app, pagename, templatename, context, doctree):
    if (_executed(app) / f"{pagename}.ipynb").exists():
        context["ipynb_source"] = f"{pagename}.ipynb"


def _copy_notebooks(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    for nb in _executed(app).rglob("*.ipynb"):
        target = Path(app.outdir) / "_sources" / nb.relative_to(_executed(app))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(nb, target)


def setup(app):
    app.connect("html-page-context", _offer_notebook, priority=400)  # before the theme draws its buttons
    app.connect("html-page-context", _dedupe_scripts, priority=900)  # after every extension added its scripts
    app.connect("build-finished", _copy_notebooks)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
