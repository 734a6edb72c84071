"""The book as a reader meets it: it builds, and every page renders whole in a real browser.

The browser test drives Debian's Chromium (``/usr/bin/chromium``; ``.ci/run`` installs it) with
Playwright, serving the built HTML on 127.0.0.1. It saves a full-page screenshot of each chapter
under ``_build/screenshots/`` for review.
"""

import functools
import http.server
import os
import re
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from hnnbook import scorecard
from hnnbook.cli import chapters

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = os.environ.get("HNNBOOK_CHROMIUM", "/usr/bin/chromium")
#: Chapters that reproduce a paper table (the others go beyond the paper, which has no values there).
PAPER_TABLES = {c.stem for c in scorecard.CHAPTERS if c.part != "root" and not c.hypotheses}
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]


@pytest.fixture(scope="module")
def html(tmp_path_factory):
    """Build the book once (`jupyter-book build -W -n --keep-going`) into a temporary folder
    (``HNNBOOK_BUILT_BOOK=<folder>`` reuses a build there instead, when iterating on these tests)."""
    if os.environ.get("HNNBOOK_BUILT_BOOK"):
        return Path(os.environ["HNNBOOK_BUILT_BOOK"]) / "_build" / "html"
    out = tmp_path_factory.mktemp("book")
    exe = shutil.which("jupyter-book") or str(Path(sys.executable).parent / "jupyter-book")
    proc = subprocess.run([exe, "build", str(ROOT), "--path-output", str(out), "-W", "-n", "--keep-going"],
                          capture_output=True, text=True, timeout=3600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    (out / "build.log").write_text(proc.stdout)
    return out / "_build" / "html"


@pytest.mark.slow
def test_book_builds_with_every_chapter(html):
    """The build exits 0 and writes a page per chapter, without tracebacks, loading MathJax from the
    vendored copy; the execution-status page lists every chapter as executed in this build, with
    its run time, and none as failed."""
    for ch in chapters(ROOT):
        text = (html / ch.relative_to(ROOT)).with_suffix(".html").read_text()
        assert "Traceback" not in text, ch
        assert "_static/mathjax/es5/tex-mml-chtml.js" in text
    assert (html / "_static" / "mathjax" / "es5" / "tex-mml-chtml.js").exists()
    status = (html / "chapters" / "execution.html").read_text()
    assert "Run Time" in status and "❌" not in status
    assert all(f"chapters/{ch.stem}" in status for ch in chapters(ROOT)), "a chapter missing from the status"
    # issue 32: every executed notebook in one archive, linked from the status page; the citation
    # page generated from CITATION.cff; no repository button while repository.url is empty
    import zipfile

    import yaml

    assert 'href="../hnnbook-notebooks.zip"' in status
    with zipfile.ZipFile(html / "hnnbook-notebooks.zip") as z:
        assert {f"chapters/{ch.stem}.ipynb" for ch in chapters(ROOT)} <= set(z.namelist())
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    cite = re.sub(r"<[^>]+>", "", (html / "chapters" / "citation.html").read_text())  # highlighting's spans out
    assert "@software{hnnbook" in cite and cff["title"] in cite and str(cff["version"]) in cite
    assert "github.com" not in (html / "chapters" / "03_long_horizon.html").read_text()
    # the chapters executed side by side: Sphinx reports a parallel read by chunks ("a .. b"), a
    # serial one page by page (a build whose log was not kept, HNNBOOK_BUILT_BOOK, is not checked)
    log = html.parent.parent / "build.log"
    if log.exists():
        assert re.search(r"reading sources.*chapters/\S+ \.\. chapters/", log.read_text()), "the chapters were read serially"


@pytest.fixture(scope="module")
def server(html):
    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args):
            pass

    handler = functools.partial(Quiet, directory=str(html))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()


#: What the page checks in the browser: numbers wrapped over lines, tables that run off the text
#: column or scroll sideways inside their box (a column out of sight), emptied table cells, figures
#: without real alt text, below 2× resolution or drawn at another aspect ratio than their file's.
_LAYOUT_JS = r"""() => {
  const col = document.querySelector('article').getBoundingClientRect();
  const wrapped = [...document.querySelectorAll('.hnn-table span[style*="nowrap"], .hnn-claims span[style*="nowrap"]')]
    .filter(s => s.getClientRects().length > 1).map(s => s.textContent);
  const overflowing = [...document.querySelectorAll('div.hnn-table')]
    .filter(d => d.getBoundingClientRect().right > col.right + 1 || d.scrollWidth > d.clientWidth + 1)
    .map(d => `${d.scrollWidth}/${d.clientWidth} px: ${d.textContent.slice(0, 60)}`);
  const empty = [...document.querySelectorAll('table.hnn td')].filter(td => td.textContent.trim() === '').length;
  const figures = [...document.querySelectorAll('.cell_output img, figure img')].map(i => ({
    alt: i.alt, ratio: i.naturalWidth / Math.max(i.getBoundingClientRect().width, 1),
    aspect: (i.getBoundingClientRect().width / Math.max(i.getBoundingClientRect().height, 1))
            / (i.naturalWidth / Math.max(i.naturalHeight, 1)),
    caption: !!i.closest('figure') && !!i.closest('figure').querySelector('figcaption')}));
  const lum = c => { const [r, g, b] = c.match(/[\d.]+/g).slice(0, 3).map(v => { v /= 255;
    return v <= 0.04045 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4; }); return 0.2126 * r + 0.7152 * g + 0.0722 * b; };
  const contrast = [...document.querySelectorAll('.hnn-badge')].map(b => { const s = getComputedStyle(b);
    const [l1, l2] = [lum(s.color), lum(s.backgroundColor)].sort((x, y) => y - x); return (l1 + 0.05) / (l2 + 0.05); });
  return {wrapped, overflowing, empty, figures, contrast: contrast.length ? Math.min(...contrast) : 21};
}"""


#: Where the front page's first table (the bottom line) ends, and how far it would scroll sideways.
_FIRST_SCREEN_JS = """() => {
  const t = document.querySelector('article div.hnn-table');
  return {bottom: t.getBoundingClientRect().bottom + window.scrollY, scroll: t.scrollWidth - t.clientWidth};
}"""


@pytest.mark.slow
def test_every_page_renders_whole_in_chromium(server):
    """Each TOC page, at 1280 px and at 390 px (a phone): it loads without a console error or a
    failed script; every image has loaded, has a numbered caption and real alt text, and is drawn at
    2× its displayed size or more; maths is typeset by MathJax (no raw `$$`); no cell output shows a
    traceback or an error; no table cell is empty, no table runs off the text column or scrolls
    sideways in its box (issue 32: cards where a table is too wide), no number wraps, no figure
    is drawn at another aspect ratio than its file's, every verdict badge's text contrasts with its
    colour at 4.5:1 or more (WCAG AA, from the colours the browser draws); no request leaves 127.0.0.1; each results chapter shows a paper-vs-ours table and claim
    verdicts; at 1280 px the front page's bottom line (every headline claim's verdicts) ends within
    the first 900 px without sideways scrolling (issue 29). Full-page screenshots of both widths go to ``_build/screenshots/``."""
    from playwright.sync_api import sync_playwright

    shots = ROOT / "_build" / "screenshots"
    shots.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS, headless=True)
        requests, errors = [], []
        for width in (1280, 390):
            page = browser.new_page(viewport={"width": width, "height": 900})
            page.on("request", lambda r: requests.append(r.url))
            page.on("console", lambda m, p=page: errors.append(f"{p.url}: {m.text}") if m.type == "error" else None)
            page.on("pageerror", lambda e, p=page: errors.append(f"{p.url}: {e}"))
            for ch in chapters(ROOT):
                url = f"{server}/{ch.relative_to(ROOT).with_suffix('.html').as_posix()}"
                resp = page.goto(url, wait_until="load")
                assert resp is not None and resp.ok, url
                page.wait_for_function("window.MathJax && MathJax.startup && MathJax.startup.promise")
                page.evaluate("MathJax.startup.promise")
                broken = page.evaluate("[...document.images].filter(i => !(i.complete && i.naturalWidth > 0))"
                                       ".map(i => i.src)")
                assert broken == [], (ch.name, broken)
                assert page.locator("mjx-container").count() > 0, f"{ch.name}: no typeset maths"
                body = page.inner_text("article")
                assert "$$" not in body and "\\frac" not in body, f"{ch.name}: raw TeX on the page"
                outputs = " ".join(page.locator(".cell_output").all_inner_texts())
                assert "Traceback" not in outputs and "Error" not in outputs, ch.name
                if not ch.stem.startswith("00"):
                    assert "Claim checks:" in body or "verdict" in body, f"{ch.name}: no claim verdicts"
                if ch.stem in PAPER_TABLES:
                    assert page.locator("table th", has_text="paper").count() > 0, f"{ch.name}: no paper column"
                layout = page.evaluate(_LAYOUT_JS)
                assert layout["wrapped"] == [], (ch.name, width, "numbers wrapped", layout["wrapped"][:3])
                assert layout["overflowing"] == [], (ch.name, width, "tables off the page", layout["overflowing"])
                assert layout["empty"] == 0, (ch.name, width, f"{layout['empty']} empty table cells")
                assert layout["contrast"] >= 4.5, (ch.name, "a verdict badge below WCAG AA contrast", layout["contrast"])
                for fig in layout["figures"]:
                    assert fig["caption"] and len(fig["alt"]) > 20 and not fig["alt"].endswith(".png"), (ch.name, fig)
                    assert fig["ratio"] >= 1.9, (ch.name, width, "figure below 2x resolution", fig)
                    assert abs(fig["aspect"] - 1) < 0.02, (ch.name, width, "figure distorted", fig)
                if ch.stem.startswith("00") and width == 1280:  # the bottom line answers on the first screen
                    first = page.evaluate(_FIRST_SCREEN_JS)
                    assert first["bottom"] <= 900 and first["scroll"] <= 1, ("the bottom line is not on the first "
                                                                           "screen at 1280 px", first)
                page.screenshot(path=str(shots / f"{ch.stem}-{width}px.png"), full_page=True)
            page.close()
        browser.close()
    assert errors == [], errors[:5]
    off = [u for u in requests if not u.startswith(server) and not u.startswith("data:")]
    assert off == [], off[:5]


@pytest.mark.slow
def test_the_pdf_holds_every_page_and_figure(html, tmp_path):
    """Issue 32: ``python -m hnnbook pdf`` prints the built book into one PDF: a bookmark per
    page of ``_toc.yml`` in its order, each chapter's title in its text, and at least as many
    images as the HTML pages have figures."""
    from pypdf import PdfReader

    from hnnbook.cli import main
    from hnnbook.pdf import pages

    out = tmp_path / "book.pdf"
    assert main(["pdf", "--html", str(html), "--out", str(out)]) == 0
    reader = PdfReader(out)
    titles = [item.title for item in reader.outline]
    assert len(titles) == len(pages(ROOT))
    import unicodedata

    text = unicodedata.normalize("NFKC", " ".join(page.extract_text() for page in reader.pages))  # ligatures: ﬁ → fi
    for name, title in zip(pages(ROOT), titles, strict=True):  # each title's words, its number aside
        words = [w for w in title.split() if not w.rstrip(".").isdigit()][:3]
        assert " ".join(words) in " ".join(text.split()), (name, title)
    figures = sum((html / f"{name}.html").read_text().count("<img ") for name in pages(ROOT))
    images = sum(len(page.images) for page in reader.pages)
    assert figures > 20 and images >= figures, (images, figures)


def _pages_extension():
    import importlib.util

    spec = importlib.util.spec_from_file_location("hnnbook_pages", ROOT / "_ext" / "hnnbook_pages.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_pages_are_dealt_round_robin_into_sphinxs_chunks():
    """The parallel read's chunks each take every k-th page (k chunks) while the chunks keep
    Sphinx's sizes, each page exactly once; a build may use as many workers as it has cores."""
    from sphinx.util.parallel import make_chunks

    ext = _pages_extension()
    for n, nproc in ((20, 2), (7, 2), (3, 2), (0, 2), (20, 16), (17, 3)):
        names = [f"p{i:02d}" for i in range(n)]
        dealt = ext.deal(names, nproc)
        assert sorted(dealt) == names
        assert [len(c) for c in make_chunks(dealt, nproc)] == [len(c) for c in make_chunks(names, nproc)]
    pages = [f"p{i:02d}" for i in range(20)]
    assert make_chunks(ext.deal(pages, 2), 2) == [pages[0::2], pages[1::2]]
    assert make_chunks(ext.deal(pages[:7], 2), 2) == [["p00", "p03", "p05"], ["p01", "p04", "p06"], ["p02"]]
    assert ext.workers() >= 1
    import types

    for nproc, expect in ((1, pages), (2, pages[0::2] + pages[1::2])):  # a serial read keeps Sphinx's order
        docnames = list(pages)
        ext._deal_pages(types.SimpleNamespace(parallel=nproc), None, docnames)
        assert docnames == expect


def test_the_citation_is_made_from_citation_cff_and_the_buttons_follow_the_repository_url():
    """Issue 32: the citation page's reference and BibTeX entry carry CITATION.cff's authors,
    title, version and year; the repository, issues and edit buttons are switched on exactly where
    ``repository.url`` gives an address."""
    import types

    import yaml

    ext = _pages_extension()
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    reference, bibtex = ext.citation(cff)
    assert cff["title"] in reference and str(cff["version"]) in bibtex and bibtex.startswith("@software{hnnbook,")
    assert f"year = {{{str(cff['date-released'])[:4]}}}" in bibtex
    for url, on in (("", False), ("https://example.org/hnnbook", True)):
        config = types.SimpleNamespace(html_theme_options={"repository_url": url, "use_repository_button": False})
        ext._repository_buttons(None, config)
        assert config.html_theme_options["use_repository_button"] is on
