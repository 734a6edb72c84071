"""What a reader sees: numbers with digits set by their uncertainty, HTML tables whose every cell
keeps its value, verdict badges that link to their check, and a banner that names the profile."""

import dataclasses
import re
from html.parser import HTMLParser

import pytest

from hnnbook import config as C
from hnnbook.book import TIERS, Claim, Claims, Estimate, Report, Table, banner, pm, reported


@pytest.mark.parametrize("mean, std, text", [
    (4.73e-4, 0.67e-4, "(4.7 ± 0.7) × 10⁻⁴"),      # leading digits 670: one significant digit
    (2.13e-4, 0.12e-4, "(2.13 ± 0.12) × 10⁻⁴"),    # leading digits 120: two
    (89.0, 440.0, "(1 ± 4) × 10²"),                # a spread wider than the value: the value's digits go
    (15.8, 3.2, "15.8 ± 3.2"),
    (0.5, 0.0, "0.5000"),                          # one seed: no spread, four significant digits
])
def test_our_digits_follow_the_uncertainty(mean, std, text):
    assert pm(mean, std) == text


def test_the_papers_values_keep_the_papers_digits():
    assert reported(4.73e-4, 0.67e-4) == "(4.73 ± 0.67) × 10⁻⁴"


class _Cells(HTMLParser):
    """The text of every <td>/<th>, row by row, and the links."""

    def __init__(self):
        super().__init__()
        self.rows, self.links, self._cell = [], [], None

    def handle_starttag(self, tag, attrs):
        if tag == "tr":
            self.rows.append([])
        elif tag in ("td", "th"):
            self._cell = ""
        elif tag == "a":
            self.links.append(dict(attrs)["href"])

    def handle_endtag(self, tag):
        if tag in ("td", "th"):
            self.rows[-1].append(self._cell)
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data


def test_an_html_table_keeps_every_value_escaped_and_numbers_on_one_line():
    """Issue 16: a cell holding "|" or "<" keeps its value; a number never wraps; a verdict is a badge."""
    t = Table(("quantity", "ours", "verdict"), (("mean |∂²H/∂q∂p| <x>", "(4.7 ± 0.7) × 10⁻⁴", TIERS[3]),),
              links=("03_long_horizon.html#long_horizon-claim-1",))
    out = t._repr_html_()
    cells = _Cells()
    cells.feed(out)
    assert cells.rows == [["quantity", "ours", "verdict"], ["mean |∂²H/∂q∂p| <x>", "(4.7 ± 0.7) × 10⁻⁴", f"✗ {TIERS[3]}"]]
    assert cells.links == ["03_long_horizon.html#long_horizon-claim-1"]
    assert '<span style="white-space:nowrap">(4.7 ± 0.7) × 10⁻⁴</span>' in out
    assert 'class="hnn-badge"' in out
    with pytest.raises(ValueError, match="links has 2 entries"):
        Table(("a",), (("1",),), links=("x", "y"))


def test_a_table_is_drawn_as_cards_by_its_shape_each_value_labelled_by_its_header():
    """Issue 32: the narrowest width a table can take is estimated from its unbreakable runs (a
    number whole, a verdict's badge, a text's longest word); one that fits a phone is a plain
    table, one wider than the text column at 1280 px is cards everywhere, one between is cards
    below the first container width that holds it. Every cell carries its header as the label a
    card shows."""
    from hnnbook.book import _CARDS_ALWAYS, _PX_CHAR, _PX_COLUMN, _unbreakable, layout

    assert _unbreakable("(4.7 ± 0.7) × 10⁻⁴") == 18 and _unbreakable("a rather long sentence") == 8
    assert _unbreakable(TIERS[0] + " (54.2× [37×, 79.4×])") == len("54.2× [37×, 79.4×]")
    assert _unbreakable(TIERS[1]) == len("direction,") + 2  # a badge wraps between words
    assert layout(("T", "ours"), (("5", "1.2 × 10⁻⁴"),))[0] == "plain"
    kind, px = layout(("T", "ours", "paper"), (("5", "(1.21 ± 0.31) × 10⁻⁴", "(1.20 ± 0.30) × 10⁻⁴"),))
    assert px == int((1 + 20 + 20) * _PX_CHAR + 3 * _PX_COLUMN) and kind == "stack-400"
    wide = tuple(f"column {i}" for i in range(12))
    kind, px = layout(wide, (tuple("(1.21 ± 0.31) × 10⁻⁴" for _ in wide),))
    assert kind == "cards" and px > _CARDS_ALWAYS
    out = Table(wide, (tuple("(1.21 ± 0.31) × 10⁻⁴" for _ in wide),), "wide")._repr_html_()
    assert 'class="hnn-table hnn-cards"' in out and out.count('data-label="column 11"') == 1
    assert 'class="hnn-table hnn-plain"' in Table(("T", "x"), (("1", "2"),))._repr_html_()


def test_the_stylesheet_draws_cards_for_every_class_layout_can_give():
    """The card rules of ``_static/hnnbook.css`` are :func:`hnnbook.book.card_css`'s text, which
    has one block per ``hnn-stack-<px>`` that :func:`layout` can return, at that width: a
    breakpoint changed in the code and not in the stylesheet (or the reverse) fails here."""
    from pathlib import Path

    from hnnbook.book import _STACK_BELOW, card_css

    sheet = (Path(__file__).parents[1] / "_static" / "hnnbook.css").read_text()
    assert card_css() in sheet, f"_static/hnnbook.css lacks hnnbook.book.card_css()'s text:\n{card_css()}"
    for px in _STACK_BELOW[1:]:
        block = re.search(rf"@container \(max-width: {px}px\) \{{(.*?)\n\}}", sheet, re.S)
        assert block and block[1].count(f"div.hnn-stack-{px} ") == 7 and "hnn-stack" not in block[1].replace(
            f"hnn-stack-{px}", "")
    assert sheet.count("div.hnn-cards ") == 7 and len(re.findall(r"@container", sheet)) == len(_STACK_BELOW) - 1


def test_each_claim_has_the_anchor_the_scorecard_links_to():
    claims = Claims((Claim("c", "q", 2.0, Estimate(2.0, 1.0, 3.0)), Claim("d", "q", 2.0, Estimate(9.0, 8.0, 10.0))))
    report = Report("long_horizon", claims=claims)
    html = report.claims._repr_html_()
    assert re.findall(r'id="([^"]+)"', html) == ["long_horizon-claim-1", "long_horizon-claim-2"]
    assert report.glued["claims_total"] == 2 and report.glued["claims_reproduced"] == 1


def test_the_scorecard_links_every_check_to_its_chapter_page():
    from hnnbook.scorecard import _page

    assert _page("long_horizon") == "03_long_horizon.html"
    assert _page("statistics") == "13_statistics.html"


def test_the_banner_warns_off_the_papers_protocol_and_names_no_absolute_path(monkeypatch):
    monkeypatch.delenv("HNNBOOK_PROFILE", raising=False)
    monkeypatch.delenv("HNNBOOK_STORE", raising=False)
    full = banner(C.pendulum())
    assert full.warnings == () and "5 seeds (42, 43, 44, 45, 46), 300 epochs" in repr(full)
    assert "/" + "work" not in repr(full) and "_store/full/" in repr(full)  # the same text in every clone
    fewer = banner(dataclasses.replace(C.pendulum(), seeds=(42, 43)))
    assert "differs from the paper's protocol (seeds = 2" in fewer.warnings[0]
    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    quick = banner(C.pendulum(), C.kepler())
    assert "quick profile" in quick.warnings[0] and "must not be compared" in quick.warnings[0]
    assert "⚠" in quick._repr_html_()
