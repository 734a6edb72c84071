"""A small Sphinx extension of the book's own (``sphinx: local_extensions`` in ``_config.yml``).

- Each script a page loads is loaded once. Jupyter Book 1.x registers every ``.js`` file under a
  static path as a page script, and some extensions register their inline configuration twice
  (``const THEBE_JS_URL`` declared twice is a console error); the vendored MathJax lives under
  ``_vendor/`` (copied by ``html_extra_path``, which Jupyter Book does not scan), and any script
  registered twice with the same file or the same body is dropped after its first load.
- Each chapter page's download menu offers the executed notebook of this build
  (``_build/jupyter_execute``), copied into ``_sources/``.
- A figure keeps its aspect ratio at every width: myst-nb gives each image the width and height
  of its retina metadata, and a fixed height beside a width that shrinks with the column distorts
  it; the height is dropped (the width stays, as the image's largest size).
- The citation page (``chapters/citation.md``) shows ``CITATION.cff`` as a reference and as a
  BibTeX entry, generated from the file at each build.
- An archive of every executed notebook, ``hnnbook-notebooks.zip``, at the book's root (the
  execution-status page links it).
- The repository, issues and edit buttons appear where ``repository.url`` in ``_config.yml`` is
  set (Jupyter Book refuses them without an address, so ``_config.yml`` leaves them off).
- The chapters execute two (or as many as the build may use cores) at a time: Sphinx's parallel
  read, which ``jupyter-book build`` has no option for, is switched on here (myst-nb executes a
  notebook as it reads the page). Two extensions Jupyter Book loads do not declare themselves
  safe for it and would force a serial read: ``sphinx_multitoc_numbering`` only replaces how
  section numbers are assigned, which Sphinx runs once on the merged environment, and
  ``sphinx_jupyterbook_latex``'s read-time transforms touch the page's own doctree alone, so both
  are declared safe. The pages are dealt round-robin into Sphinx's chunks, so that neighbouring
  (similar) chapters run side by side rather than one chunk holding all the book's first half.
- The chapters' kernels run over IPC sockets in a private folder, not TCP (where ipykernel warns
  at every start that the kernel's traffic is unencrypted): myst-nb starts them through
  nbclient's default kernel manager, which is this one.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import uuid
from pathlib import Path

from docutils import nodes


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


def citation(cff: dict) -> tuple[str, str]:
    """``(reference, bibtex)``: a CITATION.cff's authors, title, version, year and address."""
    names = [a.get("name") or " ".join(filter(None, (a.get("given-names"), a.get("family-names"))))
             for a in cff.get("authors", [])]
    year = str(cff.get("date-released", ""))[:4]
    url = cff.get("repository-code") or cff.get("url") or ""
    reference = (f"{', '.join(names)} ({year}). *{cff['title']}* (version {cff.get('version', '')})."
                 + (f" <{url}>" if url else ""))
    fields = {"author": " and ".join(f"{{{n}}}" for n in names), "title": f"{{{cff['title']}}}",
              "year": year, "version": str(cff.get("version", "")), "note": f"{{{cff.get('message', '').strip()}}}"}
    if url:
        fields["url"] = url
    body = ",\n".join(f"  {k} = {{{v}}}" if not v.startswith("{") else f"  {k} = {v}" for k, v in fields.items())
    return reference, f"@software{{hnnbook,\n{body}\n}}"


def _citation_page(app, docname, source):
    marker = "<!-- hnnbook: citation -->"
    if docname != "chapters/citation" or marker not in source[0]:
        return
    import yaml

    cff_path = Path(app.srcdir) / "CITATION.cff"
    reference, bibtex = citation(yaml.safe_load(cff_path.read_text()))
    source[0] = source[0].replace(marker, f"{reference}\n\n```bibtex\n{bibtex}\n```\n\nThe file itself:\n\n"
                                          f"```yaml\n{cff_path.read_text().rstrip()}\n```\n")


def _archive_notebooks(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    import zipfile

    with zipfile.ZipFile(Path(app.outdir) / "hnnbook-notebooks.zip", "w", zipfile.ZIP_DEFLATED) as z:
        for nb in sorted(_executed(app).rglob("*.ipynb")):
            z.write(nb, nb.relative_to(_executed(app)).as_posix())


def _repository_buttons(app, config):
    options = config.html_theme_options
    if options.get("repository_url"):
        for button in ("use_repository_button", "use_issues_button", "use_edit_page_button"):
            options[button] = True


def _keep_aspect(app, doctree, docname):
    for image in doctree.findall(nodes.image):
        if "width" in image and "height" in image:
            del image["height"]


def _kernels_over_ipc(app):
    """nbclient's default kernel manager (``jupyter_client.AsyncKernelManager``, looked up when a
    notebook executes), with IPC sockets under a folder of this build's own, removed at its end."""
    import jupyter_client
    from traitlets import default

    folder = tempfile.mkdtemp(prefix="hnnbook-kernels-")
    app.connect("build-finished", lambda app, exc: shutil.rmtree(folder, ignore_errors=True))

    class IPCKernelManager(jupyter_client.AsyncKernelManager):
        @default("transport")
        def _transport_default(self):
            return "ipc"

        @default("ip")
        def _ip_default(self):
            return os.path.join(folder, uuid.uuid4().hex[:12])

    jupyter_client.AsyncKernelManager = IPCKernelManager


#: Extensions Jupyter Book loads that do not declare parallel reading safe, though they are (the
#: module's docstring says why).
PARALLEL_SAFE = ("sphinx_multitoc_numbering", "sphinx_jupyterbook_latex")


def workers() -> int:
    """How many pages execute at a time: the cores this build may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _declare_parallel_safe(app):
    for name in PARALLEL_SAFE:
        if name in app.extensions and app.extensions[name].parallel_read_safe is None:
            app.extensions[name].parallel_read_safe = True


def deal(docnames: list[str], nproc: int) -> list[str]:
    """``docnames`` reordered so that Sphinx's contiguous chunks (``make_chunks``) each receive
    every k-th page, k the number of chunks, rather than a run of neighbours."""
    from sphinx.util.parallel import make_chunks

    sizes = [len(c) for c in make_chunks(docnames, nproc)]
    chunks = [[] for _ in sizes]
    slots = (i for r in range(max(sizes, default=0)) for i in range(len(chunks)) if r < sizes[i])
    for name, i in zip(docnames, slots, strict=True):
        chunks[i].append(name)
    return [name for chunk in chunks for name in chunk]


def _deal_pages(app, env, docnames):
    if app.parallel > 1:  # a serial read keeps Sphinx's order
        docnames[:] = deal(list(docnames), app.parallel)


def setup(app):
    app.parallel = max(app.parallel, workers())
    app.connect("builder-inited", _declare_parallel_safe)
    app.connect("env-before-read-docs", _deal_pages)
    _kernels_over_ipc(app)
    app.connect("config-inited", _repository_buttons)
    app.connect("source-read", _citation_page)
    app.connect("build-finished", _archive_notebooks)
    app.connect("doctree-resolved", _keep_aspect)
    app.connect("html-page-context", _offer_notebook, priority=400)  # before the theme draws its buttons
    app.connect("html-page-context", _dedupe_scripts, priority=900)  # after every extension added its scripts
    app.connect("build-finished", _copy_notebooks)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
