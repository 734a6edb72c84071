"""Chapter 16: which structure does the work. The ladder MLP → second-order net → Newtonian net →
separable HNN → HNN, one constraint added per rung, under the matched protocol on the pendulum,
Hénon-Heiles and Kepler (issue 31; Gruver et al., ICLR 2022, on second-order structure)."""

from __future__ import annotations

import numpy as np

from hnnbook import names, systems
from hnnbook.analyses.tables import describe_model, late_slope, late_slopes, mean_est, per_seed, ratio_est, setup_values
from hnnbook.book import Claim, Claims, Report, Table, pm, sci
from hnnbook.metrics import mean_std

SLUG = "ladder"
#: The rungs, from no structure to the full Hamiltonian one.
RUNGS = ("mlp", "second_order", "newtonian", "separable_hnn", "hnn")
#: The rungs whose field splits into dq/dt(p) and dp/dt(q), rolled out by velocity Verlet too.
SPLIT = ("newtonian", "separable_hnn")
#: Ours: "matches the HNN" means a ratio of means within this factor of 1 (the verdicts' margin
#: for a ratio, so "matches" asks what "reproduced" asks of the paper's numbers).
MATCH = 2.0
#: Ours: a late-window slope of log(drift) against log(T) below this is bounded (half-way between
#: bounded, 0, and growing like T, 1; chapter 10's threshold).
BOUNDED_SLOPE = 0.5
#: Ours: the late window holds the horizons from this fraction of the longest on.
LATE = 0.1


def _label(run: str) -> str:
    """``"HNN + RK4"``; the Newtonian net's Verlet is a splitting of its field, not the §5 diagnostic."""
    return f"{names.MODEL['newtonian']} + Verlet" if run == "newtonian_verlet" else names.run_with_method(run)


def _system(res, key: str):
    """Tables, claims and values of one system's ladder (``key``: ``"pendulum"``, ...): values
    ``params_<kind>``, ``horizon``, ``dim``, the second-order/HNN ratios ``so_mse`` and ``so_drift``
    with their verdicts ``so_*_tier``, and ``step_<rung>_drift`` the drift ratio of each rung over
    the next one up."""
    cfg, title = res.config, systems.get(res.config.data.system).label
    dim = systems.get(cfg.data.system).dim
    hs = [float(h) for h in res["horizons"]]
    i, at = len(hs) - 1, f"T = {hs[-1]:g}"
    late = [j for j, h in enumerate(hs) if h >= LATE * hs[-1]]
    runs = [*RUNGS, *(f"{k}_verlet" for k in SPLIT if f"drift_{k}_verlet" in res)]
    drift = {r: per_seed(res[f"drift_{r}"]) for r in runs}          # (S, H)
    mse = {r: per_seed(res[f"mse_{r}"]) for r in runs}
    valid = {r: res[f"valid_{r}"].mean(1) for r in runs}              # (S,)
    dl = {r: per_seed(res[f"dL_{r}"]) for r in runs} if "ref_dL" in res else {}
    counts = {k: int(res[f"n_parameters_{k}"]) for k in RUNGS}

    models = Table(("model", "architecture", "parameters", "vs the MLP", "best val. loss", "training time / model"),
                   tuple((names.MODEL[k], describe_model(k, cfg, dim), f"{counts[k]:,}",
                          f"{counts[k] / counts['mlp'] - 1:+.1%}", pm(*mean_std(res[f"best_val_{k}"])),
                          f"{np.median(res[f'train_seconds_{k}']) / 60:.1f} min") for k in RUNGS),
                   f"{title[0].upper() + title[1:]}: the rungs, their parameters against the MLP's, best validation "
                   "loss (mean ± std over seeds; the protocol's central-difference loss over all components: for "
                   "the two new rungs its q̇ part is the targets' own error, a constant) and median training time "
                   "per model on one core")
    head = ("run", f"traj. MSE, {at}", "/ HNN's", f"energy drift, {at}", "/ HNN's", "valid time",
            "late drift slope")
    rows = []
    for r in runs:
        rows.append((_label(r), pm(*mean_std(mse[r][:, i])), ratio_est(mse[r][:, i], mse["hnn"][:, i]).text("ratio"),
                     pm(*mean_std(drift[r][:, i])), ratio_est(drift[r][:, i], drift["hnn"][:, i]).text("ratio"),
                     pm(*mean_std(valid[r])), late_slope(drift[r], hs, late).text("plain")))
    metrics = Table(head, tuple(rows),
                    f"{title[0].upper() + title[1:]}: per run, mean ± std over seeds of the trajectory MSE and the "
                    f"maximum energy drift at {at} and of the valid-prediction time; the ratio of means to the HNN's "
                    "(95% interval, seeds paired); the late-window slope of log(mean drift) against log T over "
                    f"T ≥ {LATE * hs[-1]:g} (95% interval over seeds; below {BOUNDED_SLOPE:g}: bounded, our threshold)")
    tables = {"models": models, "metrics": metrics}
    if dl:
        tables["angular"] = Table(("run", f"ang. mom. drift, {at}", "/ HNN's"),
                                  tuple((_label(r), pm(*mean_std(dl[r][:, i])),
                                         ratio_est(dl[r][:, i], dl["hnn"][:, i]).text("ratio")) for r in runs),
                                  f"Kepler: maximum drift of |L − L₀| up to {at}, mean ± std over seeds, and the ratio "
                                  f"of means to the HNN's (RK4 on the true field: {sci(float(res['ref_dL'].mean(0)[i]), 2)})")
    steps = list(zip(RUNGS[:-1], RUNGS[1:], strict=True))
    tables["steps"] = Table(("step", f"drift ratio, {at}", f"traj. MSE ratio, {at}"),
                            tuple((f"{names.MODEL[a]} → {names.MODEL[b]}",
                                   ratio_est(drift[a][:, i], drift[b][:, i]).text("ratio"),
                                   ratio_est(mse[a][:, i], mse[b][:, i]).text("ratio")) for a, b in steps),
                            f"{title[0].upper() + title[1:]}: what each step of the ladder buys, the ratio of means of "
                            "the rung below over the rung above (RK4, 95% intervals, seeds paired); the product of a "
                            "column is the MLP/HNN ratio")

    newton = ("on a one-dimensional system every force field of q is a gradient, so the Newtonian net's drift is "
              f"bounded as well (late slope below {BOUNDED_SLOPE:g})" if dim == 1 else
              "a force field that need not be curl-free lets the drift grow: the Newtonian net's late drift slope "
              "is above the separable HNN's")
    gap = "" if dim == 1 else " minus the separable HNN's, seeds paired"
    so_mse, so_drift = (ratio_est(m["second_order"][:, i], m["hnn"][:, i]) for m in (mse, drift))
    why = ("Gruver et al. (ICLR 2022) report that second-order structure, not energy conservation, is what "
           "makes HNNs work; " f"'matches': within {MATCH:g}× of the HNN's (our margin)")
    claims = [
        Claim(f"the second-order net matches the HNN in trajectory MSE ({title})",
              f"ratio of mean trajectory MSE second-order/HNN at {at}, {title}", None, so_mse, null=1.0,
              kind="ratio", expects="=", margin=MATCH, note=why, key=f"gruver_mse_{key}"),
        Claim(f"the second-order net matches the HNN in energy drift ({title})",
              f"ratio of mean drift second-order/HNN at {at}, {title}", None, so_drift, null=1.0, kind="ratio",
              expects="=", margin=MATCH, note=why, key=f"gruver_drift_{key}"),
        Claim(f"second-order structure alone buys part of the HNN's drift advantage ({title})",
              f"ratio of mean drift MLP/second-order at {at}, {title}", None,
              ratio_est(drift["mlp"][:, i], drift["second_order"][:, i]), null=1.0, kind="ratio", expects=">"),
        Claim(f"the Hamiltonian structure buys the rest: the HNN's drift is below the second-order net's ({title})",
              f"ratio of mean drift second-order/HNN at {at}, {title}", None, so_drift, null=1.0, kind="ratio",
              expects=">"),
        Claim(f"bounded drift appears at the step to the separable HNN (a curl-free force): its late drift slope "
              f"is below {BOUNDED_SLOPE:g} ({title})", f"late-window slope of the separable HNN's drift, {title}", None,
              late_slope(drift["separable_hnn"], hs, late), null=BOUNDED_SLOPE, kind="plain", expects="<"),
        Claim(newton + f" ({title})", f"late-window slope of the Newtonian net's drift{gap}, {title}", None,
              _slope_gap(drift, hs, late, dim), null=BOUNDED_SLOPE if dim == 1 else 0.0, kind="plain",
              expects="<" if dim == 1 else ">"),
    ]
    if "fresh_mse_hnn" in res:
        fd = {k: res[f"fresh_drift_{k}"] for k in RUNGS}      # (S, H): each seed's mean over the fresh set
        fm = {k: res[f"fresh_mse_{k}"] for k in RUNGS}
        lo, hi = (float(v) for v in res["fresh_h0"])
        tables["fresh"] = Table(
            ("run", f"traj. MSE, {at}", "/ HNN's", f"energy drift, {at}", "/ HNN's", "rollouts diverged"),
            tuple((_label(k), pm(*mean_std(fm[k][:, i])), ratio_est(fm[k][:, i], fm["hnn"][:, i]).text("ratio"),
                   pm(*mean_std(fd[k][:, i])), ratio_est(fd[k][:, i], fd["hnn"][:, i]).text("ratio"),
                   f"{int(res[f'fresh_diverged_{k}'].sum())}") for k in RUNGS),
            f"{title[0].upper() + title[1:]}, the fresh set: the same models (RK4) on fresh initial conditions "
            f"whose H0 lies in the training range (theirs: {lo:.3g} to {hi:.3g}); each seed's mean over them, "
            "then mean ± std over seeds and the ratio of means to the HNN's (95% interval, seeds paired); "
            "rollouts diverged: over all seeds")
        for metric, arr in (("trajectory MSE", fm), ("energy drift", fd)):
            short = "mse" if metric == "trajectory MSE" else "drift"
            claims.append(Claim(f"the second-order net matches the HNN in {metric} ({title}, fresh set)",
                                f"ratio of mean {metric} second-order/HNN at {at}, {title}, fresh set", None,
                                ratio_est(arr["second_order"][:, i], arr["hnn"][:, i]), null=1.0, kind="ratio",
                                expects="=", margin=MATCH, note=why, key=f"gruver_{short}_{key}_fresh"))
    values = {f"params_{k}": f"{counts[k]:,}" for k in RUNGS} | {"horizon": hs[-1], "dim": dim,
                                                                   "so_mse_tier": claims[0].tier,
                                                                   "so_drift_tier": claims[1].tier,
                                                                   "so_mse": so_mse.text("ratio"),
                                                                   "so_drift": so_drift.text("ratio")}
    values |= {f"step_{a}_drift": ratio_est(drift[a][:, i], drift[b][:, i]).text("ratio") for a, b in steps}
    for c in claims:  # the fresh set's verdicts and ratios, where there is one
        if c.key.endswith("_fresh"):
            short = c.key.split("_")[1]
            values |= {f"so_{short}_fresh": c.ours.text("ratio"), f"so_{short}_fresh_tier": c.tier}
    return tables, claims, values


def _slope_gap(drift, hs, late, dim: int):
    """The Newtonian net's late slope (d = 1), or its excess over the separable HNN's, seeds paired."""
    newton = late_slopes(drift["newtonian"], hs, late)
    return mean_est(newton if dim == 1 else newton - late_slopes(drift["separable_hnn"], hs, late))


def report(results: dict) -> Report:
    """Chapter 16's tables, checks and glued values from ``results`` (system -> its ``ladder_<system>``
    result): per system ``<system>_<table>`` and values ``<system>_<key>``; the protocol's facts from
    the pendulum's config."""
    tables, claims, values = {}, [], setup_values(results["pendulum"].config)
    for key, res in results.items():
        t, c, v = _system(res, key)
        tables |= {f"{key}_{n}": x for n, x in t.items()}
        claims += c
        values |= {f"{key}_{n}": x for n, x in v.items()}
    return Report(SLUG, tables=tables, claims=Claims(tuple(claims)), values=values)
