"""Chapter 09: the Kepler matched-integrator table (paper §6, Table 7), divergence shown, not hidden.

Per seed, each metric is the mean over the test trajectories that had not diverged by that
horizon; the ratio column is the mean ± std over seeds of the per-seed ratio A_s / B_s (the
paper does not say how its spread is computed; the ratio of means is given beside it).
"""

from __future__ import annotations

import numpy as np

from hnnbook import names, paper
from hnnbook.analyses.tables import divergence_table
from hnnbook.book import Claim, Claims, Report, Table, pm, sci, times
from hnnbook.metrics import mean_std, nanmean

SLUG = "kepler"
METRICS = {"mse": "Traj MSE", "drift": "Energy drift", "dL": "Ang. mom. drift"}


def report(res) -> Report:
    """``res``: the Kepler result."""
    hs = [float(h) for h in res["horizons"]]
    runs = {k: res.rollout(k) for k in ("mlp", "hnn")}
    rows, per = [], {}
    for i, h in enumerate(hs):
        j = paper.KEPLER_HORIZONS.index(h) if h in paper.KEPLER_HORIZONS else None
        for m, label in METRICS.items():
            a = nanmean(getattr(runs["mlp"], m)[:, :, i], 1)
            b = nanmean(getattr(runs["hnn"], m)[:, :, i], 1)
            ok = np.isfinite(a) & np.isfinite(b)
            r = a[ok] / b[ok]
            per[m, h] = (a, b, r)
            pa = paper.KEPLER[m][j] if j is not None else None
            rows.append((f"{h:g}", label, pm(*mean_std(a[ok])), pm(*mean_std(b[ok])),
                         f"{r.mean():.2f} ± {r.std(ddof=1) if len(r) > 1 else 0:.2f}", times(a[ok].mean() / b[ok].mean()),
                         *((pm(*pa[0]), pm(*pa[1]), f"{pa[2][0]:.1f} ± {pa[2][1]:.1f}") if pa else ("—",) * 3)))
    table = Table(("T", "metric", "A (ours)", "B (ours)", "A/B per seed (ours)", "A/B of means (ours)",
                   "A (paper)", "B (paper)", "A/B (paper)"), tuple(rows),
                  "3D Kepler matched-integrator comparison, mean ± std over seeds")
    div = divergence_table(res, {k: names.RUN[k] for k in ("mlp", "hnn")}, "|q| < 0.05 or |x| > 10³")
    i = len(hs) - 1
    ref = Table(("RK4 on the true field at the last horizon", "ours (max over test trajectories)", "paper"),
                (("energy drift", sci(res["ref_drift"][:, i].max()), sci(paper.KEPLER_RK4["drift"])),
                 ("‖L(t) − L(0)‖", sci(res["ref_dL"][:, i].max()), sci(paper.KEPLER_RK4["dL"]))),
                "Sanity check: the reference conserves energy and angular momentum")
    ratio = {m: per[m, hs[-1]][2] for m in METRICS}
    p_means = ", ".join(times(paper.KEPLER[m][-1][2][0]) for m in ("mse", "drift", "dL"))
    pd = paper.KEPLER["drift"][-1][2]
    claims = Claims((
        Claim("the HNN has lower trajectory, energy and angular-momentum drift than the MLP at T = 10",
              "per-seed ratio A/B > 1 at every seed, for all three metrics", f"{p_means} (means)",
              ", ".join(f"min {ratio[m].min():.2f}" for m in ("mse", "drift", "dL")),
              bool(all(len(ratio[m]) and ratio[m].min() > 1 for m in ratio))),
        *(Claim(f"the HNN's {label} at T = 10 is {p:.1f}× smaller", "mean per-seed ratio within a factor 2 of the paper's",
                f"{p:.1f} ± {ps:.1f}", f"{ratio[m].mean():.2f}", bool(p / 2 <= ratio[m].mean() <= 2 * p))
          for m, label, (p, ps) in (("drift", "energy drift", paper.KEPLER["drift"][-1][2]),
                                    ("dL", "angular-momentum drift", paper.KEPLER["dL"][-1][2]),
                                    ("mse", "trajectory MSE", paper.KEPLER["mse"][-1][2]))),
        Claim("the advantage is 'slightly smaller' than the pendulum's but well outside noise",
              "mean per-seed energy-drift ratio at least 2 standard deviations above 1", f"{pd[0]:.1f} ± {pd[1]:.1f}",
              f"{ratio['drift'].mean():.2f} ± {ratio['drift'].std(ddof=1) if len(ratio['drift']) > 1 else 0:.2f}",
              bool(len(ratio["drift"]) > 1 and ratio["drift"].mean() - 2 * ratio["drift"].std(ddof=1) > 1)),
        Claim("RK4 on the analytic field conserves energy (~7e-12) and L (~1e-12) at T = 10",
              "both below 1e-10", f"{sci(paper.KEPLER_RK4['drift'])}, {sci(paper.KEPLER_RK4['dL'])}",
              f"{sci(res['ref_drift'][:, i].max())}, {sci(res['ref_dL'][:, i].max())}",
              bool(res["ref_drift"][:, i].max() < 1e-10 and res["ref_dL"][:, i].max() < 1e-10)),
    ))
    values = {"drift_ratio": float(ratio["drift"].mean()), "dL_ratio": float(ratio["dL"].mean()),
              "mse_ratio": float(ratio["mse"].mean())}
    return Report(SLUG, tables={"main": table, "diverged": div, "reference": ref}, claims=claims, values=values)
