"""Chapter 11: how exact the RK4 references are, against the exact solutions."""

from __future__ import annotations

from hnnbook import paper
from hnnbook.book import Claims, Report, Sanity, Table, sci

SLUG = "exact_references"


def report(res) -> Report:
    """``res``: :func:`hnnbook.experiments.exact_reference.run`."""
    rows = []
    for name in ("pendulum", "kepler"):
        for h, e, dr, de in zip(res[f"{name}_horizons"], res[f"{name}_state_err"], res[f"{name}_drift"],
                                res[f"{name}_exact_drift"], strict=False):
            rows.append((name, f"{h:g}", sci(e), sci(dr), sci(de)))
    table = Table(("system", "T", "max ‖x_RK4 − x_exact‖ (test set)", "max RK4 energy drift", "exact solution's drift"),
                  tuple(rows), "RK4 at Δt = 10⁻² against the exact solutions")
    pe, pd = res["pendulum_state_err"][-1], res["pendulum_drift"][-1]
    ke, kd = res["kepler_state_err"][-1], res["kepler_drift"][-1]
    claims = Claims((), sanity=(
        Sanity("the pendulum reference's energy drift is at the double-precision floor (the paper: "
               f"{sci(min(paper.DRIFT['rk4_truth']))} to {sci(max(paper.DRIFT['rk4_truth']))} over T = 100)",
               f"max RK4 drift at T = 100 below 10⁻¹⁰ (paper: {sci(paper.DRIFT['rk4_truth'][-1])})", sci(pd),
               bool(pd < 1e-10)),
        Sanity("(ours) the pendulum reference is accurate far below the models' errors",
               "max state error at T = 100 below 10⁻⁶ (the HNN's trajectory MSE there is ~10⁻⁴)", sci(pe), bool(pe < 1e-6)),
        Sanity(f"the Kepler reference conserves energy at T = 10 (the paper: ~{sci(paper.KEPLER_RK4['drift'])}, on its "
               "first orbit; chapter 9 checks it there)", "max RK4 drift over the test orbits at T = 10 below 10⁻⁸", sci(kd), bool(kd < 1e-8)),
        Sanity("(ours) the Kepler reference is accurate far below the models' errors",
               "max state error at T = 10 below 10⁻⁴", sci(ke), bool(ke < 1e-4)),
    ))
    return Report(SLUG, tables={"reference": table}, claims=claims,
                  values={"pendulum_err": float(pe), "kepler_err": float(ke), "kepler_drift": float(kd)})
