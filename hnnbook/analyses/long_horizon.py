"""Chapter 03: trajectory-MSE and energy-drift tables and the bounded-vs-growing checks (paper §4.3)."""

from __future__ import annotations

from hnnbook import names, paper
from hnnbook.analyses.tables import (
    beside,
    boot,
    cv_est,
    design_values,
    divergence_table,
    draw_mean,
    draw_ratio,
    early_index,
    horizon_index,
    mean_est,
    paper_at,
    per_seed,
    ratio_est,
)
from hnnbook.book import Claim, Claims, Report, Sanity, Table, pm, sci, times
from hnnbook.metrics import cv, mean_std, nanmean, ratio_of_means
from hnnbook.numbers import paper_e, paper_pm

SLUG = "long_horizon"
#: Ours: a drift that less than doubles from T = 5 to T = 100 counts as bounded.
BOUNDED = 2.0


def report(res, proto=None, draws=None) -> Report:
    """``res``: the pendulum result; ``proto``: :func:`hnnbook.experiments.protocol.run` of its
    config, for the in-distribution tables (the test orbits within the training energy range);
    ``draws``: the data-draw ensemble (:mod:`hnnbook.experiments.data_draws`), where each headline
    claim is judged a second time, on its fresh sets (optional)."""
    hs = [float(h) for h in res["horizons"]]
    mse = {k: per_seed(res.rollout(k).mse) for k in ("mlp", "hnn")}
    drift = {k: per_seed(res.rollout(k).drift) for k in ("mlp", "hnn", "hnn_verlet")}
    truth = res["ref_drift"].mean(axis=0)
    ph = paper.HORIZONS

    rows = []
    for i, h in enumerate(hs):
        ma, mb = mean_std(mse["mlp"][:, i]), mean_std(mse["hnn"][:, i])
        rows.append((f"{h:g}", pm(*ma), pm(*mb), times(ma[0] / mb[0]),
                     paper_at(paper.TRAJ_MSE, "mlp", ph, h), paper_at(paper.TRAJ_MSE, "hnn", ph, h),
                     paper_at(paper.TRAJ_MSE, "ratio", ph, h, times)))
    mse_table = Table(("T", "A (ours)", "B (ours)", "A/B (ours)", "A (paper)", "B (paper)", "A/B (paper)"),
                      tuple(rows), "Trajectory MSE, mean ± std over seeds (both models rolled out by RK4)")
    paper_ratio = {"ratio": [a[0] / b[0] for a, b in zip(paper.DRIFT["mlp"], paper.DRIFT["hnn"], strict=False)]}
    rows = []
    for i, h in enumerate(hs):
        da, db = (mean_std(drift[k][:, i]) for k in ("mlp", "hnn"))
        rows.append((f"{h:g}", sci(truth[i]), paper_at(paper.DRIFT, "rk4_truth", ph, h, sci),
                     pm(*da), paper_at(paper.DRIFT, "mlp", ph, h), pm(*db), paper_at(paper.DRIFT, "hnn", ph, h),
                     times(da[0] / db[0]), paper_at(paper_ratio, "ratio", ph, h, times)))
    drift_table = Table(("T", "RK4 truth (ours)", "RK4 truth (paper)", "A (ours)", "A (paper)", "B (ours)",
                         "B (paper)", "A/B (ours)", "A/B (paper)"), tuple(rows),
                        "Maximum energy drift (the largest |H(t) − H(0)| over t ≤ T) under the true H, mean ± std over seeds")
    rows = [(f"{h:g}", sci(drift["hnn_verlet"][0, i]), paper_at(paper.DRIFT, "hnn_verlet_seed42", ph, h, sci),
             pm(*mean_std(drift["hnn_verlet"][:, i]))) for i, h in enumerate(hs)]
    verlet_table = Table(("T", f"B + Verlet, seed {res.config.seeds[0]} (ours)", "B + Verlet, seed 42 (paper)",
                          "B + Verlet, all seeds (ours)"),
                         tuple(rows), "The HNN + Verlet column of the drift table (the §5 diagnostic)")
    # the paper's T = 5 and T = 100; the last horizon and the first stand in for a shorter profile
    i5, i100 = early_index(hs), len(hs) - 1
    ma100, mb100 = drift["mlp"][:, i100].mean(), drift["hnn"][:, i100].mean()
    r_drift = ratio_of_means(drift["mlp"][:, i100], drift["hnn"][:, i100])
    r_mse = ratio_of_means(mse["mlp"][:, i100], mse["hnn"][:, i100])
    cv_a, cv_b = cv(drift["mlp"][:, i100]), cv(drift["hnn"][:, i100])
    p5, p100 = ph.index(5.0), ph.index(100.0)
    PD, PM = paper.DRIFT, paper.TRAJ_MSE
    t5, t100 = f"T = {hs[i5]:g}", f"T = {hs[i100]:g}"
    conv = ("trajectory MSE is our reading (the paper does not define it): the time average of ‖x̂(t) − x(t)‖² "
            "(summed over the 2 components; averaging them would halve it, ratios unchanged) over the samples "
            "0..T, t = 0 included, then the mean over test orbits")
    items = (
        Claim("the HNN's energy drift is bounded: it saturates by T = 5 and stays there through T = 100",
              f"HNN mean drift at {t100} over that at {t5}", PD["hnn"][p100][0] / PD["hnn"][p5][0],
              ratio_est(drift["hnn"][:, i100], drift["hnn"][:, i5]), null=BOUNDED, kind="ratio",
              note=f"its direction: below {BOUNDED:g}× (bounded, our threshold) against growth"),
        Claim(f"the MLP's energy drift grows with the horizon ({paper_e(PD['mlp'][p5][0])} → "
              f"{paper_e(PD['mlp'][p100][0])})",
              f"MLP mean drift at {t100} over that at {t5}", PD["mlp"][p100][0] / PD["mlp"][p5][0],
              ratio_est(drift["mlp"][:, i100], drift["mlp"][:, i5]), null=1.0, kind="ratio"),
        Claim(f"under matched RK4 the HNN reduces mean energy drift at T = 100 by {PD['ratio_100']:g}×",
              f"ratio of mean drift A/B at {t100}", PD["ratio_100"],
              ratio_est(drift["mlp"][:, i100], drift["hnn"][:, i100]), null=1.0, kind="ratio",
              headline=f"pendulum, {t100}: energy-drift ratio MLP/HNN"),
        Claim(f"the HNN reduces mean trajectory MSE at T = 100 by {PM['ratio'][p100]:g}×", f"ratio of mean trajectory MSE A/B at {t100}",
              PM["ratio"][p100], ratio_est(mse["mlp"][:, i100], mse["hnn"][:, i100]), null=1.0, kind="ratio",
              note=conv, headline=f"pendulum, {t100}: trajectory-MSE ratio MLP/HNN"),
        Claim(f"the HNN's drift is {paper_pm(*PD['hnn'][p100])} at T = 100", f"mean HNN drift at {t100}", PD["hnn"][p100][0],
              mean_est(drift["hnn"][:, i100]), spread=PD["hnn"][p100][1],
              headline=f"pendulum, {t100}: the HNN's mean energy drift"),
        Claim(f"the MLP's drift is {paper_pm(*PD['mlp'][p100])} at T = 100", f"mean MLP drift at {t100}", PD["mlp"][p100][0],
              mean_est(drift["mlp"][:, i100]), spread=PD["mlp"][p100][1]),
        Claim(f"the MLP's trajectory MSE is {paper_pm(*PM['mlp'][p100])} at T = 100", f"mean MLP trajectory MSE at {t100}",
              PM["mlp"][p100][0], mean_est(mse["mlp"][:, i100]), spread=PM["mlp"][p100][1], note=conv),
        Claim(f"the HNN's trajectory MSE is {paper_pm(*PM['hnn'][p100])} at T = 100", f"mean HNN trajectory MSE at {t100}",
              PM["hnn"][p100][0], mean_est(mse["hnn"][:, i100]), spread=PM["hnn"][p100][1], note=conv),
        Claim(f"the HNN's drift is tighter across seeds (σ/μ {PD['cv_100']['hnn']:.0%} vs {PD['cv_100']['mlp']:.0%} at T = 100)",
              f"σ/μ of the MLP's drift over the HNN's at {t100}", PD["cv_100"]["mlp"] / PD["cv_100"]["hnn"],
              boot(lambda a, b: cv(a) / cv(b), drift["mlp"][:, i100], drift["hnn"][:, i100]), null=1.0, kind="ratio"),
        Claim("seed-to-seed variability of Model A's trajectory error is very large (σ/μ > 100% at T = 100)",
              f"σ/μ of the MLP's trajectory MSE at {t100}", PM["mlp"][p100][1] / PM["mlp"][p100][0],
              cv_est(mse["mlp"][:, i100]), null=1.0, kind="plain"),
    )
    # Table 2's ratio of mean trajectory MSE at the horizons between T = 2 (chapter 02) and the
    # last (above), and the MLP's drift growth over the whole window (§4.3's "33×")
    i2 = hs.index(2.0) if 2.0 in hs else 0
    between = tuple(
        Claim(f"Table 2: at T = {h:g} the ratio of mean trajectory MSE A/B is {PM['ratio'][ph.index(h)]:g}×",
              f"ratio of mean trajectory MSE A/B at T = {h:g}", PM["ratio"][ph.index(h)],
              ratio_est(mse["mlp"][:, k], mse["hnn"][:, k]), null=1.0, kind="ratio", note=conv)
        for k, h in enumerate(hs) if h in ph and 2.0 < h < hs[i100])
    growth = PD["mlp"][p100][0] / PD["mlp"][ph.index(2.0)][0]
    items += between + (
        Claim(f"the MLP's mean drift grows {growth:.0f}× over the window, from T = 2 to T = 100",
              f"MLP mean drift at {t100} over that at T = {hs[i2]:g}", growth,
              ratio_est(drift["mlp"][:, i100], drift["mlp"][:, i2]), null=1.0, kind="ratio"),)
    j = None if draws is None else horizon_index(draws, hs[i100])
    claims = Claims(beside(items, draws, {2: lambda: draw_ratio(draws, "fresh_drift", j),
                                          3: lambda: draw_ratio(draws, "fresh_mse", j),
                                          4: lambda: draw_mean(draws, "fresh_drift", "hnn", j)}), sanity=(
        Sanity("the RK4 reference conserves energy at the double-precision floor (the paper: "
               f"{sci(min(paper.DRIFT['rk4_truth']))} to {sci(max(paper.DRIFT['rk4_truth']))} over T = 100)",
               f"RK4-truth drift at the last horizon below 10⁻¹⁰ (paper: {paper_e(paper.DRIFT['rk4_truth'][-1])})", sci(truth[i100]),
               bool(truth[i100] < 1e-10)),
    ))
    values = {"drift_ratio_100": float(r_drift), "mse_ratio_100": float(r_mse),
              "hnn_drift_100": float(mb100), "mlp_drift_100": float(ma100),
              "cv_mlp_100": float(cv_a * 100), "cv_hnn_100": float(cv_b * 100),
              "n_hold": claims.n_hold, "n_claims": len(claims.items), "seeds": len(res.config.seeds)}
    values |= design_values(claims.items, ("drift_ratio", "mse_ratio", "hnn_drift"))
    tables = {}
    if proto is not None:
        tables["in_range"] = in_range_table(res, proto)
        lo, hi, keep = training_range(res, proto)
        values |= {"n_test": len(keep), "n_above": int((res["h0"] > hi).sum()), "n_below": int((res["h0"] < lo).sum()),
                   "n_in_range": int(keep.sum())}
    div = divergence_table(res, {k: names.STYLE[k].label for k in ("mlp", "hnn", "hnn_verlet")},
                           "a non-finite state or |x| > 10³")
    return Report(SLUG, tables={"mse": mse_table, "drift": drift_table, "verlet": verlet_table, "diverged": div}
                  | tables, claims=claims, values=values)


def training_range(res, proto):
    """``(lo, hi, keep)``: the training split's initial-energy range and which test orbits lie in it."""
    lo, hi = float(proto["h0_min"][0]), float(proto["h0_max"][0])
    return lo, hi, (res["h0"] >= lo) & (res["h0"] <= hi)


def in_range_table(res, proto) -> Table:
    """The headline ratios at every horizon on the paper's protocol (all test orbits) and on the
    test orbits within the training energy range, with 95 % intervals over seeds."""
    lo, hi, keep = training_range(res, proto)
    a, b = res.rollout("mlp"), res.rollout("hnn")
    rows = []
    for i, h in enumerate(res["horizons"]):
        cells = []
        for m in ("drift", "mse"):
            for sub in (slice(None), keep):
                e = ratio_est(nanmean(getattr(a, m)[:, sub, i], 1), nanmean(getattr(b, m)[:, sub, i], 1))
                cells.append(f"{times(e.value)} [{times(e.lo)}, {times(e.hi)}]")
        rows.append((f"{h:g}", *cells))
    n, k = len(keep), int(keep.sum())
    return Table(("T", f"drift A/B, all {n} orbits", f"drift A/B, {k} in range", f"traj. MSE A/B, all {n} orbits",
                  f"traj. MSE A/B, {k} in range"), tuple(rows),
                 f"Ratios of means with 95% intervals: the paper's protocol (all test orbits) and the {k} test orbits "
                 f"within the training energies [{lo:.3f}, {hi:.3f}]")
