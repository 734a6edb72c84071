"""The chapters: thin callers of hnnbook, paired with executed notebooks, in the TOC."""

import ast
import json
import re
from pathlib import Path

import jupytext
import pytest

from hnnbook import scorecard
from hnnbook.cli import chapters

ROOT = Path(__file__).resolve().parent.parent
CHAPTERS = chapters(ROOT)
ALLOWED_IMPORTS = {"hnnbook", "dataclasses"}


def _cells(nb, kind):
    return [c.source.strip() for c in nb.cells if c.cell_type == kind]


def test_toc_lists_every_chapter():
    """Every chapter notebook (a .md with a Jupytext header) is in _toc.yml, every TOC entry exists,
    and the three plain pages, the references, the execution status and the citation, are listed too."""
    import yaml

    notebooks = [p for p in (ROOT / "chapters").glob("*.md") if "\njupytext:" in p.read_text().split("\n---", 1)[0]]
    assert sorted(p.name for p in CHAPTERS) == sorted(p.name for p in notebooks)
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text())
    files = [toc["root"]] + [c["file"] for part in toc["parts"] for c in part["chapters"]]
    assert all((ROOT / f"{f}.md").exists() for f in files)
    assert sorted(set(files) - {f"chapters/{p.stem}" for p in CHAPTERS}) == ["chapters/citation", "chapters/execution", "chapters/references"]


def test_the_toc_is_the_chapter_registry():
    """``_toc.yml`` lists the registered chapters (hnnbook.scorecard.CHAPTERS), each in its part, in
    the registry's order, under the part's caption; a chapter file that is not registered fails."""
    import yaml

    toc = yaml.safe_load((ROOT / "_toc.yml").read_text())
    roots = [c.stem for c in scorecard.CHAPTERS if c.part == "root"]
    assert [toc["root"]] == [f"chapters/{s}" for s in roots]
    for key, caption in scorecard.PARTS.items():
        if caption is None:
            continue
        part = next(p for p in toc["parts"] if p["caption"] == caption)
        assert [c["file"] for c in part["chapters"]] == [f"chapters/{c.stem}" for c in scorecard.CHAPTERS
                                                         if c.part == key], caption
    assert [p.stem for p in CHAPTERS] == [c.stem for c in scorecard.CHAPTERS]


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.stem)
def test_md_and_ipynb_have_same_inputs(path):
    """The paired .ipynb has exactly the .md's code and markdown cells (run `python -m hnnbook notebooks`)."""
    md, ipynb = jupytext.read(path), jupytext.read(path.with_suffix(".ipynb"))
    for kind in ("code", "markdown"):
        assert _cells(md, kind) == _cells(ipynb, kind), f"{path.name}: {kind} cells differ from the .ipynb"


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.stem)
def test_notebook_is_executed(path):
    """Every code cell of the committed .ipynb has been executed, in order, without errors."""
    nb = json.loads(path.with_suffix(".ipynb").read_text())
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert [c["execution_count"] for c in code] == list(range(1, len(code) + 1))
    for c in code:
        assert not [o for o in c["outputs"] if o["output_type"] == "error"]
        assert "Traceback" not in json.dumps(c["outputs"])


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.stem)
def test_chapter_is_thin(path):
    """No def/class, no sys.path tricks, no shell escapes; imports only hnnbook (and dataclasses)."""
    for src in _cells(jupytext.read(path), "code"):
        assert not re.search(r"^\s*[!%]", src, re.M), "shell escape or magic in a chapter"
        assert "sys.path" not in src
        tree = ast.parse(src)
        for node in ast.walk(tree):
            assert not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)), \
                f"{path.name}: definitions belong in hnnbook"
            if isinstance(node, ast.Import):
                assert {a.name.split(".")[0] for a in node.names} <= ALLOWED_IMPORTS
            if isinstance(node, ast.ImportFrom):
                assert node.module.split(".")[0] in ALLOWED_IMPORTS


#: Chapters that go beyond the paper (it proposes these and reports no numbers): their checks are
#: hypotheses of ours, each stating what it expects and judged by our interval (issue 29), and no
#: table has paper values (the chapter registry says which).
BEYOND = {c.stem for c in scorecard.CHAPTERS if c.hypotheses}


@pytest.mark.parametrize("path", [p for p in CHAPTERS if p.stem in BEYOND], ids=lambda p: p.stem)
def test_chapter_beyond_the_paper_says_what_the_paper_says(path):
    nb = json.loads(path.with_suffix(".ipynb").read_text())
    text = json.dumps([c.get("outputs", []) for c in nb["cells"]])
    assert "Claim checks:" in text
    if path.stem != "11_exact_references":  # the paper proposes these and reports no number
        assert "Hypotheses of ours" in text and "(ours) expects" in text
        assert any(t in text for t in ("supported", "contradicted", "inconclusive"))


@pytest.mark.parametrize("path", [p for p in CHAPTERS if not p.stem.startswith("00") and p.stem not in BEYOND],
                         ids=lambda p: p.stem)
def test_chapter_shows_paper_beside_ours_and_claims(path):
    """Each results chapter displays claim checks and at least one table with the paper's values
    beside ours, filled: a column headed by the paper with a value under it, or (ours and the
    paper's interleaved) a row marked "paper" with values in it."""
    nb = json.loads(path.with_suffix(".ipynb").read_text())
    text = json.dumps([c.get("outputs", []) for c in nb["cells"]])
    assert "Claim checks:" in text
    markdown = ["".join(o["data"]["text/markdown"]) if isinstance(o["data"]["text/markdown"], list)
                else o["data"]["text/markdown"] for c in nb["cells"] for o in c.get("outputs", [])
                if "text/markdown" in o.get("data", {})]
    filled = False
    for md in markdown:
        lines = [ln for ln in md.splitlines() if ln.startswith("|")]
        if len(lines) < 3 or not set(lines[1]) <= set("|-"):
            continue
        def cells_of(line):  # split on the cell borders, not on an escaped "\|" inside a cell
            return [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]

        head = cells_of(lines[0])
        cols = [i for i, h in enumerate(head) if "paper" in h.lower() and "ours" not in h.lower()]
        for row in lines[2:]:
            cells = cells_of(row)
            filled |= any(i < len(cells) and cells[i] not in ("", "—", "-") for i in cols)
            filled |= "paper" in cells[1:2] and any(any(ch.isdigit() for ch in c) for c in cells[2:])
    assert filled, f"{path.name}: no table shows a paper value beside ours"


@pytest.mark.parametrize("path", [p for p in CHAPTERS if not p.stem.startswith("00")], ids=lambda p: p.stem)
def test_the_banner_names_every_config_the_chapter_sets(path):
    """Issue 32: the banner under a chapter's config cell is handed every config that cell sets
    (each name assigned from ``hb.config``), so it lists every experiment the chapter runs."""
    cell = next(src for src in _cells(jupytext.read(path), "code") if "hb.book.banner(" in src)
    tree = ast.parse(cell)
    configs = {t.id for node in ast.walk(tree) if isinstance(node, ast.Assign) and "hb.config." in ast.unparse(node.value)
               for t in node.targets if isinstance(t, ast.Name)}
    call = next(n for n in ast.walk(tree) if isinstance(n, ast.Call) and ast.unparse(n.func) == "hb.book.banner")
    named = {n.id for arg in call.args for n in ast.walk(arg) if isinstance(n, ast.Name)}
    assert configs and configs <= named, (path.name, configs - named)


def test_nbval_tolerates_another_cpus_round_off_and_nothing_else():
    """The chapters' stored outputs are compared with the new ones exactly but for their decimal
    numbers, which may move by another CPU's round-off (tests/conftest.py): seen between an AMD
    EPYC and an Intel Xeon, it passes; a changed digit of a result, a word or an integer fails."""
    from conftest import numbers_agree

    assert numbers_agree("1.0033058976535057e-07", "1.0033059082182179e-07")  # chapter 11, the two CPUs
    assert numbers_agree("drift 5.55 × 10⁻¹⁶ of H", "drift 4.44 × 10⁻¹⁶ of H")  # ulps of an O(1) energy
    assert not numbers_agree("9.66 × 10⁻¹⁰", "9.67 × 10⁻¹⁰")  # a printed digit of a result
    assert not numbers_agree("0.5012", "0.5013")
    assert not numbers_agree("3 of 5 seeds", "4 of 5 seeds")  # counts are exact
    assert not numbers_agree("supported 0.5", "contradicted 0.5")
    assert not numbers_agree("1.0 2.0", "1.0")
