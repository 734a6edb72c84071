"""Chapter 12: MLP vs HNN vs separable HNN on the chaotic Hénon-Heiles system (paper §7 (c))."""

from __future__ import annotations

from hnnbook import names
from hnnbook.analyses.tables import divergence_table, early_index, per_seed
from hnnbook.book import Claim, Claims, Report, Table, pm, sci, times
from hnnbook.metrics import mean_std

SLUG = "henon_heiles"
RUNS = ("mlp", "hnn", "separable_hnn", "separable_hnn_verlet")


def report(res) -> Report:
    """``res``: the Hénon-Heiles result."""
    hs = [float(h) for h in res["horizons"]]
    labels = [k for k in RUNS if k in res.runs]
    name = {k: names.run_with_method(k) for k in labels}
    runs = {k: res.rollout(k) for k in labels}
    drift_s = {k: per_seed(r.drift) for k, r in runs.items()}  # (S, H)
    mse_s = {k: per_seed(r.mse) for k, r in runs.items()}
    rows = [(f"{h:g}", sci(res["ref_drift"][:, i].max()), *(pm(*mean_std(drift_s[k][:, i])) for k in labels))
            for i, h in enumerate(hs)]
    drift = Table(("T", "RK4 truth (max)", *(name[k] for k in labels)), tuple(rows),
                  "Energy drift, mean ± std over seeds")
    rows = [(f"{h:g}", *(pm(*mean_std(mse_s[k][:, i])) for k in labels)) for i, h in enumerate(hs)]
    mse = Table(("T", *(name[k] for k in labels)), tuple(rows), "Trajectory MSE, mean ± std over seeds")
    vt = res["valid_true"]
    valid = Table(("rollout", "valid-prediction time (mean ± std over seeds)", "share of the truth's own"),
                  (("true system from a 1e-8 perturbed start", f"{vt.mean():.2f} (over test trajectories)", "100%"),
                   *((name[k], pm(*mean_std(runs[k].valid.mean(1))), f"{runs[k].valid.mean() / vt.mean():.0%}")
                     for k in labels)),
                  f"Valid-prediction time: first t with ‖x̂(t) − x(t)‖ > 0.1 (horizon {hs[-1]:g})")
    i, i5 = len(hs) - 1, early_index(hs)
    d = {k: drift_s[k][:, i].mean() for k in labels}
    d5 = {k: drift_s[k][:, i5].mean() for k in labels}
    v = {k: runs[k].valid.mean() for k in labels}
    claims = [
        Claim("the HNN's bounded-drift advantage persists on a chaotic system",
              f"mean drift ratio MLP/HNN at T = {hs[i]:g} ≥ 10×", "open question (c)", times(d["mlp"] / d["hnn"]),
              bool(d["mlp"] / d["hnn"] >= 10)),
        Claim("the HNN's drift stays bounded on Hénon-Heiles",
              f"HNN drift at T = {hs[i]:g} within 2× of T = {hs[i5]:g}", "open question (c)",
              f"{sci(d5['hnn'])} → {sci(d['hnn'])}", bool(d["hnn"] <= 2 * d5["hnn"])),
        Claim("structure buys predictability too: the HNN stays valid longer than the MLP",
              "mean valid-prediction time HNN > MLP", "open question (c)", f"{v['hnn']:.2f} vs {v['mlp']:.2f}",
              bool(v["hnn"] > v["mlp"])),
    ]
    values = {"ratio": float(d["mlp"] / d["hnn"]), "valid_true": float(vt.mean())}
    if "separable_hnn_verlet" in labels:
        sv, sv5 = d["separable_hnn_verlet"], d5["separable_hnn_verlet"]
        claims += [
            Claim("(a) on a chaotic system the separable HNN under Verlet (symplectic for its Ĥ) stays bounded",
                  f"separable HNN + Verlet drift at T = {hs[i]:g} within 2× of T = {hs[i5]:g}", "open questions (a), (c)",
                  f"{sci(sv5)} → {sci(sv)}", bool(sv <= 2 * sv5)),
            Claim("(a) the separable HNN + Verlet drifts no more than the generic HNN + RK4",
                  f"mean drift at T = {hs[i]:g}: separable + Verlet ≤ HNN + RK4", "open questions (a), (c)",
                  f"{sci(sv)} vs {sci(d['hnn'])}", bool(sv <= d["hnn"])),
            Claim("(a) the separable HNN stays valid at least as long as the generic HNN",
                  "mean valid-prediction time: separable + Verlet ≥ HNN + RK4", "open questions (a), (c)",
                  f"{v['separable_hnn_verlet']:.2f} vs {v['hnn']:.2f}", bool(v["separable_hnn_verlet"] >= v["hnn"])),
        ]
        values |= {"sep_verlet_drift": float(sv), "hnn_drift": float(d["hnn"]),
                   "valid_sep": float(v["separable_hnn_verlet"]), "valid_hnn": float(v["hnn"]),
                   "valid_mlp": float(v["mlp"])}
    div = divergence_table(res, name, "a non-finite state or |x| > 10³")
    return Report(SLUG, tables={"drift": drift, "mse": mse, "valid": valid, "diverged": div},
                  claims=Claims(tuple(claims)), values=values)
