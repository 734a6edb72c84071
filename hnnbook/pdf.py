"""The whole book as one PDF, from the built HTML book: ``python -m hnnbook pdf``.

Jupyter Book's own PDF builders need either LaTeX or pyppeteer's downloaded Chromium (neither is
on the book's machines); this prints each page of the HTML build, in ``_toc.yml``'s order, with
the Chromium that the browser test drives (Debian's ``/usr/bin/chromium`` through Playwright,
maths typeset by the vendored MathJax first), and joins the pages into one file with pypdf, one
bookmark per page. Nothing is executed: the PDF shows the outputs of the HTML build it is given.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

#: Debian's Chromium (``HNNBOOK_CHROMIUM`` names another).
CHROMIUM = os.environ.get("HNNBOOK_CHROMIUM", "/usr/bin/chromium")
_FLAGS = ["--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking"]


def pages(book: Path) -> list[str]:
    """Every page of ``_toc.yml``, in book order (its root, then each part's files), as
    ``chapters/NN_name`` without a suffix."""
    import yaml

    toc = yaml.safe_load((book / "_toc.yml").read_text())
    files = [toc["root"]]
    for part in toc.get("parts", [{"chapters": toc.get("chapters", [])}]):
        files += [c["file"] for c in part.get("chapters", [])]
    return files


def build(html: Path, out: Path, book: Path) -> list[str]:
    """Print every page of the HTML build ``html`` (``_build/html``) into the PDF ``out``; returns
    the bookmark titles (each page's title, in book order).

    Raises:
        FileNotFoundError: a page of ``_toc.yml`` is not in ``html`` (build the book first).
    """
    from playwright.sync_api import sync_playwright
    from pypdf import PdfWriter

    missing = [p for p in pages(book) if not (html / f"{p}.html").exists()]
    if missing:
        raise FileNotFoundError(f"{html / missing[0]}.html is not built: run `jupyter-book build .` first")
    titles, writer = [], PdfWriter()
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=_FLAGS, headless=True)
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        page.emulate_media(media="print")
        for i, name in enumerate(pages(book)):
            page.goto((html / f"{name}.html").resolve().as_uri(), wait_until="load")
            if page.locator('script[src*="mathjax"]').count():  # a page without maths loads no MathJax
                page.wait_for_function("window.MathJax && MathJax.startup && MathJax.startup.promise")
                page.evaluate("MathJax.startup.promise")
            title = page.locator("article h1").first.inner_text().strip().rstrip("#").strip()
            part = Path(tmp) / f"{i:02d}.pdf"
            page.pdf(path=str(part), format="A4", print_background=True,
                     margin={"top": "14mm", "bottom": "14mm", "left": "12mm", "right": "12mm"})
            writer.append(str(part), outline_item=title)
            titles.append(title)
        browser.close()
        writer.add_metadata({"/Title": "hnnbook: " + titles[0]})
        out.parent.mkdir(parents=True, exist_ok=True)
        with open(out, "wb") as f:
            writer.write(f)
    return titles
