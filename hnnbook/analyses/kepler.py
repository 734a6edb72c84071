"""Chapter 09: the Kepler matched-integrator table (paper §6, Table 7), divergence shown, not hidden.

Per seed, each metric is the mean over the test trajectories that had not diverged by that
horizon; the ratio column is the mean ± std over seeds of the per-seed ratio A_s / B_s (the
paper does not say how its spread is computed; the ratio of means is given beside it).
"""

from __future__ import annotations

import numpy as np

from hnnbook import names, paper, systems
from hnnbook.analyses.tables import (
    beside,
    boot,
    design_values,
    divergence_table,
    draw_seed_ratio,
    horizon_index,
    mean_est,
)
from hnnbook.book import Claim, Claims, Report, Sanity, Table, pm, reported, sci, times
from hnnbook.metrics import mean_std, nanmean

SLUG = "kepler"
METRICS = {"mse": "Traj MSE", "drift": "Energy drift", "dL": "Ang. mom. drift"}
#: Readings of ours where the paper leaves a choice open, with the effect of the alternative.
CONVENTION = {"mse": "our reading: ‖x̂ − x‖² summed over the 6 state components and averaged over the samples "
                     "0..T; averaging over the components instead would divide it by 6 (ratios unchanged)",
              "dL": "‖L(t) − L(0)‖, the Euclidean norm of the vector's change, maximised over t ≤ T (our reading)"}
#: The metrics the claims check, in their order, with the words their statements use.
CLAIMED = (("drift", "energy drift"), ("dL", "angular-momentum drift"), ("mse", "trajectory MSE"))


def report(res, proto=None, draws=None) -> Report:
    """``res``: the Kepler result; ``proto``: :func:`hnnbook.experiments.protocol.run` of its
    config, for the parameter counts (optional); ``draws``: the Kepler data-draw ensemble
    (:data:`hnnbook.experiments.data_draws.KEPLER`), where each headline ratio is judged a second
    time, on its fresh sets (optional)."""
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
                         *((reported(*pa[0]), reported(*pa[1]), f"{pa[2][0]:.1f} ± {pa[2][1]:.1f}") if pa else ("—",) * 3)))
    table = Table(("T", "metric", "A (ours)", "B (ours)", "A/B per seed (ours)", "A/B of means (ours)",
                   "A (paper)", "B (paper)", "A/B (paper)"), tuple(rows),
                  "3D Kepler matched-integrator comparison, mean ± std over seeds")
    div = divergence_table(res, {k: names.STYLE[k].label for k in ("mlp", "hnn")}, f"|q| < {systems.Kepler.divergence_radius:g} or |x| > 10³")
    i = len(hs) - 1
    ref = Table(("RK4 on the true field at the last horizon", "ours (max over test trajectories)", "paper"),
                (("energy drift", sci(res["ref_drift"][:, i].max()), sci(paper.KEPLER_RK4["drift"])),
                 ("‖L(t) − L(0)‖", sci(res["ref_dL"][:, i].max()), sci(paper.KEPLER_RK4["dL"]))),
                "Sanity check: the reference conserves energy and angular momentum")
    ratio = {m: per[m, hs[-1]][2] for m in METRICS}
    t = f"T = {hs[-1]:g}"
    first = (float(res["ref_drift"][0, i]), float(res["ref_dL"][0, i]))
    items = []
    for m, label in CLAIMED:
        (pa, sa), (pb, sb), (pr, sr) = paper.KEPLER[m][-1]
        a, b, _ = per[m, hs[-1]]
        items += [
            Claim(f"the HNN's {label} at T = 10 is {pr:.1f} ± {sr:.1f}× smaller than the MLP's",
                  f"mean per-seed ratio A/B of {label} at {t}", pr, mean_est(ratio[m]), spread=sr, null=1.0,
                  kind="ratio", note="the paper does not say how its spread is computed; ours is over seeds",
                  headline=f"Kepler, {t}: {label} ratio MLP/HNN"),
            Claim(f"the MLP's {label} at T = 10 is {sci(pa)} ± {sci(sa)}", f"mean MLP {label} at {t}", pa,
                  mean_est(a), spread=sa, note=CONVENTION.get(m, "")),
            Claim(f"the HNN's {label} at T = 10 is {sci(pb)} ± {sci(sb)}", f"mean HNN {label} at {t}", pb,
                  mean_est(b), spread=sb, note=CONVENTION.get(m, "")),
        ]
    pr, sr = paper.KEPLER["drift"][-1][2]
    items.append(Claim(f"the spread across seeds ({sr:.1f} on the ratio {pr:.1f}) is small enough that the drift "
                       "advantage is well outside noise",
                       f"mean over standard deviation of the per-seed drift ratio A/B at {t}", pr / sr,
                       boot(lambda r: r.mean() / r.std(ddof=1), ratio["drift"]), null=1.0, kind="plain",
                       note="the paper's value is its mean ratio over its ± (our reading of 'well outside noise')"))
    # Table 7 at the horizons before the last: the mean per-seed ratio of every metric
    for h in hs[:-1]:
        if h not in paper.KEPLER_HORIZONS:
            continue
        for m, label in CLAIMED:
            pr, sr = paper.KEPLER[m][paper.KEPLER_HORIZONS.index(h)][2]
            items.append(Claim(f"Table 7: at T = {h:g} the {label} ratio A/B is {pr:.1f} ± {sr:.1f}",
                               f"mean per-seed ratio A/B of {label} at T = {h:g}", pr, mean_est(per[m, h][2]), spread=sr,
                               null=1.0, kind="ratio", note="the paper does not say how its spread is computed; ours is "
                                                            "over seeds"))
    built = ()
    if proto is not None:
        counts = dict(zip(proto["kinds"], proto["n_parameters"], strict=True))
        built = tuple(Sanity(f"(paper) the Kepler {names.MODEL[k]} has {paper.KEPLER_PARAMETERS[k]:,} trainable "
                             "parameters", "trainable parameters equal the paper's (fixed by construction: the widths "
                             "are the paper's)", f"{int(counts[k]):,}", int(counts[k]) == paper.KEPLER_PARAMETERS[k])
                      for k in ("mlp", "hnn"))
    j = None if draws is None else horizon_index(draws, hs[-1])
    twins = {3 * k: (lambda m=m: draw_seed_ratio(draws, f"fresh_{m}", j)) for k, (m, _) in enumerate(CLAIMED)}
    claims = Claims(beside(items, draws, twins), sanity=built + (
        Sanity(f"RK4 on the analytic field conserves energy (~{sci(paper.KEPLER_RK4['drift'])}) and L "
               f"(~{sci(paper.KEPLER_RK4['dL'])}) at T = 10 on the first orbit",
               "both below 10⁻¹⁰ on the first test orbit (the paper's Figure 9 shows one orbit)",
               f"{sci(first[0])}, {sci(first[1])} (max over the test orbits: {sci(res['ref_drift'][:, i].max())}, "
               f"{sci(res['ref_dL'][:, i].max())})", bool(max(first) < 1e-10)),
    ))
    values = {"drift_ratio": float(ratio["drift"].mean()), "dL_ratio": float(ratio["dL"].mean()),
              "mse_ratio": float(ratio["mse"].mean())}
    values |= design_values(claims.items, [m for m, _ in CLAIMED])
    # ours over the paper's, per metric: the ratio A/B, the MLP's value and the HNN's (the claims' order)
    for k, (m, _) in enumerate(CLAIMED):  # the order of the claims' loop above
        for j, who in enumerate(("ratio", "mlp", "hnn")):
            values[f"{m}_{who}_factor"] = items[3 * k + j].factor
    return Report(SLUG, tables={"main": table, "diverged": div, "reference": ref}, claims=claims, values=values)
