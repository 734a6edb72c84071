"""Chapter 02: derivative MSE (paper §4.1), short-horizon trajectory MSE (§4.2) and the floor set
by the central-difference targets."""

from __future__ import annotations

import numpy as np

from hnnbook import paper
from hnnbook.analyses.tables import (
    beside,
    design_values,
    draw_mean,
    draw_ratio,
    kind_index,
    mean_est,
    per_seed,
    ratio_est,
)
from hnnbook.book import Claim, Claims, Report, Sanity, Table, pm, reported, sci, times
from hnnbook.metrics import mean_std
from hnnbook.numbers import paper_pm

SLUG = "fit_quality"
#: Spacings at which the chapter measures the error of the central-difference targets (it is O(dt²)).
CD_STEPS = (0.04, 0.02, 0.01, 0.005)


def report(res, cd, draws=None) -> Report:
    """``res``: the pendulum result; ``cd``: :func:`hnnbook.experiments.protocol.cd_floor` at
    several spacings; ``draws``: the data-draw ensemble, where each fit claim is judged a second
    time, every draw's models on its own test split (optional)."""
    cfg = res.config
    ia, ib = kind_index(cfg, "mlp"), kind_index(cfg, "hnn")
    rows = []
    for split, arr in (("best validation", res["val_mse"]), ("test", res["test_mse"])):
        a, b = mean_std(arr[ia]), mean_std(arr[ib])
        key = "val" if split.startswith("best") else "test"
        rows.append((split, pm(*a), pm(*b), times(a[0] / b[0]), reported(*paper.FIT[key]["mlp"]),
                     reported(*paper.FIT[key]["hnn"]),
                     times(paper.FIT[key]["mlp"][0] / paper.FIT[key]["hnn"][0])))
    a, b = mean_std(res["test_mse_true"][ia]), mean_std(res["test_mse_true"][ib])
    rows.append(("test, against the true field", pm(*a), pm(*b), times(a[0] / b[0]), "—", "—", "—"))
    fit_table = Table(("derivative MSE", "A (ours)", "B (ours)", "A/B (ours)", "A (paper)", "B (paper)",
                       "A/B (paper)"), tuple(rows), "Derivative MSE on the central-difference targets, mean ± std")
    hs = [float(h) for h in res["horizons"]]
    i2 = hs.index(2.0) if 2.0 in hs else 0
    ma, mb = mean_std(per_seed(res.rollout("mlp").mse)[:, i2]), mean_std(per_seed(res.rollout("hnn").mse)[:, i2])
    short = Table(("T", "A (ours)", "B (ours)", "A/B (ours)", "A (paper)", "B (paper)", "A/B (paper)"),
                  ((f"{hs[i2]:g}", pm(*ma), pm(*mb), times(ma[0] / mb[0]), reported(*paper.TRAJ_MSE["mlp"][0]),
                    reported(*paper.TRAJ_MSE["hnn"][0]), times(paper.TRAJ_MSE["ratio"][0])),),
                  "Short-horizon trajectory MSE")
    steps, err = cd["steps"], cd["mse"]
    order = float(np.polyfit(np.log(steps), np.log(err), 1)[0])
    cd_table = Table(("Δt", "MSE of CD targets vs true field"),
                     tuple((f"{dt:g}", sci(e)) for dt, e in zip(steps, err, strict=False)),
                     f"The target floor: error of central differences (observed order {order / 2:.2f} in Δt)")
    floor = float(res["cd_target_mse"])
    test_b = float(res["test_mse"][ib].mean())
    test_a = float(res["test_mse"][ia].mean())
    pa, pb = paper.FIT["test"]["mlp"], paper.FIT["test"]["hnn"]
    va, vb = paper.FIT["val"]["mlp"], paper.FIT["val"]["hnn"]
    mse_a, mse_b = per_seed(res.rollout("mlp").mse)[:, i2], per_seed(res.rollout("hnn").mse)[:, i2]
    conv = ("derivative MSE sums the squared error over the 2 components and averages over pairs "
            "(our reading: the paper does not say; averaging would halve every derivative MSE)")
    items = (
        Claim(f"the HNN fits the supervised objective better: {paper.FIT['test_ratio']:g}× lower test derivative MSE "
              "(ratio of means)",
              "ratio of mean test derivative MSE A/B", pa[0] / pb[0], ratio_est(res["test_mse"][ia], res["test_mse"][ib]),
              null=1.0, kind="ratio"),
        Claim(f"Model A's test derivative MSE is {paper_pm(*pa)}", "mean test derivative MSE of the MLP", pa[0],
              mean_est(res["test_mse"][ia]), spread=pa[1], note=conv),
        Claim(f"Model B's test derivative MSE is {paper_pm(*pb)}", "mean test derivative MSE of the HNN", pb[0],
              mean_est(res["test_mse"][ib]), spread=pb[1], note=conv),
        Claim(f"Model A's best validation MSE is {paper_pm(*va)}", "mean best validation MSE of the MLP", va[0],
              mean_est(res["val_mse"][ia]), spread=va[1]),
        Claim(f"Model B's best validation MSE is {paper_pm(*vb)}", "mean best validation MSE of the HNN", vb[0],
              mean_est(res["val_mse"][ib]), spread=vb[1]),
        Claim(f"at T = 2 the HNN's trajectory MSE is lower (ratio {paper.TRAJ_MSE['ratio'][0]:g}×)",
              f"ratio of mean trajectory MSE A/B at T = {hs[i2]:g}",
              paper.TRAJ_MSE["ratio"][0], ratio_est(mse_a, mse_b), null=1.0, kind="ratio"),
    )
    twins = {0: lambda: draw_ratio(draws, "fit_test_mse"), 1: lambda: draw_mean(draws, "fit_test_mse", "mlp"),
             2: lambda: draw_mean(draws, "fit_test_mse", "hnn"), 3: lambda: draw_mean(draws, "val_mse", "mlp"),
             4: lambda: draw_mean(draws, "val_mse", "hnn")}
    claims = Claims(beside(items, draws, twins, where="test"), sanity=(
        Sanity("(ours) both models fit above the floor set by the targets: the CD targets' own error is far "
               "below the models' test MSE", "CD-target MSE < 1/10 of each model's test MSE",
               f"floor {sci(floor)}; A {sci(test_a)}, B {sci(test_b)}", bool(10 * floor < min(test_a, test_b))),
        Sanity("(ours) the central-difference targets are second order in Δt", "observed order in Δt within 0.1 of 2",
               f"{order / 2:.2f}", bool(abs(order / 2 - 2) < 0.1)),
    ))
    values = {"test_ratio": test_a / test_b, "cd_floor": floor, "floor_share_hnn": 100 * floor / test_b,
              "mlp_test": test_a, "hnn_test": test_b, "mlp_test_factor": test_a / pa[0], "hnn_test_factor": test_b / pb[0],
              "mlp_val_factor": float(res["val_mse"][ia].mean()) / va[0],
              "hnn_val_factor": float(res["val_mse"][ib].mean()) / vb[0],
              "short_ratio": float(mse_a.mean() / mse_b.mean())}
    values |= design_values(claims.items, ("test_ratio", "mlp_test", "hnn_test", "mlp_val", "hnn_val"))
    return Report(SLUG, tables={"fit": fit_table, "short": short, "cd": cd_table}, claims=claims, values=values)
