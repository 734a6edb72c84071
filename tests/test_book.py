"""The book as a reader meets it: it builds, and every page renders whole in a real browser.

The browser test drives Debian's Chromium (``/usr/bin/chromium``; ``.ci/run`` installs it) with
Playwright, serving the built HTML on 127.0.0.1. It saves a full-page screenshot of each chapter
under ``_build/screenshots/`` for review.
"""

import functools
import http.server
import os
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
#: column, emptied table cells, figures without real alt text or below 2× resolution.
_LAYOUT_JS = """() => {
  const col = document.querySelector('article').getBoundingClientRect();
  const wrapped = [...document.querySelectorAll('.hnn-table span[style*="nowrap"], .hnn-claims span[style*="nowrap"]')]
    .filter(s => s.getClientRects().length > 1).map(s => s.textContent);
  const overflowing = [...document.querySelectorAll('div.hnn-table')]
    .filter(d => d.getBoundingClientRect().right > col.right + 1).map(d => d.textContent.slice(0, 60));
  const empty = [...document.querySelectorAll('table.hnn td')].filter(td => td.textContent.trim() === '').length;
  const figures = [...document.querySelectorAll('.cell_output img, figure img')].map(i => ({
    alt: i.alt, ratio: i.naturalWidth / Math.max(i.getBoundingClientRect().width, 1),
    caption: !!i.closest('figure') && !!i.closest('figure').querySelector('figcaption')}));
  return {wrapped, overflowing, empty, figures};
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
    traceback or an error; no table cell is empty, no table runs off the text column, no number
    wraps; no request leaves 127.0.0.1; each results chapter shows a paper-vs-ours table and claim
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
                for fig in layout["figures"]:
                    assert fig["caption"] and len(fig["alt"]) > 20 and not fig["alt"].endswith(".png"), (ch.name, fig)
                    assert fig["ratio"] >= 1.9, (ch.name, width, "figure below 2x resolution", fig)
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
