"""Chapter 15: the baselines the paper names (§7, limitation (ii)), SympNets and a Lagrangian network,
beside the MLP, the HNN and the separable HNN under one protocol."""

from __future__ import annotations

import numpy as np

from hnnbook import names, paper
from hnnbook.analyses.tables import per_seed, ratio_est
from hnnbook.book import Claim, Claims, Report, Sanity, Table, pm, sci
from hnnbook.metrics import mean_std

SLUG = "baselines"
#: The baselines the paper names, in the order the chapter discusses them.
BASELINES = ("g_sympnet", "la_sympnet", "lnn")
#: Largest |JᵀΩJ − Ω| a trained SympNet map may show and still be symplectic to round-off.
ROUNDOFF = 1e-10
#: The largest fraction of an LNN's rollout states at which its guard may act (our threshold).
GUARDED_LIMIT = 0.01


def _describe(kind: str, cfg) -> str:
    m = next(m for m in cfg.models if m.kind == kind)
    h = m.hidden
    if kind == "g_sympnet":
        return f"{len(h)} gradient modules of width {h[0]}"
    if kind == "la_sympnet":
        return f"{len(h)} layers of {h[0]} linear sublayers + activation"
    if kind == "separable_hnn":
        return f"2 × (1→{'→'.join(map(str, h))}→1)"
    out = 2 if kind == "mlp" else 1
    return f"2→{'→'.join(map(str, h))}→{out}"


def report(res) -> Report:
    cfg = res.config
    kinds = [str(k) for k in res["kinds"]]
    hs = [float(h) for h in res["horizons"]]
    i = len(hs) - 1
    drift = {k: per_seed(res[f"drift_{k}"]) for k in kinds}     # (S, H)
    mse = {k: per_seed(res[f"mse_{k}"]) for k in kinds}
    valid = {k: res[f"valid_{k}"].mean(1) for k in kinds}       # (S,)
    secs = {k: res[f"train_seconds_{k}"] for k in kinds}
    name = names.MODEL

    models = Table(
        ("model", "architecture", "parameters", "rolled out by", "evaluations / step", "best val. loss",
         "training time / model"),
        tuple((name[k], _describe(k, cfg), f"{int(res[f'n_parameters_{k}']):,}", names.ROLLOUT[k],
               f"{float(res[f'evals_{k}']):g}", pm(*mean_std(res[f"best_val_{k}"])),
               f"{np.median(secs[k]) / 60:.1f} min") for k in kinds),
        "The models: parameters, rollout, best validation loss (mean ± std over seeds; the SympNets' is "
        "the forward-difference loss of their map, the others' the central-difference loss of their "
        "field) and the median training time per model on one core (from each model's sidecar; the "
        "MLP, HNN and separable HNN were trained in earlier sessions, on other CPUs of the same kind)")
    cols = tuple(f"T = {h:g}" for h in hs)
    drift_table = Table(("model", *cols), tuple((name[k], *(pm(*mean_std(drift[k][:, j])) for j in range(len(hs))))
                                               for k in kinds),
                        "Maximum energy drift in the true H up to each horizon, mean ± std over seeds (RK4 "
                        f"on the true field: {sci(res['ref_drift'].mean(0)[i])} at T = {hs[i]:g})")
    mse_table = Table(("model", *cols), tuple((name[k], *(pm(*mean_std(mse[k][:, j])) for j in range(len(hs))))
                                             for k in kinds),
                      "Trajectory MSE against the RK4 reference at each horizon, mean ± std over seeds")
    n_total = res[f"diverged_{kinds[0]}"].size
    valid_table = Table(("model", "valid-prediction time", "rollouts diverged"),
                        tuple((name[k], pm(*mean_std(valid[k])),
                               f"{int(np.isfinite(res[f'diverged_{k}']).sum())} of {n_total}") for k in kinds),
                        "Valid-prediction time (first ‖x̂ − x‖ > 0.1; the whole span T = "
                        f"{hs[i]:g} if never), mean ± std over seeds, and rollouts that diverged")

    oq = "the paper names these baselines (§7 (ii)) and reports no number for them"
    pd = paper.DRIFT
    claims = [Claim("under matched RK4 the HNN reduces mean energy drift at T = 100 by 42× (against the MLP)",
                    f"ratio of mean drift MLP/HNN at T = {hs[i]:g}", pd["ratio_100"],
                    ratio_est(drift["mlp"][:, i], drift["hnn"][:, i]), null=1.0, kind="ratio",
                    note="the paper's headline, on the same models as chapter 03")]
    for k in ("separable_hnn", *BASELINES):
        claims.append(Claim(f"the HNN's energy advantage holds against the {name[k]}",
                            f"ratio of mean drift {name[k]}/HNN at T = {hs[i]:g}", None,
                            ratio_est(drift[k][:, i], drift["hnn"][:, i]), null=1.0, kind="ratio", note=oq))
    for k in BASELINES:
        claims.append(Claim(f"the HNN's trajectory accuracy holds against the {name[k]}",
                            f"ratio of mean trajectory MSE {name[k]}/HNN at T = {hs[i]:g}", None,
                            ratio_est(mse[k][:, i], mse["hnn"][:, i]), null=1.0, kind="ratio", note=oq))

    guarded = res["guarded_lnn"]
    defects = {k: float(res[f"symplectic_{k}"].max()) for k in BASELINES if f"symplectic_{k}" in res}
    counts = {k: int(res[f"n_parameters_{k}"]) for k in kinds}
    sanity = (
        Sanity("(ours) every trained SympNet map is symplectic to round-off at the test initial conditions "
               "(a property of the architecture: it cannot fail, so it checks the code)",
               f"max |JᵀΩJ − Ω| ≤ {ROUNDOFF:g}", ", ".join(f"{name[k]} {v:.1e}" for k, v in defects.items()),
               all(v <= ROUNDOFF for v in defects.values())),
        Sanity("(ours) the G-SympNet and the LNN are parameter-matched to the MLP and the HNN within 1 %",
               "|count − matched count| / matched count", f"G-SympNet {counts['g_sympnet']:,} vs MLP "
               f"{counts['mlp']:,}; LNN {counts['lnn']:,} vs HNN {counts['hnn']:,}",
               abs(counts["g_sympnet"] - counts["mlp"]) <= 0.01 * counts["mlp"]
               and abs(counts["lnn"] - counts["hnn"]) <= 0.01 * counts["hnn"]),
        Sanity("(ours) the LNN is a Lagrangian model along its rollouts: its field there is the Euler–Lagrange "
               "solution, not the singular-Hessian guard's (this one can fail: it checks our guard)",
               f"guard active at under {GUARDED_LIMIT:.0%} of the rollout states, every seed",
               f"active at {guarded.mean():.1%} of them (per seed {', '.join(f'{g:.0%}' for g in guarded)}); "
               f"median smallest |∂²L̂/∂q̇²| {np.median(res['hessian_lnn']):.2g} against the guard "
               f"{float(res['lnn_guard']):g}", bool((guarded < GUARDED_LIMIT).all())),
    )
    m = {k: float(drift[k][:, i].mean()) for k in kinds}
    values = {f"{k}_over_hnn": m[k] / m["hnn"] for k in kinds}
    values |= {f"mse_{k}_over_hnn": float(mse[k][:, i].mean() / mse["hnn"][:, i].mean()) for k in kinds}
    values |= {f"valid_{k}": float(valid[k].mean()) for k in kinds}
    values |= {f"minutes_{k}": float(np.median(secs[k]) / 60) for k in kinds}
    values |= {f"params_{k}": counts[k] for k in kinds}
    values |= {f"drift_{k}": m[k] for k in kinds}
    values["lnn_guard"] = float(res["lnn_guard"])
    values["lnn_guarded"] = float(res["guarded_lnn"].mean())
    values["lnn_hessian"] = float(np.median(res["hessian_lnn"]))
    values["best_drift"] = name[min(kinds, key=m.get)]
    values["best_valid"] = name[max(kinds, key=lambda k: valid[k].mean())]
    return Report(SLUG, tables={"models": models, "drift": drift_table, "mse": mse_table, "valid": valid_table},
                  claims=Claims(tuple(claims), sanity=sanity), values=values)
