"""Chapter 05: test trajectories bucketed by H0 into terciles, metrics at one horizon (paper §4.5, Table 4)."""

from __future__ import annotations

from hnnbook import paper
from hnnbook.analyses.tables import boot, ratio_est
from hnnbook.book import Claim, Claims, Report, Table, pm, reported
from hnnbook.metrics import mean_std, nanmean, terciles
from hnnbook.numbers import paper_e

SLUG = "energy_stratified"


def report(res, horizon: float = paper.STRATIFIED_HORIZON) -> Report:
    """``res``: the pendulum result; ``horizon``: where the buckets are compared (the last
    evaluated one if ``horizon`` is not)."""
    hs = [float(h) for h in res["horizons"]]
    i = hs.index(horizon) if horizon in hs else len(hs) - 1
    h0 = res["h0"]
    runs = {k: res.rollout(k) for k in ("mlp", "hnn")}
    rows, ours = [], {}
    for name, b in zip(("Low", "Medium", "High"), terciles(h0), strict=False):
        stats = {(m, k): mean_std(nanmean(getattr(r, m)[:, b, i], 1)) for k, r in runs.items() for m in ("mse", "drift")}
        ours[name] = stats
        p = paper.STRATIFIED[name]
        rows.append((name, "ours", f"[{h0[b].min():.3f}, {h0[b].max():.3f}]", f"{h0[b].mean():.3f}",
                     pm(*stats["mse", "mlp"]), pm(*stats["mse", "hnn"]), pm(*stats["drift", "mlp"]),
                     pm(*stats["drift", "hnn"])))
        rows.append((name, "paper", "[{:.3f}, {:.3f}]".format(*p["h0_range"]), f"{p['h0_mean']:.3f}",
                     *(reported(*p[c]) for c in ("mse_mlp", "mse_hnn", "drift_mlp", "drift_hnn"))))
    heads = ("bucket", "ours or the paper's", "H0 range", "mean H0", "A traj. MSE", "B traj. MSE", "A drift", "B drift")
    table = Table(heads, tuple(rows), f"Energy-stratified test analysis at T = {hs[i]:g}, ours (mean ± std over "
                                      f"seeds) above the paper's Table 4 (T = {paper.STRATIFIED_HORIZON:g}) in each bucket")
    buckets = dict(zip(("Low", "Medium", "High"), terciles(h0), strict=True))

    def bucket_drift(k, name):  # (S,) per-seed mean drift of model k in one bucket
        return nanmean(runs[k].drift[:, buckets[name], i], 1)

    lo_a, hi_a, lo_b, hi_b = (bucket_drift(k, n) for k in ("mlp", "hnn") for n in ("Low", "High"))
    ga, gb = hi_a.mean() / lo_a.mean(), hi_b.mean() / lo_b.mean()
    P = paper.STRATIFIED
    p_g = {k: P["High"][f"drift_{k}"][0] / P["Low"][f"drift_{k}"][0] for k in ("mlp", "hnn")}
    per_bucket_b = [bucket_drift("hnn", n) for n in buckets]
    n = {len(b) for b in buckets.values()}
    sizes = f"{n.pop()} orbits each" if len(n) == 1 else " / ".join(str(len(b)) for b in buckets.values()) + " orbits"
    mse_claims = {n.lower(): Claim(
        f"Table 4: in the {n.lower()} tercile the ratio of mean trajectory MSE A/B is "
        f"{P[n]['mse_mlp'][0] / P[n]['mse_hnn'][0]:.2g}×", f"ratio of mean trajectory MSE A/B in the {n.lower()} tercile",
        P[n]["mse_mlp"][0] / P[n]["mse_hnn"][0],
        ratio_est(*(nanmean(runs[k].mse[:, buckets[n], i], 1) for k in ("mlp", "hnn"))), null=1.0, kind="ratio",
        note="the paper's value is the ratio of its Table 4 means", key=f"stratified_mse_{n.lower()}")
        for n in buckets}
    claims = Claims((
        Claim(f"the MLP's mean drift grows ~{paper.STRATIFIED_GROWTH['mlp']:g}× from the low- to the high-energy "
              "tercile",
              "MLP drift, high over low tercile", p_g["mlp"], ratio_est(hi_a, lo_a), null=1.0, kind="ratio"),
        Claim(f"the HNN's bucket-mean drift never exceeds {paper_e(paper.STRATIFIED_HNN_BOUND, 2)}", "largest tercile-mean HNN drift",
              max(P[n]["drift_hnn"][0] for n in P),
              boot(lambda *b: max(x.mean() for x in b), *per_bucket_b)),
        Claim(f"the architectural advantage widens with orbital energy ({paper.STRATIFIED_ADVANTAGE['Low']:g}× → "
              f"{paper.STRATIFIED_ADVANTAGE['High']:g}×); equivalently, the HNN's "
              f"drift grows less ({paper.STRATIFIED_GROWTH['hnn']:g}×) than the MLP's "
              f"({paper.STRATIFIED_GROWTH['mlp']:g}×)",
              "drift ratio A/B in the high tercile over that in the low", 
              (P["High"]["drift_mlp"][0] / P["High"]["drift_hnn"][0]) / (P["Low"]["drift_mlp"][0] / P["Low"]["drift_hnn"][0]),
              boot(lambda a1, b1, a0, b0: (a1.mean() / b1.mean()) / (a0.mean() / b0.mean()), hi_a, hi_b, lo_a, lo_b),
              null=1.0, kind="ratio",
              note="the two statements are one quantity, (A_high/A_low)/(B_high/B_low); "
                   f"terciles of our test set's H0 (sorted, {sizes}); ours reach {h0.max():.3f}, the paper's {P['High']['h0_range'][1]:.3f}"),
    ) + tuple(mse_claims.values()))
    values = {"growth_mlp": ga, "growth_hnn": gb, "h0_max": float(h0.max()), "paper_h0_max": P["High"]["h0_range"][1]}
    values |= {f"mse_{t}_{w}": text for t, c in mse_claims.items()
               for w, text in (("paper", c.paper_text), ("ours", c.ours_text))}
    return Report(SLUG, tables={"stratified": table}, claims=claims, values=values)
