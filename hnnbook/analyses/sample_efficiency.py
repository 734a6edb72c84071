"""Chapter 06: test derivative MSE vs training budget (paper §4.6, Table 5) and the crossover."""

from __future__ import annotations

from hnnbook import paper
from hnnbook.analyses.tables import kind_index, ratio_est
from hnnbook.book import Claim, Claims, Report, Table, pm, reported, times
from hnnbook.metrics import mean_std

SLUG = "sample_efficiency"


def report(res) -> Report:
    """``res``: the sample-efficiency result."""
    cfg = res.config.experiment
    ia, ib = kind_index(cfg, "mlp"), kind_index(cfg, "hnn")
    rows, ratios = [], []
    for k, n in enumerate(res["budgets"]):
        a, b = mean_std(res["test_mse"][k, ia]), mean_std(res["test_mse"][k, ib])
        ratios.append(a[0] / b[0])
        pp = paper.SAMPLE_EFFICIENCY.get(int(n))
        rows.append((str(n), pm(*a), pm(*b), times(a[0] / b[0]),
                     *((reported(*pp[0]), reported(*pp[1]), times(pp[2])) if pp else ("—",) * 3)))
    table = Table(("N_traj", "A (ours)", "B (ours)", "A/B (ours)", "A (paper)", "B (paper)", "A/B (paper)"),
                  tuple(rows), "Test derivative MSE by training budget, mean ± std over seeds")
    budgets = list(map(int, res["budgets"]))
    mlp_better = [n for n, r in zip(budgets, ratios, strict=False) if r < 1]
    crossover = ("the MLP is better at N = " + ", ".join(map(str, mlp_better))) if mlp_better else \
        "the HNN is better at every budget"
    claims = []
    for k, n in enumerate(budgets):
        pp = paper.SAMPLE_EFFICIENCY.get(n)
        est = ratio_est(res["test_mse"][k, ia], res["test_mse"][k, ib])
        if k == 0:
            by = f" ~{1 / pp[2]:.0f}×" if pp else ""
            text = f"a low-data crossover: at N_traj = {n} the MLP is{by} better than the HNN"
        else:
            text = f"above the smallest budget the HNN wins: at N_traj = {n}"
        claims.append(Claim(text, f"ratio of mean test derivative MSE A/B at N_traj = {n}",
                            pp[2] if pp else None, est, null=1.0, kind="ratio"))
    claims = Claims(tuple(claims))
    values = {"ratio_smallest": ratios[0]}
    return Report(SLUG, tables={"sweep": table, "crossover": Table(("finding",), ((crossover,),))}, claims=claims,
                  values=values)
