"""Chapter 13: headline ratios with their uncertainty: the ratio of means (the paper's), per-seed
paired ratios with a 95 % bootstrap CI, and σ/μ across seeds of each model."""

from __future__ import annotations

from hnnbook import paper
from hnnbook.analyses.tables import bootstrap_ratio, per_seed
from hnnbook.book import Claim, Claims, Report, Table, times
from hnnbook.metrics import cv

SLUG = "statistics"


def report(pend, kep, *, seed: int = 0) -> Report:
    """``pend``, ``kep``: the pendulum and Kepler results; ``seed``: the bootstrap generator's."""
    rows = []
    ip, ik = len(pend["horizons"]) - 1, len(kep["horizons"]) - 1
    pa, pb = pend.rollout("mlp"), pend.rollout("hnn")
    ka, kb = kep.rollout("mlp"), kep.rollout("hnn")
    items = [("pendulum", f"T = {pend['horizons'][ip]:g}", "energy drift", per_seed(pa.drift)[:, ip],
              per_seed(pb.drift)[:, ip], times(paper.DRIFT["ratio_100"])),
             ("pendulum", f"T = {pend['horizons'][ip]:g}", "trajectory MSE", per_seed(pa.mse)[:, ip],
              per_seed(pb.mse)[:, ip], times(paper.TRAJ_MSE["ratio"][-1]))]
    for m, label in (("drift", "energy drift"), ("dL", "ang. mom. drift"), ("mse", "trajectory MSE")):
        p = paper.KEPLER[m][-1][2]
        items.append(("Kepler", f"T = {kep['horizons'][ik]:g}", label, per_seed(getattr(ka, m))[:, ik],
                      per_seed(getattr(kb, m))[:, ik], f"{p[0]:.1f} ± {p[1]:.1f}"))
    claims = []
    for sysname, t, label, a, b, paper_v in items:
        mean_r, lo, hi = bootstrap_ratio(a, b, seed=seed)
        rows.append((sysname, t, label, times(a.mean() / b.mean()), f"{mean_r:.3g}", f"[{lo:.3g}, {hi:.3g}]",
                     f"{cv(a):.0%}", f"{cv(b):.0%}", paper_v))
        claims.append(Claim(f"{sysname}, {label} at {t}: the HNN is better than the MLP beyond seed noise",
                            "95% bootstrap CI of the per-seed ratio A/B above 1", paper_v, f"[{lo:.3g}, {hi:.3g}]",
                            bool(lo > 1)))
    table = Table(("system", "horizon", "metric", "ratio of means", "mean per-seed ratio", "95% bootstrap CI",
                   "σ/μ MLP", "σ/μ HNN", "paper"), tuple(rows),
                  "Headline ratios A/B with uncertainty over the 5 seeds")
    return Report(SLUG, tables={"stats": table}, claims=Claims(tuple(claims)))
