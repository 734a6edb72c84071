"""The book builds: every chapter executes and renders, with maths served offline."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from hnnbook.cli import chapters

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_book_builds_with_every_chapter(tmp_path):
    """`jupyter-book build -W -n --keep-going` exits 0 and writes a page per chapter, without tracebacks,
    loading MathJax from the vendored copy."""
    exe = shutil.which("jupyter-book") or str(Path(sys.executable).parent / "jupyter-book")
    proc = subprocess.run([exe, "build", str(ROOT), "--path-output", str(tmp_path),
                           "-W", "-n", "--keep-going"], capture_output=True, text=True, timeout=3600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    html = tmp_path / "_build" / "html"
    for ch in chapters(ROOT):
        page = (html / ch.relative_to(ROOT)).with_suffix(".html")
        text = page.read_text()
        assert "Traceback" not in text, page
        assert "_static/mathjax/es5/tex-mml-chtml.js" in text
    assert (html / "_static" / "mathjax" / "es5" / "tex-mml-chtml.js").exists()
