"""Chapter 10: the remedies the paper proposes, run: the model x integrator grid at the longest
horizon, the separable HNN's fit, and the integrators' declared properties (paper §7 (a)-(b))."""

from __future__ import annotations

import math

import numpy as np

from hnnbook import names
from hnnbook.analyses.tables import early_index, kind_index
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
    i, i5 = len(hs) - 1, early_index(hs)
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
                       "Field evaluations per step (implicit midpoint: 1 + fixed-point iterations to 1e-13, seed 0)")
    diverged = grid_table(lambda r, c: f"{int(np.isfinite(res['diverged'][r, c]).sum())} / {res['diverged'][r, c].size}",
                          "Diverged rollouts (a non-finite state or |x| > 10³) of all seeds × test trajectories, "
                          "excluded from the means from that time on")
    d = {k: v[0][:, i].mean() for k, v in per.items()}
    d5 = {k: v[0][:, i5].mean() for k, v in per.items()}
    sep_v, hnn_rk, hnn_vd = d["separable_hnn", "verlet"], d["hnn", "rk4"], d["hnn", "verlet"]
    hnn_im, hnn_tao = d["hnn", "implicit_midpoint"], d["hnn", "tao"]

    def bounded(statement, key, name):
        return Claim(statement, f"{name} drift at T = {hs[i]:g} within 2× of T = {hs[i5]:g}", "proposed, not run",
                     f"{sci(d5[key])} → {sci(d[key])}", bool(d[key] <= 2 * d5[key]))

    def beats_diagnostic(statement, key, name):
        return Claim(statement, f"{name} drift < HNN + Verlet (diagnostic) drift", "proposed, not run",
                     f"{sci(d[key])} vs {sci(hnn_vd)}", bool(d[key] < hnn_vd))

    claims = Claims((
        bounded("(a) a separable Ĥ makes Verlet symplectic: its drift stays bounded", ("separable_hnn", "verlet"),
                "separable HNN + Verlet"),
        Claim("(a) with a separable Ĥ, Verlet no longer loses to RK4 on the generic HNN",
              "separable HNN + Verlet drift ≤ generic HNN + RK4 drift", "proposed, not run",
              f"{sci(sep_v)} vs {sci(hnn_rk)}", bool(sep_v <= hnn_rk)),
        beats_diagnostic("(b) a symplectic integrator for general H fixes the generic HNN's Verlet result",
                         ("hnn", "implicit_midpoint"), "HNN + implicit midpoint"),
        bounded("(b) implicit midpoint on the generic HNN is bounded", ("hnn", "implicit_midpoint"),
                "HNN + implicit midpoint"),
        beats_diagnostic("(b) an explicit method for non-separable Ĥ (Tao's) also fixes the Verlet result",
                         ("hnn", "tao"), "HNN + Tao"),
        bounded("(b) Tao's method on the generic HNN is bounded", ("hnn", "tao"), "HNN + Tao"),
    ))
    best = {rk: min(cols_k, key=lambda ck: d[rk, ck]) for rk in rows_k}
    values = {"sep_verlet": float(sep_v), "hnn_rk4": float(hnn_rk), "hnn_verlet": float(hnn_vd),
              "hnn_imr": float(hnn_im), "hnn_tao": float(hnn_tao),
              "n_diverged": int(np.isfinite(res["diverged"]).sum())}
    best_t = Table(("model", "lowest-drift integrator", "drift"),
                   tuple((names.MODEL[rk], names.METHOD[best[rk]], sci(d[rk, best[rk]])) for rk in rows_k),
                   "Best cell of each row")
    return Report(SLUG, tables={"drift": drift, "mse": mse, "evals": evals, "best": best_t, "diverged": diverged},
                  claims=claims, values=values)
