"""Chapter 10: the remedies the paper proposes, run: the model x integrator grid at the longest
horizon, the separable HNN's fit, and the integrators' declared properties (paper §7 (a)-(b))."""

from __future__ import annotations

import math

import numpy as np

from hnnbook import names
from hnnbook.analyses.tables import kind_index, late_slope, ratio_est
from hnnbook.book import Claim, Claims, Report, Table, pm, sci
from hnnbook.metrics import mean_std, nanmean

SLUG = "remedies"


def method_table(rows, columns) -> Table:
    """The integrators as they declare themselves (:func:`hnnbook.integrators.table`)."""
    def cell(v):
        if isinstance(v, bool):
            return "yes" if v else "no"
        if isinstance(v, float) and math.isnan(v):
            return "1 + iterations"
        return str(v)

    return Table(tuple(columns), tuple(tuple(cell(v) for v in r) for r in rows),
                 "The integrators, as each declares itself (the grid reads these flags)")


def separable_fit(sep_res, main_res) -> Table:
    """Derivative MSE of the separable HNN beside the generic HNN's (same data, seeds, protocol)."""
    cfg = main_res.config
    rows = [(names.MODEL[m.kind], pm(*mean_std(main_res["val_mse"][kind_index(cfg, m.kind)])),
             pm(*mean_std(main_res["test_mse"][kind_index(cfg, m.kind)]))) for m in cfg.models]
    rows.append((names.MODEL["separable_hnn"], pm(*mean_std(sep_res["val_mse"][0])),
                 pm(*mean_std(sep_res["test_mse"][0]))))
    return Table(("model", "best validation MSE", "test MSE"), tuple(rows), "Fit quality, mean ± std over seeds")


def report(res) -> Report:
    """``res``: the integrator-grid result."""
    rows_k, cols_k = list(res["rows"]), list(res["cols"])
    hs = [float(h) for h in res["horizons"]]
    i = len(hs) - 1
    per = {}
    for r, rk in enumerate(rows_k):
        for c, ck in enumerate(cols_k):
            per[rk, ck] = (nanmean(res["drift"][r, c], 1), nanmean(res["mse"][r, c], 1))  # (S, H) each

    def cell(r, c, which):
        v = per[rows_k[r], cols_k[c]][which][:, i]
        mark = (" ✓" if res["symplectic"][r, c] else " †" if res["extended"][r, c]
                else " (diagnostic)" if res["diagnostic"][r, c] else "")
        return pm(*mean_std(v)) + mark

    def grid_table(fn, caption):
        return Table(("model", *(names.METHOD[c] for c in cols_k)),
                     tuple((names.MODEL[rk], *(fn(r, c) for c in range(len(cols_k)))) for r, rk in enumerate(rows_k)),
                     caption)

    drift = grid_table(lambda r, c: cell(r, c, 0),
                       f"Energy drift at T = {hs[i]:g}, mean ± std over seeds (✓: a symplectic map of the model's Ĥ; "
                       "†: symplectic for the augmented Ĥ on the doubled phase space)")
    mse = grid_table(lambda r, c: cell(r, c, 1), f"Trajectory MSE at T = {hs[i]:g}, mean ± std over seeds")
    evals = grid_table(lambda r, c: f"{res['evals'][r, c]:.2f}",
                       "Field evaluations per step (implicit midpoint: 1 + fixed-point iterations to 10⁻¹³, seed 0)")
    diverged = grid_table(lambda r, c: f"{int(np.isfinite(res['diverged'][r, c]).sum())} / {res['diverged'][r, c].size}",
                          "Diverged rollouts (a non-finite state or |x| > 10³) of all seeds × test trajectories, "
                          "excluded from the means from that time on")
    d = {k: v[0][:, i].mean() for k, v in per.items()}
    seeds = {k: v[0][:, i] for k, v in per.items()}  # (S,) per-seed mean drift at the last horizon
    sep_v, hnn_rk, hnn_vd = d["separable_hnn", "verlet"], d["hnn", "rk4"], d["hnn", "verlet"]
    hnn_im, hnn_tao = d["hnn", "implicit_midpoint"], d["hnn", "tao"]
    late = [k for k, h in enumerate(hs) if h >= LATE_FROM]
    slopes = {k: late_slope(v[0], hs, late) for k, v in per.items()}

    def effect(a, b):
        return ratio_est(seeds[a], seeds[b])

    effects = (  # (label, numerator cell, denominator cell): integrator effects, then model effects
        ("integrator, HNN: implicit midpoint / RK4", ("hnn", "implicit_midpoint"), ("hnn", "rk4")),
        ("integrator, HNN: Tao / RK4", ("hnn", "tao"), ("hnn", "rk4")),
        ("integrator, HNN: Verlet (diagnostic) / RK4", ("hnn", "verlet"), ("hnn", "rk4")),
        ("integrator, separable HNN: Verlet / RK4", ("separable_hnn", "verlet"), ("separable_hnn", "rk4")),
        ("model, under RK4: separable HNN / HNN", ("separable_hnn", "rk4"), ("hnn", "rk4")),
        ("model, under RK4: HNN / MLP", ("hnn", "rk4"), ("mlp", "rk4")),
    )
    est = {label: effect(a, b) for label, a, b in effects}
    two_way = Table(("effect at T = %g (ratio of mean drift, 95%% interval over seeds)" % hs[i], "ratio"),
                    tuple((label, est[label].text("ratio")) for label, _, _ in effects),
                    "Which factor moves the drift: the integrator at a fixed model, or the model at a fixed "
                    "integrator (1×: no effect)")
    slope_t = grid_table(lambda r, c: slopes[rows_k[r], cols_k[c]].text("plain"),
                         f"Late-window slope of log(mean drift) against log T over T ≥ {LATE_FROM:g} (95% interval "
                         f"over seeds): ≈ 0 bounded, ≈ 1 growing like T (our criterion)")
    def proposal(statement, quantity, value, note="", kind="ratio", null=1.0):
        return Claim(statement, quantity, None, value, null=null, kind=kind, note=note, expects="<")

    claims = Claims((
        proposal("(a) a separable Ĥ makes Verlet symplectic, so its drift stays bounded",
                 "late-window slope of separable HNN + Verlet drift", slopes["separable_hnn", "verlet"],
                 note=f"proposed, not run by the paper; bounded: a slope below {BOUNDED_SLOPE:g}, half-way between "
                      "bounded (0) and growing like T (1) (our criterion); compare the same model under RK4 in the "
                      "table",
                 kind="plain", null=BOUNDED_SLOPE),
        proposal("(a) with a separable Ĥ, Verlet no longer loses to RK4", "separable HNN: Verlet / RK4 drift",
                 est["integrator, separable HNN: Verlet / RK4"],
                 note="proposed, not run by the paper; the model effect (separable / generic under RK4) is apart"),
        proposal("(b) a symplectic integrator for general H (implicit midpoint) improves on RK4 for the generic HNN",
                 "HNN: implicit midpoint / RK4 drift", est["integrator, HNN: implicit midpoint / RK4"],
                 note="proposed, not run by the paper"),
        proposal("(b) an explicit method for non-separable Ĥ (Tao's) improves on RK4 for the generic HNN",
                 "HNN: Tao / RK4 drift", est["integrator, HNN: Tao / RK4"], note="proposed, not run by the paper"),
    ))
    best = {rk: min(cols_k, key=lambda ck: d[rk, ck]) for rk in rows_k}
    values = {"sep_verlet": float(sep_v), "hnn_rk4": float(hnn_rk), "hnn_verlet": float(hnn_vd),
              "hnn_imr": float(hnn_im), "hnn_tao": float(hnn_tao), "sep_rk4": float(d["separable_hnn", "rk4"]),
              "n_diverged": int(np.isfinite(res["diverged"]).sum()),
              "imr_over_rk4": est["integrator, HNN: implicit midpoint / RK4"].value,
              "tao_over_rk4": est["integrator, HNN: Tao / RK4"].value,
              "sep_verlet_over_rk4": est["integrator, separable HNN: Verlet / RK4"].value,
              "sep_over_hnn": est["model, under RK4: separable HNN / HNN"].value,
              "slope_hnn_rk4": slopes["hnn", "rk4"].value, "slope_mlp_rk4": slopes["mlp", "rk4"].value,
              "slope_sep_verlet": slopes["separable_hnn", "verlet"].value}
    hnn_cells = [k for k in slopes if k[0] in ("hnn", "separable_hnn")]
    steep = max(hnn_cells, key=lambda k: slopes[k].value)
    values |= {"bounded_slope": BOUNDED_SLOPE, "n_hnn_cells": len(hnn_cells),
               "n_hnn_bounded": sum(slopes[k].hi < BOUNDED_SLOPE for k in hnn_cells),
               "steepest_hnn": f"{names.MODEL[steep[0]]} + {names.METHOD[steep[1]]}",
               "steepest_hnn_slope": slopes[steep].text("plain")}
    best_t = Table(("model", "lowest-drift integrator", "drift"),
                   tuple((names.MODEL[rk], names.METHOD[best[rk]], sci(d[rk, best[rk]])) for rk in rows_k),
                   "Best cell of each row")
    return Report(SLUG, tables={"drift": drift, "mse": mse, "evals": evals, "best": best_t, "diverged": diverged,
                                "two_way": two_way, "slopes": slope_t}, claims=claims, values=values)


#: The late window of the boundedness criterion starts here (our choice: past the first period).
LATE_FROM = 10.0
#: A late slope below this counts as bounded (our criterion: half-way between bounded, 0, and
#: growing like T, 1).
BOUNDED_SLOPE = 0.5
