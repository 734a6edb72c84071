"""Chapter 08: HNN + velocity Verlet vs HNN + RK4, and why Verlet cannot be symplectic here (paper §5)."""

from __future__ import annotations

import numpy as np

from hnnbook import paper
from hnnbook.analyses.tables import boot, paper_at, per_seed, ratio_est
from hnnbook.book import Claim, Claims, Report, Sanity, Table, pm, sci, times
from hnnbook.metrics import mean_std
from hnnbook.numbers import paper_e

SLUG = "verlet_diagnostic"


def report(res) -> Report:
    """``res``: the pendulum result."""
    hs = [float(h) for h in res["horizons"]]
    rk, vv = per_seed(res.rollout("hnn").drift), per_seed(res.rollout("hnn_verlet").drift)
    rows = []
    for i, h in enumerate(hs):
        rows.append((f"{h:g}", sci(rk[0, i]), sci(vv[0, i]), times(vv[0, i] / rk[0, i]), pm(*mean_std(rk[:, i])),
                     pm(*mean_std(vv[:, i])), times(vv[:, i].mean() / rk[:, i].mean()),
                     paper_at(paper.DRIFT, "hnn_verlet_seed42", paper.HORIZONS, h, sci)))
    n, s0 = f"{rk.shape[0]} seeds", res.config.seeds[0]  # our first seed; the paper's one seed is 42
    drift = Table(("T", f"B+RK4 s{s0}", f"B+Verlet s{s0}", f"Verlet/RK4 s{s0}", f"B+RK4 {n}", f"B+Verlet {n}",
                   f"Verlet/RK4 {n}", "B+Verlet s42 (paper)"), tuple(rows),
                  "Energy drift of the trained HNN under RK4 and under velocity Verlet (diagnostic)")
    mixed, mmax = mean_std(res["mixed_abs_mean"]), mean_std(res["mixed_abs_max"])
    hqq, hpp = mean_std(res["hqq_abs_mean"]), mean_std(res["hpp_abs_mean"])
    sep = Table(("quantity on the grid", "true H", "learned Ĥ (mean ± std over seeds)"),
                (("mean |∂²H/∂q∂p|", "0 (exactly)", pm(*mixed)), ("max |∂²H/∂q∂p|", "0 (exactly)", pm(*mmax)),
                 ("mean |∂²H/∂q²|", f"{np.mean(np.abs(np.cos(res['grid']))):.3f}", pm(*hqq)),
                 ("mean |∂²H/∂p²|", "1", pm(*hpp))),
                "Non-separability of the learned Ĥ: its mixed second derivative")
    i = len(hs) - 1
    r42 = vv[0, i] / rk[0, i]
    p_vv, p_rk = paper.DRIFT["hnn_verlet_seed42"][-1], paper.HNN_RK4_SEED42_DRIFT_100
    rk_o = res.rollout("hnn").drift[0, :, i]  # the first seed, per test orbit
    vv_o = res.rollout("hnn_verlet").drift[0, :, i]
    claims = Claims((
        Claim(f"HNN + Verlet does not improve on HNN + RK4 at long horizon (seed 42: {paper_e(p_vv)} vs {paper_e(p_rk)}, "
              f"{p_vv / p_rk:.1f}×)",
              f"seed-{s0} ratio of mean drift Verlet/RK4 at T = {hs[i]:g} (interval over its test orbits)",
              p_vv / p_rk, boot(lambda v_, r_: np.nanmean(v_) / np.nanmean(r_), vv_o, rk_o), null=1.0, kind="ratio"),
        Claim(f"HNN + Verlet drifts {paper_e(p_vv)} at T = 100 (seed 42)", f"seed-{s0} mean drift of HNN + Verlet at T = {hs[i]:g}",
              p_vv, boot(np.nanmean, vv_o), note=f"interval over the {len(vv_o)} test orbits of the one seed"),
        Claim(f"HNN + RK4 drifts {paper_e(p_rk)} at T = 100 (seed 42)", f"seed-{s0} mean drift of HNN + RK4 at T = {hs[i]:g}",
              p_rk, boot(np.nanmean, rk_o), note=f"interval over the {len(rk_o)} test orbits of the one seed"),
    ), sanity=(
        Sanity(f"(ours, {n}) Verlet does not improve on RK4 on average either",
               "ratio of mean drift Verlet/RK4 over seeds at the last horizon ≥ 1 (paper: seed 42 only)",
               ratio_est(vv[:, i], rk[:, i]).text("ratio"), bool(vv[:, i].mean() >= rk[:, i].mean())),
        Sanity("the learned Ĥ is not separable, so Verlet's symplecticity guarantee does not apply",
               "mean |∂²Ĥ/∂q∂p| > 10⁻⁶ (exactly 0 only for H = T(p) + V(q); a trained network is never exactly "
               "separable, so this cannot fail)", sci(mixed[0]), bool(mixed[0] > 1e-6)),
    ))
    values = {"ratio_s42": r42, "mixed_mean": mixed[0], "mixed_share": mixed[0] / hpp[0] * 100,
              "vv_s42": float(np.nanmean(vv_o)), "rk_s42": float(np.nanmean(rk_o)),
              "ratio_all": float(vv[:, i].mean() / rk[:, i].mean()), "seeds": rk.shape[0], "seed_first": s0}
    return Report(SLUG, tables={"drift": drift, "separability": sep}, claims=claims, values=values)
