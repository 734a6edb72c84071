"""Chapter 03: trajectory-MSE and energy-drift tables and the bounded-vs-growing checks (paper §4.3)."""

from __future__ import annotations

from hnnbook import names, paper
from hnnbook.analyses.tables import divergence_table, early_index, paper_at, per_seed
from hnnbook.book import Claim, Claims, Report, Table, pm, sci, times
from hnnbook.metrics import cv, mean_std, ratio_of_means

SLUG = "long_horizon"


def report(res) -> Report:
    """``res``: the pendulum result."""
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
                        "Maximum energy drift max_{t≤T} |H(t) − H(0)| under the true H, mean ± std over seeds")
    rows = [(f"{h:g}", sci(drift["hnn_verlet"][0, i]), paper_at(paper.DRIFT, "hnn_verlet_seed42", ph, h, sci),
             pm(*mean_std(drift["hnn_verlet"][:, i]))) for i, h in enumerate(hs)]
    verlet_table = Table(("T", "B + Verlet, seed 42 (ours)", "B + Verlet, seed 42 (paper)", "B + Verlet, all seeds (ours)"),
                         tuple(rows), "The HNN + Verlet column of the drift table (the §5 diagnostic)")
    # the paper's T = 5 and T = 100; the last horizon and the first stand in for a shorter profile
    i5, i100 = early_index(hs), len(hs) - 1
    ma5, ma100 = drift["mlp"][:, i5].mean(), drift["mlp"][:, i100].mean()
    mb5, mb100 = drift["hnn"][:, i5].mean(), drift["hnn"][:, i100].mean()
    r_drift = ratio_of_means(drift["mlp"][:, i100], drift["hnn"][:, i100])
    r_mse = ratio_of_means(mse["mlp"][:, i100], mse["hnn"][:, i100])
    cv_a, cv_b = cv(drift["mlp"][:, i100]), cv(drift["hnn"][:, i100])
    p5, p100 = ph.index(5.0), ph.index(100.0)
    pa5, pa100 = paper.DRIFT["mlp"][p5][0], paper.DRIFT["mlp"][p100][0]
    claims = Claims((
        Claim("the HNN's energy drift is bounded: it saturates by T = 5 and stays there through T = 100",
              "mean HNN drift at T = 100 within 2× of its T = 5 value",
              f"{sci(paper.DRIFT['hnn'][p5][0])} → {sci(paper.DRIFT['hnn'][p100][0])}",
              f"{sci(mb5)} → {sci(mb100)} ({times(mb100 / mb5)})", bool(mb100 <= 2 * mb5)),
        Claim("the MLP's energy drift grows with the horizon",
              "mean MLP drift at T = 100 at least 5× its T = 5 value", f"{sci(pa5)} → {sci(pa100)} ({times(pa100 / pa5)})",
              f"{sci(ma5)} → {sci(ma100)} ({times(ma100 / ma5)})", bool(ma100 >= 5 * ma5)),
        Claim("under matched RK4 the HNN reduces mean energy drift at T = 100 by 42×",
              "ratio of mean drifts A/B at T = 100 ≥ 10×", times(paper.DRIFT["ratio_100"]), times(r_drift),
              bool(r_drift >= 10)),
        Claim("the HNN reduces mean trajectory MSE at T = 100 by 15.8×",
              "ratio of mean trajectory MSE A/B at T = 100 ≥ 10×", times(paper.TRAJ_MSE["ratio"][-1]),
              times(r_mse), bool(r_mse >= 10)),
        Claim("the HNN's drift is tighter across seeds (σ/μ 42% vs 85% at T = 100)",
              "σ/μ of the HNN's drift at T = 100 below the MLP's",
              f"{paper.DRIFT['cv_100']['hnn']:.0%} vs {paper.DRIFT['cv_100']['mlp']:.0%}",
              f"{cv_b:.0%} vs {cv_a:.0%}", bool(cv_b < cv_a)),
        Claim("the RK4 reference conserves energy at the double-precision floor (~1e-11 over T = 100)",
              "RK4-truth drift at T = 100 below 1e-10", sci(paper.DRIFT["rk4_truth"][-1]), sci(truth[i100]),
              bool(truth[i100] < 1e-10)),
    ))
    values = {"drift_ratio_100": float(r_drift), "mse_ratio_100": float(r_mse),
              "hnn_drift_100": float(mb100), "mlp_drift_100": float(ma100),
              "cv_mlp_100": float(cv_a * 100), "cv_hnn_100": float(cv_b * 100),
              "n_hold": claims.n_hold, "n_claims": len(claims.items)}
    div = divergence_table(res, {k: names.RUN[k] for k in ("mlp", "hnn", "hnn_verlet")},
                           "a non-finite state or |x| > 10³")
    return Report(SLUG, tables={"mse": mse_table, "drift": drift_table, "verlet": verlet_table, "diverged": div},
                  claims=claims, values=values)
