"""Chapter 05: test trajectories bucketed by H0 into terciles, metrics at one horizon (paper §4.5, Table 4)."""

from __future__ import annotations

from hnnbook import paper
from hnnbook.book import Claim, Claims, Report, Table, pm, sci, times
from hnnbook.metrics import mean_std, nanmean, terciles

SLUG = "energy_stratified"


def report(res, horizon: float = paper.STRATIFIED_HORIZON) -> Report:
    """``res``: the pendulum result; ``horizon``: where the buckets are compared (the last
    evaluated one if ``horizon`` is not)."""
    hs = [float(h) for h in res["horizons"]]
    i = hs.index(horizon) if horizon in hs else len(hs) - 1
    h0 = res["h0"]
    runs = {k: res.rollout(k) for k in ("mlp", "hnn")}
    rows, ours, paper_rows = [], {}, []
    for name, b in zip(("Low", "Medium", "High"), terciles(h0), strict=False):
        stats = {(m, k): mean_std(nanmean(getattr(r, m)[:, b, i], 1)) for k, r in runs.items() for m in ("mse", "drift")}
        ours[name] = stats
        rows.append((name, f"[{h0[b].min():.3f}, {h0[b].max():.3f}]", f"{h0[b].mean():.3f}",
                     pm(*stats["mse", "mlp"]), pm(*stats["mse", "hnn"]), pm(*stats["drift", "mlp"]),
                     pm(*stats["drift", "hnn"])))
        p = paper.STRATIFIED[name]
        paper_rows.append((name, "[{:.3f}, {:.3f}]".format(*p["h0_range"]), f"{p['h0_mean']:.3f}",
                           *(pm(*p[c]) for c in ("mse_mlp", "mse_hnn", "drift_mlp", "drift_hnn"))))
    heads = ("bucket", "H0 range", "mean H0", "A traj. MSE", "B traj. MSE", "A drift", "B drift")
    t_ours = Table(heads, tuple(rows), f"Ours: energy-stratified test analysis at T = {hs[i]:g}, mean ± std over seeds")
    t_paper = Table(tuple(f"{h} (paper)" if j else h for j, h in enumerate(heads)), tuple(paper_rows),
                    f"Paper, Table 4 (T = {paper.STRATIFIED_HORIZON:g})")
    ga = ours["High"]["drift", "mlp"][0] / ours["Low"]["drift", "mlp"][0]
    gb = ours["High"]["drift", "hnn"][0] / ours["Low"]["drift", "hnn"][0]
    max_b = max(ours[n]["drift", "hnn"][0] for n in ours)
    adv_low = ours["Low"]["drift", "mlp"][0] / ours["Low"]["drift", "hnn"][0]
    adv_high = ours["High"]["drift", "mlp"][0] / ours["High"]["drift", "hnn"][0]
    P = paper.STRATIFIED
    p_max_b = max(P[n]["drift_hnn"][0] for n in P)
    p_adv = [P[n]["drift_mlp"][0] / P[n]["drift_hnn"][0] for n in ("Low", "High")]
    g = paper.STRATIFIED_GROWTH
    claims = Claims((
        Claim("the MLP's mean drift grows ~4.3× from the low- to the high-energy tercile",
              "growth factor A (high/low) ≥ 2", times(g["mlp"]), times(ga), bool(ga >= 2)),
        Claim("the HNN's drift grows less (2.5×) than the MLP's", "growth factor B < growth factor A",
              f"{times(g['hnn'])} vs {times(g['mlp'])}", f"{times(gb)} vs {times(ga)}", bool(gb < ga)),
        Claim("the HNN's bucket-mean drift never exceeds 3.2e-4", "max bucket-mean B drift ≤ 3.2e-4",
              sci(p_max_b), sci(max_b), bool(max_b <= 3.2e-4)),
        Claim("the architectural advantage widens with orbital energy", "drift ratio A/B higher in the high than the low bucket",
              f"{times(p_adv[0])} → {times(p_adv[1])}", f"{times(adv_low)} → {times(adv_high)}", bool(adv_high > adv_low)),
    ))
    values = {"growth_mlp": ga, "growth_hnn": gb}
    return Report(SLUG, tables={"ours": t_ours, "paper": t_paper}, claims=claims, values=values)
