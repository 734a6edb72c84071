"""Chapter 07: per-step and per-rollout cost of the inference paths, paper beside ours (paper §4.7)."""

from __future__ import annotations

import platform

import numpy as np

from hnnbook import paper
from hnnbook.analyses.tables import boot
from hnnbook.book import Claim, Claims, Report, Sanity, Table, times

SLUG = "compute_cost"
#: Our sanity margins (the speed-ups that hold with room to spare on both machines seen): the
#: closed-form field against autograd, and a compiled step against the plain path.
CLOSED_FORM, COMPILED = 2, 5


def report(res, conditions: dict | None = None, *, rollout_steps: int = 10_000) -> Report:
    """``res``: the arrays of :func:`hnnbook.experiments.compute_cost.run`; ``conditions``: what
    they were measured under (:func:`hnnbook.studies.compute_cost`: CPU, cores, load, date,
    commit), None for a measurement made now, on this machine."""
    names = list(res["names"])
    single, batched = res["single_s"] * 1e6, res["batched_s"] * 1e6
    rows = []
    for i, n in enumerate(names):
        m, s = single[i].mean(), single[i].std()
        pu = res["paper_us"][i]
        rows.append((n, str(res["evals"][i]), f"{m:,.0f} ± {s:,.0f}", f"{m * rollout_steps / 1e3:,.0f}",
                     f"{batched[i].mean():,.0f}", "—" if np.isnan(pu) else f"{pu:,.0f}",
                     "—" if np.isnan(pu) else f"{pu * rollout_steps / 1e3:,.0f}"))
    if conditions is None:
        cpu = platform.processor() or platform.machine()
        where = f"this machine, now ({cpu}): shown, never judged"
    else:
        c = conditions
        cpu = c["cpu"]
        where = (f"the committed timings: {cpu}, {c['cores']} cores, load {c['load_before']:.2f} before and "
                 f"{c['load_after']:.2f} after, {c['date']}, commit {c['commit']} (`{c['command']}`)")
    table = Table(("path", "field evals / step", "µs / step (ours)", "T = 100 rollout, ms (ours)",
                   f"µs / step, batch {int(res['batch'][0])} (ours)", "µs / step (paper)", "rollout ms (paper)"),
                  tuple(rows), f"Per-step cost, one CPU thread, float64, {len(single[0]):,} timed steps: {where}; the "
                               "paper's machine differs")
    mean = {k: single[i].mean() for i, k in enumerate(res["keys"])}
    analytic = mean["analytic_rk4"]
    a_rk, h_rk, h_vv = mean["mlp_rk4"], mean["hnn_autograd_rk4"], mean["hnn_autograd_verlet"]
    fast_rk, fast_vv = mean["hnn_fast_rk4"], mean["hnn_fast_verlet"]
    P = paper.COMPUTE_US
    p_learned = min(P[k] for k in ("mlp_rk4", "hnn_autograd_rk4", "hnn_autograd_verlet"))
    ts = {k: single[i] for i, k in enumerate(res["keys"])}

    def ratio(num, den):  # ratio of mean µs per step, interval over blocks of calls
        return boot(lambda a, b: a.mean() / b.mean(), _blocks(num), _blocks(den))

    fastest = min(("mlp_rk4", "hnn_autograd_rk4", "hnn_autograd_verlet"), key=lambda k: mean[k])
    claims = Claims((
        Claim("RK4 with the analytic field is the fastest path", "cheapest of the paper's learned paths over analytic RK4, "
              "µs per step", p_learned / P["analytic_rk4"], ratio(ts[fastest], ts["analytic_rk4"]), null=1.0,
              kind="ratio"),
        Claim("the HNN + autograd path costs more than the MLP path under RK4",
              "HNN + autograd + RK4 over MLP + RK4, µs per step", P["hnn_autograd_rk4"] / P["mlp_rk4"],
              ratio(ts["hnn_autograd_rk4"], ts["mlp_rk4"]), null=1.0, kind="ratio"),
        Claim("Verlet is cheaper than RK4 for the HNN (three field calls per step instead of four)",
              "HNN + autograd: Verlet over RK4, µs per step", P["hnn_autograd_verlet"] / P["hnn_autograd_rk4"],
              ratio(ts["hnn_autograd_verlet"], ts["hnn_autograd_rk4"]), null=1.0, kind="ratio",
              note="3 against 4 field calls a step: the direction follows from the method"),
        Claim(f"one RK4 step with the analytic field costs {P['analytic_rk4']:g} µs", "µs per step, analytic RK4", P["analytic_rk4"], None,
              note=f"not comparable: ours is {analytic:,.0f} µs on {cpu}, another machine than the paper's"),
    ), sanity=(
        Sanity("(ours) the closed-form NumPy J∇Ĥ is several times faster than autograd at inference",
               f"closed-form + RK4 at least {CLOSED_FORM}× faster than autograd + RK4, and the same for Verlet",
               f"{times(h_rk / fast_rk)} and {times(h_vv / fast_vv)} faster", bool(CLOSED_FORM * fast_rk < h_rk and CLOSED_FORM * fast_vv < h_vv)),
        Sanity(f"(ours) compiled with the field, an RK4 step of either learned model is ≥ {COMPILED}× cheaper than the "
               "plain path", f"MLP: compiled vs forward + RK4, HNN: compiled vs autograd + RK4, both ≥ {COMPILED}× "
               "faster per step",
               f"MLP {times(a_rk / mean['mlp_compiled_rk4'])}, HNN {times(h_rk / mean['hnn_compiled_rk4'])} faster",
               bool(a_rk >= COMPILED * mean["mlp_compiled_rk4"] and h_rk >= COMPILED * mean["hnn_compiled_rk4"])),
    ))
    return Report(SLUG, tables={"cost": table}, claims=claims)


def _blocks(seconds: np.ndarray, n: int = 20) -> np.ndarray:
    """Mean µs per step in ``n`` consecutive blocks of timed calls (what an interval resamples)."""
    return np.array([b.mean() for b in np.array_split(seconds, n)])
