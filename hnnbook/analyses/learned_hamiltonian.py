"""Chapter 04: the learned Ĥ against the true H on the 200 x 200 grid (paper §4.4)."""

from __future__ import annotations

from hnnbook import paper
from hnnbook.analyses.tables import boot, mean_est, per_seed
from hnnbook.book import Claim, Claims, Report, Table, pm, sci
from hnnbook.metrics import mean_std
from hnnbook.numbers import paper_e

SLUG = "learned_hamiltonian"


def report(res) -> Report:
    """``res``: the pendulum result."""
    rng = float(res["h_range"])
    gnorm = float(res["grad_norm_mean"])
    rm, li, ge = (mean_std(res[k]) for k in ("h_rmse", "h_linf", "grad_err_mean"))
    p = paper.LEARNED_H
    rows = (("RMSE of mean-centred Ĥ", pm(*rm), f"{rm[0] / rng:.3%}", sci(p["rmse"][0]), f"{p['rmse'][1]:.2%}"),
            ("L∞ of mean-centred Ĥ", pm(*li), f"{li[0] / rng:.3%}", sci(p["linf"][0]), f"{p['linf'][1]:.2%}"),
            ("mean ‖∇Ĥ − ∇H‖", pm(*ge), f"{ge[0] / gnorm:.3%}", sci(p["grad_err"][0]), f"{p['grad_err'][1]:.2%}"))
    table = Table(("metric", "ours (mean ± std)", "ours, share", "paper", "paper, share"), rows,
                  f"Learned vs true Hamiltonian on a {len(res['grid'])}² grid over [−1, 1]² "
                  "(share: of the range of H, or of the mean ‖∇H‖)")
    drift_s = per_seed(res.rollout("hnn").drift)[:, -1]
    drift_b = float(drift_s.mean())
    p_drift = paper.DRIFT["hnn"][-1][0]
    conv = "Ĥ and H are compared mean-centred (Ĥ is defined up to a constant)"
    claims = Claims((
        Claim(f"Ĥ matches H to RMSE {paper_e(p['rmse'][0], 2)} ({p['rmse'][1]:.2%} of the range)", "mean RMSE of Ĥ on the grid", p["rmse"][0],
              mean_est(res["h_rmse"]), note=conv),
        Claim(f"the L∞ error of Ĥ is {paper_e(p['linf'][0], 2)} ({p['linf'][1]:.2%} of the range)", "mean L∞ error of Ĥ on the grid", p["linf"][0],
              mean_est(res["h_linf"]), note=conv),
        Claim(f"the gradient error is {paper_e(p['grad_err'][0], 2)} on average ({p['grad_err'][1]:.2%} of ‖∇H‖)", "mean ‖∇Ĥ − ∇H‖ on the grid",
              p["grad_err"][0], mean_est(res["grad_err_mean"])),
        Claim("the learned-H error is on the same order of magnitude as the saturated HNN drift",
              "L∞ error of Ĥ over the HNN's mean drift at the last horizon", p["linf"][0] / p_drift,
              boot(lambda a, b: a.mean() / b.mean(), res["h_linf"], drift_s), kind="ratio"),
    ))
    values = {"rmse": rm[0], "linf": li[0], "grad_err": ge[0], "drift": drift_b, "linf_factor": li[0] / p["linf"][0],
              "grad_err_factor": ge[0] / p["grad_err"][0], "linf_over_drift": li[0] / drift_b}
    return Report(SLUG, tables={"grid": table}, claims=claims, values=values)
