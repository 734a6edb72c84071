"""hnnbook.book's claim checks: each tier is reachable, by inputs that must give it, and none
is reached by default; the intervals the analyses attach are bootstrap intervals over seeds."""

import dataclasses
import math

import numpy as np
import pytest

from hnnbook.analyses.tables import boot, coverage, cv_est, log_t_mean, log_t_ratio, mean_est, ratio_est
from hnnbook.book import HYPOTHESIS_TIERS, TIERS, Claim, Claims, Estimate, Sanity

REPRO, SAME, INCONCLUSIVE, NOT, UNTESTABLE = TIERS
SUPPORTED, CONTRADICTED, UNDECIDED = HYPOTHESIS_TIERS


@pytest.mark.parametrize("paper, ours, spread, null, tier", [
    (42.0, Estimate(40.3, 31.3, 55.6), None, 1.0, REPRO),             # inside the factor-2 band [21, 84]
    (42.0, Estimate(50.0, 44.0, 60.0), None, 1.0, REPRO),             # excludes 42, but within the margin
    (15.8, Estimate(7.82, 3.92, 23.3), None, 1.0, INCONCLUSIVE),      # covers 15.8, far too wide to decide
    (1.43, Estimate(1.43, 0.40, 4.61), None, 1.0, INCONCLUSIVE),      # spans the null of the claim
    (42.0, Estimate(3.0, 0.8, 6.0), None, 1.0, INCONCLUSIVE),         # below the band, but spans the null
    (1.8, Estimate(7.86, 6.5, 9.5), None, 1.0, SAME),                 # same side of 1, beyond the margin
    (0.5, Estimate(0.2, 0.1, 0.24), None, 1.0, SAME),                 # the claim's side is below the null
    (0.5, Estimate(1.64, 1.39, 1.93), None, 1.0, NOT),                # the opposite direction
    (7.3e-5, Estimate(1e-3, 9e-4, 1.1e-3), None, None, NOT),          # a magnitude, beyond the margin
    (7.3e-5, Estimate(1e-4, 2e-5, 2e-4), None, None, INCONCLUSIVE),   # a magnitude, interval too wide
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


def test_the_band_is_the_margin_widened_by_the_uncertainty_of_the_papers_mean():
    """The paper's ± is its seed spread: it widens the band by t·(s/p)/√5 on the log scale (the
    uncertainty of a mean of five seeds), not by the spread itself; a ± larger than the mean no
    longer makes a claim that cannot fail low."""
    from scipy import stats

    lo, hi = Claim("s", "q", 2.16e-4, Estimate.exact(2.16e-4)).band
    assert lo == pytest.approx(1.08e-4) and hi == pytest.approx(4.32e-4)
    u = math.exp(stats.t.ppf(0.975, 4) * (0.9e-4 / 2.16e-4) / math.sqrt(5))
    c = Claim("s", "q", 2.16e-4, Estimate(2.9e-4, 2.8e-4, 3.0e-4), spread=0.9e-4)
    assert c.band == pytest.approx((2.16e-4 / (2 * u), 2.16e-4 * 2 * u)) and c.tier == REPRO
    wide_spread = Claim("s", "q", 3.49e-3, Estimate(1e-4, 5e-5, 2e-4), spread=5.23e-3)
    assert wide_spread.band[0] > 0 and wide_spread.tier == NOT  # the old rule passed anything within ±5.23e-3
    assert Claim("s", "q", 42.0, Estimate(80.0, 70.0, 95.0), null=1.0, margin=3.0).tier == REPRO
    with pytest.raises(ValueError, match="Claim.margin=0.5 is invalid"):
        Claim("s", "q", 1.0, Estimate.exact(1.0), margin=0.5)


@pytest.mark.parametrize("expects, ours, tier", [
    (">", Estimate(2.0, 1.5, 3.0), SUPPORTED),
    (">", Estimate(0.7, 0.5, 0.9), CONTRADICTED),
    (">", Estimate(1.1, 0.8, 1.6), UNDECIDED),
    ("<", Estimate(0.7, 0.5, 0.9), SUPPORTED),
    ("<", Estimate(2.0, 1.5, 3.0), CONTRADICTED),
    ("<", Estimate(1.0, 0.9, math.inf), UNDECIDED),
])
def test_a_hypothesis_of_ours_can_be_supported_contradicted_or_undecided(expects, ours, tier):
    c = Claim("ours", "q", None, ours, null=1.0, kind="ratio", expects=expects)
    assert c.hypothesis and c.tier == tier and c.holds == (tier == SUPPORTED)
    assert c.paper_text == f"(ours) expects {expects} 1×"


def test_a_hypothesis_needs_a_null_and_no_paper_value():
    for kw in ({"paper": 2.0, "null": 1.0}, {"paper": None, "null": None}):
        with pytest.raises(ValueError, match="Claim.expects='>' is invalid"):
            Claim("s", "q", ours=Estimate.exact(1.0), expects=">", **kw)
    with pytest.raises(ValueError, match="Claim.kind='x' is invalid"):
        Claim("s", "q", 1.0, Estimate.exact(1.0), kind="x")


def test_an_exact_estimate_reproduces_only_the_exact_value():
    assert Claim("n", "pairs", 69_930, Estimate.exact(69_930), kind="count").tier == REPRO
    assert Claim("n", "pairs", 69_930, Estimate.exact(69_931), kind="count").tier == NOT


def test_claims_count_each_tier_and_keep_hypotheses_and_sanity_checks_apart():
    cs = Claims((Claim("a", "q", 1.0, Estimate(1.0, 0.9, 1.1)), Claim("b", "q", None, Estimate.exact(1.0)),
                 Claim("c", "q", 2.0, Estimate(5.0, 4.5, 6.0), null=1.0),
                 Claim("d", "q", None, Estimate(0.5, 0.4, 0.6), null=1.0, expects=">")),
                sanity=(Sanity("s", "t", "x", True),))
    assert [cs.count(t) for t in TIERS] == [1, 1, 0, 0, 1] and cs.n_hold == 1
    assert [cs.count(t, hypotheses=True) for t in HYPOTHESIS_TIERS] == [0, 1, 0]
    assert cs.summary == ("Claim checks: 4; claims of the paper: 3 (1 reproduced, 1 same direction, different "
                          "magnitude, 1 not testable here); hypotheses of ours: 1 (1 contradicted)")
    text = repr(cs)
    assert "Sanity checks (not counted):" in text and text.index("Sanity") > text.index("[contradicted]")
    assert 'id="x-claim-4"' in dataclasses.replace(cs, slug="x")._repr_html_()  # anchors keep their number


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


def test_the_front_page_lists_the_headlines_and_every_disagreement():
    """Issue 29, item 1: the bottom line lists exactly the claims labelled as headlines, with the band
    each needed; the disagreements are the claims at another magnitude or not reproduced and the
    hypotheses contradicted, nothing else; the counts glued split the paper's claims from ours."""
    from hnnbook.scorecard import front_page

    checks = Claims((
        Claim("h1", "q", 42.0, Estimate(40.0, 31.0, 55.0), null=1.0, kind="ratio", headline="drift ratio"),
        Claim("h2", "q", 15.8, Estimate(7.8, 3.9, 23.3), null=1.0, kind="ratio", headline="MSE ratio"),
        Claim("far", "q", 1.8, Estimate(7.9, 6.5, 9.5), null=1.0, kind="ratio"),
        Claim("wrong", "q", 0.5, Estimate(1.6, 1.4, 1.9), null=1.0, kind="ratio"),
        Claim("ours", "q", None, Estimate(0.7, 0.5, 0.9), null=1.0, kind="ratio", expects=">"),
        Claim("ours ok", "q", None, Estimate(2.0, 1.5, 3.0), null=1.0, kind="ratio", expects=">"),
    ))
    card = front_page([("Chapter", checks)])
    bottom = card.tables["bottom_line"]
    assert [r[0] for r in bottom.rows] == ["drift ratio (paper: 42×)", "MSE ratio (paper: 15.8×)"]
    assert [r[1] for r in bottom.rows] == ["not run"] * 2  # no ensemble: the paper's design alone
    assert [r[2].split(" ")[0] for r in bottom.rows] == [REPRO, INCONCLUSIVE]
    assert [r[0] for r in card.tables["disagreements"].rows] == ["Chapter: far", "Chapter: wrong", "Chapter: ours"]
    g = card.glued
    assert (g["claims_total"], g["claims_reproduced"], g["claims_inconclusive"]) == (2, 1, 1)
    assert (g["n_paper"], g["n_ours"], g["ours_contradicted"], g["ours_supported"]) == (4, 2, 1, 1)
    assert g["paper_same_direction_different_magnitude"] == 1 and g["paper_not_reproduced"] == 1


def test_the_bottom_line_judges_a_headline_on_the_ensemble_beside_the_papers_design():
    """Issue 29, item 4: a headline claim judged on both designs is one row of the bottom line, the
    ensemble's verdict first and the paper's design's beside it; the front page's verdict counts
    follow the ensemble; both checks stay in the scorecard, each counted once."""
    import dataclasses

    from hnnbook.scorecard import front_page

    h = Claim("h1", "q", 42.0, Estimate(40.0, 31.0, 55.0), null=1.0, kind="ratio", headline="drift ratio")
    wider = dataclasses.replace(h, ours=Estimate(40.0, 10.0, 90.0), design="ensemble")
    card = front_page([("Chapter", Claims((h, wider)))])
    (row,) = card.tables["bottom_line"].rows
    assert row[0] == "drift ratio (paper: 42×)" and row[1].startswith(INCONCLUSIVE) and row[2].startswith(REPRO)
    assert row[1].replace("\n", " ").endswith(wider.ours_text) and row[2].replace("\n", " ").endswith(h.ours_text)
    assert "<br><small>" in card.tables["bottom_line"]._repr_html_()  # the interval beneath the value
    g = card.glued
    assert (g["claims_total"], g["claims_reproduced"], g["claims_inconclusive"]) == (1, 0, 1)
    assert g["n_paper"] == 2 and g["paper_reproduced"] == 1 and g["paper_inconclusive"] == 1
    with pytest.raises(ValueError, match=r"Claim.design='draws' is invalid: allowed one of \('paper', 'ensemble'\)"):
        dataclasses.replace(h, design="draws")
    keyed = dataclasses.replace(h, key="k")
    assert front_page([("A", Claims((keyed,)))]).glued["verdict_k"] == REPRO
    with pytest.raises(ValueError, match=r"Claim.key='k' is invalid: allowed a key no other check of the book uses"):
        front_page([("A", Claims((keyed,))), ("B", Claims((keyed,)))])


def test_an_ensemble_estimate_pools_each_draws_seed_mean_and_its_interval_runs_over_the_draws():
    """Issue 29, items 3-4: the ensemble's ratio of means is the ratio of the draws' seed means, its
    interval the log-t over the draws (so a draw that moves the ratio widens it, though every
    draw's seeds agree); its twin keeps the claim's statement and paper value and says what it is
    judged on."""
    from types import SimpleNamespace

    from hnnbook.analyses.tables import draw_mean, draw_ratio, draw_seed_ratio, on_ensemble

    rng = np.random.default_rng(3)
    a = rng.lognormal(0, 0.1, (5, 4)) * np.array([1.0, 3.0, 0.5, 2.0, 1.0])[:, None]  # the draw moves A
    b = rng.lognormal(0, 0.1, (5, 4))
    arrays = {"kinds": np.array(["mlp", "hnn"]), "fresh_drift": np.stack([a, b], 1)[..., None],
              "fit_test_mse": np.stack([a, b], 1)}

    class Draws(SimpleNamespace):
        def __getitem__(self, k):
            return arrays[k]

    draws = Draws(config=SimpleNamespace(fresh=1000))
    r = draw_ratio(draws, "fresh_drift", 0)
    assert r == ratio_est(a.mean(1), b.mean(1)) and r.value == pytest.approx(a.mean() / b.mean())
    assert draw_mean(draws, "fresh_drift", "hnn", 0) == mean_est(b.mean(1))
    assert draw_seed_ratio(draws, "fresh_drift", 0) == mean_est((a / b).mean(1))
    assert r.hi / r.lo > ratio_est(a[0], b[0]).hi / ratio_est(a[0], b[0]).lo  # one draw hides what the draw moves
    c = Claim("h", "ratio A/B at T = 100", 42.0, ratio_est(a[0], b[0]), null=1.0, kind="ratio", headline="x")
    twin = on_ensemble(c, r, draws)
    assert (twin.statement, twin.paper, twin.headline, twin.design, twin.ours) == ("h", 42.0, "x", "ensemble", r)
    assert twin.quantity == ("ratio A/B at T = 100, over 5 data draws × 4 seeds on 1,000 fresh orbits per draw within "
                             "its training energies (interval over the draws)")


def test_the_log_t_intervals_are_the_stated_formulae():
    """Issue 29, item 3: a mean is Student's t on the log of the mean (delta-method se), a ratio of
    means the same on the log ratio with the seeds' covariance; raw scale for a value <= 0; the
    bootstrap where a value is not finite."""
    from scipy import stats

    x = np.array([1.0, 2.0, 4.0, 3.0, 5.0])
    q = stats.t.ppf(0.975, 4)
    e = mean_est(x)
    half = q * x.std(ddof=1) / (np.sqrt(5) * x.mean())
    assert e.value == 3.0 and e.lo == pytest.approx(3.0 * np.exp(-half)) and e.hi == pytest.approx(3.0 * np.exp(half))
    shifted = mean_est(x - 2.0)  # a value <= 0: symmetric on the raw scale
    assert shifted.hi - shifted.value == pytest.approx(shifted.value - shifted.lo)
    y = np.array([1.0, 1.5, 2.5, 2.0, 2.0])
    c = np.cov(x, y)
    var = (c[0, 0] / 3.0**2 + c[1, 1] / 1.8**2 - 2 * c[0, 1] / (3.0 * 1.8)) / 5
    r = ratio_est(x, y)
    assert r.value == pytest.approx(3.0 / 1.8) and r.hi == pytest.approx(r.value * np.exp(q * np.sqrt(var)))
    assert r.lo == pytest.approx(r.value * np.exp(-q * np.sqrt(var)))
    assert ratio_est(x, y).hi < ratio_est(x, y[::-1]).hi  # pairing: correlated seeds give a tighter ratio
    assert math.isinf(mean_est(np.array([1.0, 2.0, np.inf])).value)


def test_the_intervals_cover_nearly_as_stated_at_five_seeds_and_the_old_bootstrap_did_not():
    """Issue 29, item 3: simulated at five lognormal seeds with the HNN's spread (σ/μ 42 %), the
    log-t intervals cover the truth in at least 93 % of experiments, a mean and a ratio of means,
    and the percentile bootstrap the book used before in under 87 %; at every spread the log-t
    intervals cover more often."""
    for which in ("mean", "ratio"):
        assert coverage(0.42, which=which, reps=1000) >= 0.93
        assert coverage(0.42, which=which, method="percentile", reps=1000) < 0.87
        for cv in (0.85, 1.3):
            assert coverage(cv, which=which, reps=1000) > coverage(cv, which=which, method="percentile", reps=1000)
    with pytest.raises(ValueError, match="method='bca' is invalid"):
        coverage(0.4, method="bca", reps=10)


def test_the_coverage_study_scores_every_experiment_as_mean_est_and_ratio_est_would_one_by_one():
    """The log-t intervals of many experiments at once (what the coverage study computes) are,
    row by row and to the bit, what mean_est and ratio_est give each experiment alone; so the
    simulated coverage is the coverage of the book's own intervals."""
    rng = np.random.default_rng(3)
    a, b = np.exp(0.7 * rng.standard_normal((200, 5))), np.exp(0.7 * rng.standard_normal((200, 5)))
    batched = (log_t_mean(a), log_t_ratio(a, b))
    for i in range(len(a)):
        for (value, lo, hi), e in zip(batched, (mean_est(a[i]), ratio_est(a[i], b[i])), strict=True):
            assert (e.value, e.lo, e.hi) == (value[i], lo[i], hi[i]), i
    # the study's fraction is the fraction of experiments whose own interval covers the truth
    z = np.random.default_rng(0).standard_normal((300, 5))
    sigma = float(np.sqrt(np.log1p(0.85**2)))
    truth = float(np.exp(sigma**2 / 2))
    one_by_one = np.mean([mean_est(x).lo <= truth <= mean_est(x).hi for x in np.exp(sigma * z)])
    assert coverage(0.85, which="mean", reps=300) == one_by_one


def test_an_equivalence_hypothesis_is_supported_inside_its_band_contradicted_outside_and_else_inconclusive():
    """expects '=' ("A matches B"): supported when the interval lies inside [null/m, null·m],
    contradicted when it lies wholly outside, inconclusive when it overlaps the band's edge."""
    from hnnbook.book import Estimate

    def tier(lo, hi):
        return Claim("A matches B", "ratio A/B", None, Estimate((lo * hi) ** 0.5, lo, hi), null=1.0, kind="ratio",
                     expects="=").tier

    assert tier(0.8, 1.6) == "supported" and tier(2.5, 4.0) == "contradicted" and tier(0.1, 0.3) == "contradicted"
    assert tier(1.2, 3.0) == "inconclusive" and tier(0.3, 3.0) == "inconclusive"
    c = Claim("A matches B", "ratio A/B", None, Estimate(1.0, 0.9, 1.1), null=1.0, kind="ratio", expects="=",
              margin=1.5)
    assert c.band == (1 / 1.5, 1.5) and "supported needs" in c.html() and "within 1.5× of" in c.paper_text
    with pytest.raises(ValueError, match="Claim.expects='~' is invalid"):
        Claim("x", "y", None, None, null=1.0, expects="~")


def test_every_badge_reads_at_wcag_aa_contrast():
    """Issue 32: each verdict badge's text against its colour has a contrast ratio of at least
    4.5:1 (WCAG AA for normal text), computed from the colours the badges are drawn in."""
    from hnnbook import verdicts

    def luminance(colour):
        h = colour.lstrip("#")
        h = "".join(c * 2 for c in h) if len(h) == 3 else h
        rgb = [int(h[i:i + 2], 16) / 255 for i in (0, 2, 4)]
        lin = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in rgb]
        return 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]

    def contrast(a, b):
        hi, lo = sorted((luminance(a), luminance(b)), reverse=True)
        return (hi + 0.05) / (lo + 0.05)

    assert contrast("#fff", "#000") == pytest.approx(21.0) and contrast("#E69F00", "#fff") < 4.5  # the rule bites
    ratios = {tier: round(contrast(bg, fg), 2) for tier, (bg, fg) in verdicts._BADGE.items()}
    assert all(v >= 4.5 for v in ratios.values()), ratios


@pytest.mark.parametrize("m", [5, 15, 20])
def test_the_bootstrap_distribution_is_scipys_to_the_bit(m):
    """:func:`bootstrap_distribution` draws SciPy's paired percentile-bootstrap resamples and
    evaluates each distinct one once: the distribution equals ``scipy.stats.bootstrap``'s, value
    for value, for one- to three-array statistics, including one undefined on some resamples."""
    import warnings

    from scipy import stats

    from hnnbook.analyses.tables import bootstrap_distribution

    rng = np.random.default_rng(m)
    a, b, c = rng.lognormal(size=m), rng.lognormal(size=m), rng.standard_normal(m)
    c[0] = np.nan
    for stat, arrays in ((np.mean, (a,)), (lambda x, y: x.mean() / y.mean(), (a, b)),
                         (lambda v: v.std(ddof=1) / v.mean(), (a,)), (lambda x, y, z: np.nanmean(z) * (x / y).mean(), (a, b, c))):
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ref = stats.bootstrap(arrays, stat, paired=True, vectorized=False, n_resamples=3000, method="percentile",
                                  rng=np.random.default_rng(7)).bootstrap_distribution
        ours = bootstrap_distribution(stat, *arrays, n=3000, seed=7)
        assert ours.shape == ref.shape and ours.tobytes() == ref.tobytes()
    with pytest.raises(ValueError, match=r"arrays of lengths \[5, 4\] are invalid"):
        bootstrap_distribution(np.mean, np.ones(5), np.ones(4))
