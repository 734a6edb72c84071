"""CONTRIBUTING.md's lists of places to touch name files that exist and symbols they hold."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GUIDE = (ROOT / "CONTRIBUTING.md").read_text()
LINE = re.compile(r"^- `([^`]+)`: (.+)$")


def _entries(guide: str) -> list[tuple[str, list[str]]]:
    """``(path, symbols)`` of every ``- `path`: `symbol`, ...`` line."""
    return [(m.group(1), re.findall(r"`([^`]+)`", m.group(2)))
            for m in map(LINE.match, guide.splitlines()) if m]


def _missing(guide: str) -> list[str]:
    """``"path: symbol"`` for each symbol a named file does not hold (or a file that is gone)."""
    out = []
    for path, symbols in _entries(guide):
        text = (ROOT / path).read_text() if (ROOT / path).exists() else ""
        out += [f"{path}: {s}" for s in symbols if s not in text]
    return out


def test_every_place_the_guide_names_exists_and_holds_its_symbols():
    sections = GUIDE.split("\n## ")[1:]
    assert len(sections) == 4 and all(_entries(s) for s in sections)  # every section's list was parsed
    assert _missing(GUIDE) == []


def test_the_guide_fails_on_a_place_that_moved():
    """The check can fail: a symbol its file no longer holds, and a file that is gone, are reported."""
    moved = GUIDE.replace("`CHAPTERS`", "`CHAPTERZ`").replace("`hnnbook/reference.py`", "`hnnbook/gone.py`")
    assert _missing(moved) == ["hnnbook/scorecard.py: CHAPTERZ", "hnnbook/gone.py: plain_field"]
