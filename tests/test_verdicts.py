"""hnnbook.book's claim checks: each tier is reachable, by inputs that must give it, and none
is reached by default; the intervals the analyses attach are bootstrap intervals over seeds."""

import math

import numpy as np
import pytest

from hnnbook.analyses.tables import boot, cv_est, mean_est, ratio_est
from hnnbook.book import TIERS, Claim, Claims, Estimate, Sanity

REPRO, SAME, NOT, UNTESTABLE = TIERS


@pytest.mark.parametrize("paper, ours, spread, null, tier", [
    (42.0, Estimate(40.3, 31.3, 55.6), None, 1.0, REPRO),            # the paper's value in our interval
    (2.16e-4, Estimate(2.9e-4, 2.8e-4, 3.0e-4), 0.9e-4, None, REPRO),  # ours within the paper's ±
    (1.8, Estimate(7.86, 6.5, 9.5), None, 1.0, SAME),                 # same side of 1, other magnitude
    (0.5, Estimate(0.2, 0.1, 0.3), None, 1.0, SAME),                  # the claim's side is below the null
    (0.5, Estimate(1.64, 1.39, 1.93), None, 1.0, NOT),                # the opposite direction
    (3.0, Estimate(1.2, 0.8, 1.6), None, 1.0, NOT),                   # direction not established (straddles 1)
    (7.3e-5, Estimate(1e-3, 9e-4, 1.1e-3), None, None, NOT),          # a magnitude, not reproduced
    (None, Estimate(1.0, 0.9, 1.1), None, 1.0, UNTESTABLE),           # the paper reports nothing
    (85.0, None, None, None, UNTESTABLE),                             # nothing comparable measured
    (1.0, Estimate(math.nan, math.nan, math.nan), None, 1.0, UNTESTABLE),
])
def test_every_tier_is_reached_by_inputs_that_must_give_it(paper, ours, spread, null, tier):
    c = Claim("s", "q", paper, ours, spread=spread, null=null, kind="ratio")
    assert c.tier == tier
    assert c.holds == (tier == REPRO)
    if tier == SAME:
        assert c.verdict.startswith(SAME) and f"{ours.value / paper:.3g}×" in c.verdict


def test_an_exact_estimate_reproduces_only_the_exact_value():
    assert Claim("n", "pairs", 69_930, Estimate.exact(69_930), kind="count").tier == REPRO
    assert Claim("n", "pairs", 69_930, Estimate.exact(69_931), kind="count").tier == NOT


def test_claims_count_each_tier_and_keep_sanity_checks_apart():
    cs = Claims((Claim("a", "q", 1.0, Estimate(1.0, 0.9, 1.1)), Claim("b", "q", None, Estimate.exact(1.0)),
                 Claim("c", "q", 2.0, Estimate(5.0, 4.0, 6.0), null=1.0)),
                sanity=(Sanity("s", "t", "x", True),))
    assert [cs.count(t) for t in TIERS] == [1, 1, 0, 1] and cs.n_hold == 1
    assert cs.summary == "Claim checks: 3 (1 reproduced, 1 same direction, different magnitude, 1 not testable here)"
    text = repr(cs)
    assert "Sanity checks (not counted):" in text and text.index("Sanity") > text.index("[reproduced]")


def test_bootstrap_intervals_contain_the_estimate_and_shrink_with_agreement():
    rng = np.random.default_rng(1)
    a, b = rng.lognormal(0, 0.5, 5), rng.lognormal(0, 0.5, 5)
    for e in (ratio_est(a, b), mean_est(a), cv_est(a)):
        assert e.lo <= e.value <= e.hi and e.lo < e.hi
    same = ratio_est(np.full(5, 2.0), np.ones(5))
    assert same.value == same.lo == same.hi == 2.0
    assert boot(np.mean, [3.0]) == Estimate.exact(3.0)  # one seed: no spread to resample
    assert ratio_est(a, b) == ratio_est(a, b)  # seeded: the same interval every time


def test_a_table_cell_holding_a_bar_keeps_its_columns_in_markdown():
    """Issue 16: a label such as ``mean |∂²H/∂q∂p|`` must not split its row (the value beside it
    rendered empty in chapter 8)."""
    import re

    from hnnbook.book import Table

    md = Table(("quantity", "true H", "learned"), (("mean |∂²H/∂q∂p|", "0", "1.04e-3"),))._repr_markdown_()
    row = md.splitlines()[-1].strip().strip("|")
    assert [c.strip() for c in re.split(r"(?<!\\)\|", row)] == ["mean \\|∂²H/∂q∂p\\|", "0", "1.04e-3"]
