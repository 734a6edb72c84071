"""Chapter 12: MLP vs HNN vs separable HNN on the chaotic Hénon-Heiles system (paper §7 (c))."""

from __future__ import annotations

from hnnbook import names
from hnnbook.analyses.tables import divergence_table, early_index, per_seed, ratio_est, setup_values
from hnnbook.book import Claim, Claims, Report, Table, pm, sci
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
                  (("true system from a 10⁻⁸ perturbed start", f"{vt.mean():.2f} (over test trajectories)", "100%"),
                   *((name[k], pm(*mean_std(runs[k].valid.mean(1))), f"{runs[k].valid.mean() / vt.mean():.0%}")
                     for k in labels)),
                  f"Valid-prediction time: first t with ‖x̂(t) − x(t)‖ > 0.1 (horizon {hs[-1]:g})")
    i, i5 = len(hs) - 1, early_index(hs)
    d = {k: drift_s[k][:, i].mean() for k in labels}
    v = {k: runs[k].valid.mean() for k in labels}
    t_end = float(hs[-1])
    separated = int((vt < t_end - 1e-9).sum())
    oq = "open question (c) of the paper, which reports no number"
    seeds = {k: drift_s[k][:, i] for k in labels}
    claims = [
        Claim("the HNN's bounded-drift advantage persists on Hénon-Heiles", f"ratio of mean drift MLP/HNN at T = {t_end:g}",
              None, ratio_est(seeds["mlp"], seeds["hnn"]), null=1.0, kind="ratio", note=oq, expects=">"),
        Claim("the HNN's drift stays bounded on Hénon-Heiles", f"HNN mean drift at T = {t_end:g} over that at T = {hs[i5]:g}",
              None, ratio_est(seeds["hnn"], drift_s["hnn"][:, i5]), null=2.0, kind="ratio", expects="<",
              note="bounded: less than doubled from T = 5 to the end (our criterion); " + oq),
        Claim("structure buys predictability too: the HNN stays valid longer than the MLP",
              "mean valid-prediction time HNN over MLP", None,
              ratio_est(runs["hnn"].valid.mean(1), runs["mlp"].valid.mean(1)), null=1.0, kind="ratio", note=oq,
              expects=">"),
    ]
    values = {"ratio": float(d["mlp"] / d["hnn"]), "valid_true": float(vt.mean()), "n_separated": separated,
              "n_orbits": int(vt.size)}
    if "separable_hnn_verlet" in labels:
        sv = d["separable_hnn_verlet"]
        claims += [
            Claim("(a) the separable HNN + Verlet (symplectic for its Ĥ) drifts less than the same model under RK4",
                  f"separable HNN: Verlet over RK4 drift at T = {t_end:g}", None,
                  ratio_est(seeds["separable_hnn_verlet"], seeds["separable_hnn"]), null=1.0, kind="ratio",
                  note="the integrator's effect at a fixed model; " + oq, expects="<"),
            Claim("(a) the separable model drifts less than the generic HNN (both under RK4)",
                  f"separable HNN over HNN drift at T = {t_end:g}, RK4", None,
                  ratio_est(seeds["separable_hnn"], seeds["hnn"]), null=1.0, kind="ratio",
                  note="the model's effect at a fixed integrator; " + oq, expects="<"),
        ]
        values |= {"sep_verlet_drift": float(sv), "sep_rk4_drift": float(d["separable_hnn"]),
                   "hnn_drift": float(d["hnn"]), "valid_sep": float(v["separable_hnn_verlet"]),
                   "valid_hnn": float(v["hnn"]), "valid_mlp": float(v["mlp"])}
    chaos = Table(("test orbits", "separate by 0.1 from a 10⁻⁸ perturbed start within T = %g" % t_end, "do not"),
                  ((str(vt.size), str(separated), str(vt.size - separated)),),
                  "How chaotic the test set is: a regular orbit's perturbation grows slowly and stays below 0.1")
    div = divergence_table(res, name, "a non-finite state or |x| > 10³")
    values |= {k: v for k, v in setup_values(res.config).items() if k not in values}
    return Report(SLUG, tables={"drift": drift, "mse": mse, "valid": valid, "diverged": div, "chaos": chaos},
                  claims=Claims(tuple(claims)), values=values)
