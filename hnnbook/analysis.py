"""Per-chapter analyses: result arrays in, a :class:`~hnnbook.book.Report` out.

Contract: pure functions of an experiment result (no training, no I/O). Each puts the
paper's values (:mod:`hnnbook.paper`) beside ours and turns each claim into an executable
check with its criterion stated. Function names follow the chapters.

Conventions: mean ± sample std (ddof = 1) over seeds of the per-seed mean over the 15 test
trajectories; ratios are ratios of means, as in the paper.
"""

from __future__ import annotations

import numpy as np

from hnnbook import models, paper
from hnnbook import config as C
from hnnbook.book import Claim, Claims, Report, Table, pm, sci, times
from hnnbook.data import generate
from hnnbook.metrics import cv, mean_std, nanmean, ratio_of_means

LABELS = {"mlp": "Model A (MLP)", "hnn": "Model B (HNN)", "hnn_verlet": "HNN + Verlet (diagnostic)",
          "rk4_truth": "RK4 truth"}


def _per_seed(res, name: str) -> np.ndarray:
    """Per-seed mean over the test trajectories that had not diverged: ``(S, N, H) -> (S, H)``
    (NaN only where every trajectory of a seed had; :func:`divergence_table` counts them)."""
    return nanmean(res[name], 1)


def divergence_table(res, labels: dict[str, str], criterion: str) -> Table:
    """Rollouts that diverged (``res["diverged_<k>"]``, a time or inf), per rollout kind ``k``."""
    rows = []
    for k, label in labels.items():
        t = res[f"diverged_{k}"]
        hit = np.isfinite(t)
        rows.append((label, str(t.size), str(int(hit.sum())), f"{np.min(t):g}" if hit.any() else "—"))
    return Table(("rollout", "rollouts", "diverged by the last horizon", "earliest divergence time"), tuple(rows),
                 f"Diverged rollouts ({criterion}), excluded from the means from that time on")


def _hi(res, t: float) -> int:
    return list(res["horizons"]).index(t)


def method(cfg: C.ExperimentConfig) -> Report:
    """Data and model summary (paper §3.1-§3.2, Table 1) with the protocol checks."""
    data = generate(cfg.data)
    counts = {s: data.pairs(s)[0].shape[0] for s in ("train", "val", "test")}
    n_traj = {s: len(data.split[s]) for s in counts}
    h0 = data.system.hamiltonian(data.initial_conditions("train")).numpy()
    rows = tuple((s, str(n_traj[s]), f"{counts[s]:,}", f"{paper.PAIRS[s]:,}") for s in counts)
    data_table = Table(("split", "trajectories", "pairs (ours)", "pairs (paper)"), rows,
                       "Central-difference pairs per split")
    built = {m.kind: models.build(m, data.system.dim) for m in cfg.models}
    n_par = {k: models.count_parameters(m) for k, m in built.items()}
    t = cfg.train
    proto = (
        ("Input", "(q, p)", "(q, p)"),
        ("Learned quantity", "vector field", "scalar Hamiltonian Ĥ"),
        ("Vector field", "direct prediction", "J∇Ĥ (closed-form input gradient)"),
        ("Loss target", "central differences", "central differences"),
        ("Architecture", " → ".join(map(str, models.widths(built["mlp"].net))) + ", tanh",
         " → ".join(map(str, models.widths(built["hnn"].net))) + ", tanh"),
        ("Trainable parameters (ours)", f"{n_par['mlp']:,}", f"{n_par['hnn']:,}"),
        ("Trainable parameters (paper)", f"{paper.PARAMETERS['mlp']:,}", f"{paper.PARAMETERS['hnn']:,}"),
        ("Optimiser", f"Adam, η = {t.lr:g}", f"Adam, η = {t.lr:g}"),
        ("Batch / epochs", f"{t.batch_size} / {t.epochs}", f"{t.batch_size} / {t.epochs}"),
        ("Seeds", ", ".join(map(str, cfg.seeds)), ", ".join(map(str, cfg.seeds))),
        ("Inference integrator (main)", f"RK4, Δt = {cfg.data.dt:g}", f"RK4, Δt = {cfg.data.dt:g}"),
        ("Diagnostic integrator", "—", "velocity Verlet"),
    )
    model_table = Table(("Aspect", "Model A (standard NN)", "Model B (HNN)"), proto, "Controlled comparison")
    claims = Claims((
        Claim("70/15/15 split by trajectory gives 69,930 / 14,985 / 14,985 pairs",
              "pair counts equal", "69,930 / 14,985 / 14,985",
              " / ".join(f"{counts[s]:,}" for s in counts), all(counts[s] == paper.PAIRS[s] for s in counts)),
        Claim("Model A has 8,642 and Model B 8,577 trainable parameters", "counts equal",
              "8,642 / 8,577", f"{n_par['mlp']:,} / {n_par['hnn']:,}",
              n_par == paper.PARAMETERS),
        Claim("all initial conditions are librational (H0 < 2)", "max H0 < 2", "H0 < 2",
              f"max H0 = {h0.max():.3f}", bool(h0.max() < 2)),
    ))
    return Report(tables={"data": data_table, "models": model_table}, claims=claims,
                  values={"method.n_train_pairs": counts["train"], "method.max_h0": float(h0.max())})


def long_horizon(res) -> Report:
    """Trajectory-MSE and energy-drift tables and the bounded-vs-growing checks (paper §4.3)."""
    hs = list(res["horizons"])
    mse = {k: _per_seed(res, f"mse_{k}") for k in ("mlp", "hnn")}
    drift = {k: _per_seed(res, f"drift_{k}") for k in ("mlp", "hnn", "hnn_verlet")}
    truth = res["ref_drift"].mean(axis=0)
    p_idx = {h: i for i, h in enumerate(paper.HORIZONS)}

    def paper_pm(key, table, h):
        return pm(*table[key][p_idx[h]]) if h in p_idx else "—"

    rows = []
    for i, h in enumerate(hs):
        ma, mb = mean_std(mse["mlp"][:, i]), mean_std(mse["hnn"][:, i])
        rows.append((f"{h:g}", pm(*ma), pm(*mb), times(ma[0] / mb[0]),
                     paper_pm("mlp", paper.TRAJ_MSE, h), paper_pm("hnn", paper.TRAJ_MSE, h),
                     times(paper.TRAJ_MSE["ratio"][p_idx[h]]) if h in p_idx else "—"))
    mse_table = Table(("T", "A (ours)", "B (ours)", "A/B (ours)", "A (paper)", "B (paper)", "A/B (paper)"),
                      tuple(rows), "Trajectory MSE, mean ± std over seeds (both models rolled out by RK4)")
    rows = []
    for i, h in enumerate(hs):
        da, db = (mean_std(drift[k][:, i]) for k in ("mlp", "hnn"))
        j = p_idx.get(h)
        rows.append((f"{h:g}", sci(truth[i]), sci(paper.DRIFT["rk4_truth"][j]) if j is not None else "—",
                     pm(*da), paper_pm("mlp", paper.DRIFT, h), pm(*db), paper_pm("hnn", paper.DRIFT, h),
                     times(da[0] / db[0]),
                     times(paper.DRIFT["mlp"][j][0] / paper.DRIFT["hnn"][j][0]) if j is not None else "—"))
    drift_table = Table(("T", "RK4 truth (ours)", "RK4 truth (paper)", "A (ours)", "A (paper)", "B (ours)",
                         "B (paper)", "A/B (ours)", "A/B (paper)"), tuple(rows),
                        "Maximum energy drift max_{t≤T} |H(t) − H(0)| under the true H, mean ± std over seeds")
    rows = []
    for i, h in enumerate(hs):
        j = p_idx.get(h)
        rows.append((f"{h:g}", sci(drift["hnn_verlet"][0, i]),
                     sci(paper.DRIFT["hnn_verlet_seed42"][j]) if j is not None else "—",
                     pm(*mean_std(drift["hnn_verlet"][:, i]))))
    verlet_table = Table(("T", "B + Verlet, seed 42 (ours)", "B + Verlet, seed 42 (paper)", "B + Verlet, all seeds (ours)"),
                         tuple(rows), "The HNN + Verlet column of the drift table (the §5 diagnostic)")
    # the paper's T = 5 and T = 100; the last horizon and the first stand in for a shorter profile
    t_short = 5.0 if 5.0 in hs and hs[-1] > 5.0 else hs[0]
    i5, i100 = _hi(res, t_short), _hi(res, hs[-1])
    ma5, ma100 = drift["mlp"][:, i5].mean(), drift["mlp"][:, i100].mean()
    mb5, mb100 = drift["hnn"][:, i5].mean(), drift["hnn"][:, i100].mean()
    r_drift = ratio_of_means(drift["mlp"][:, i100], drift["hnn"][:, i100])
    r_mse = ratio_of_means(mse["mlp"][:, i100], mse["hnn"][:, i100])
    cv_a, cv_b = cv(drift["mlp"][:, i100]), cv(drift["hnn"][:, i100])
    claims = Claims((
        Claim("the HNN's energy drift is bounded: it saturates by T = 5 and stays there through T = 100",
              "mean HNN drift at T = 100 within 2× of its T = 5 value", "2.16e-4 at both",
              f"{sci(mb5)} → {sci(mb100)} ({times(mb100 / mb5)})", bool(mb100 <= 2 * mb5)),
        Claim("the MLP's energy drift grows with the horizon",
              "mean MLP drift at T = 100 at least 5× its T = 5 value", "5.61e-4 → 9.08e-3 (16×)",
              f"{sci(ma5)} → {sci(ma100)} ({times(ma100 / ma5)})", bool(ma100 >= 5 * ma5)),
        Claim("under matched RK4 the HNN reduces mean energy drift at T = 100 by 42×",
              "ratio of mean drifts A/B at T = 100 ≥ 10×", times(paper.DRIFT["ratio_100"]), times(r_drift),
              bool(r_drift >= 10)),
        Claim("the HNN reduces mean trajectory MSE at T = 100 by 15.8×",
              "ratio of mean trajectory MSE A/B at T = 100 ≥ 10×", times(paper.TRAJ_MSE["ratio"][-1]),
              times(r_mse), bool(r_mse >= 10)),
        Claim("the HNN's drift is tighter across seeds (σ/μ 42% vs 85% at T = 100)",
              "σ/μ of the HNN's drift at T = 100 below the MLP's", "42% vs 85%",
              f"{cv_b:.0%} vs {cv_a:.0%}", bool(cv_b < cv_a)),
        Claim("the RK4 reference conserves energy at the double-precision floor (~1e-11 over T = 100)",
              "RK4-truth drift at T = 100 below 1e-10", sci(paper.DRIFT["rk4_truth"][-1]), sci(truth[i100]),
              bool(truth[i100] < 1e-10)),
    ))
    values = {"long_horizon.drift_ratio_100": float(r_drift), "long_horizon.mse_ratio_100": float(r_mse),
              "long_horizon.hnn_drift_100": float(mb100), "long_horizon.mlp_drift_100": float(ma100),
              "long_horizon.cv_mlp_100": float(cv_a * 100), "long_horizon.cv_hnn_100": float(cv_b * 100),
              "long_horizon.n_hold": claims.n_hold, "long_horizon.n_claims": len(claims.items)}
    div = divergence_table(res, {k: LABELS[k] for k in ("mlp", "hnn", "hnn_verlet")}, "a non-finite state or |x| > 10³")
    return Report(tables={"mse": mse_table, "drift": drift_table, "verlet": verlet_table, "diverged": div},
                  claims=claims, values=values)


def fit_quality(res, *, cd_steps: tuple[float, ...] = (0.04, 0.02, 0.01, 0.005)) -> Report:
    """Derivative MSE (paper §4.1), short-horizon MSE (§4.2) and the central-difference floor.

    Args:
        res: the pendulum result.
        cd_steps: sample spacings at which the error of the central-difference targets is
            measured against the true field (it is O(dt²)).
    """
    cfg = res.config
    kinds = [m.kind for m in cfg.models]
    rows = []
    for split, arr in (("best validation", res["val_mse"]), ("test", res["test_mse"])):
        a, b = mean_std(arr[kinds.index("mlp")]), mean_std(arr[kinds.index("hnn")])
        key = "val" if split.startswith("best") else "test"
        rows.append((split, pm(*a), pm(*b), times(a[0] / b[0]), pm(*paper.FIT[key]["mlp"]),
                     pm(*paper.FIT[key]["hnn"]),
                     times(paper.FIT[key]["mlp"][0] / paper.FIT[key]["hnn"][0])))
    a, b = mean_std(res["test_mse_true"][kinds.index("mlp")]), mean_std(res["test_mse_true"][kinds.index("hnn")])
    rows.append(("test, against the true field", pm(*a), pm(*b), times(a[0] / b[0]), "—", "—", "—"))
    fit_table = Table(("derivative MSE", "A (ours)", "B (ours)", "A/B (ours)", "A (paper)", "B (paper)",
                       "A/B (paper)"), tuple(rows), "Derivative MSE on the central-difference targets, mean ± std")
    i2 = _hi(res, 2.0) if 2.0 in list(res["horizons"]) else 0
    ma, mb = mean_std(_per_seed(res, "mse_mlp")[:, i2]), mean_std(_per_seed(res, "mse_hnn")[:, i2])
    short = Table(("T", "A (ours)", "B (ours)", "A/B (ours)", "A (paper)", "B (paper)", "A/B (paper)"),
                  ((f"{res['horizons'][i2]:g}", pm(*ma), pm(*mb), times(ma[0] / mb[0]), pm(*paper.TRAJ_MSE["mlp"][0]),
                    pm(*paper.TRAJ_MSE["hnn"][0]), times(paper.TRAJ_MSE["ratio"][0])),),
                  "Short-horizon trajectory MSE")
    cd = cd_floor(cfg.data, cd_steps)
    order = float(np.polyfit(np.log(cd_steps), np.log(cd), 1)[0])
    cd_table = Table(("Δt", "MSE of CD targets vs true field"),
                     tuple((f"{dt:g}", sci(e)) for dt, e in zip(cd_steps, cd)),
                     f"The target floor: error of central differences (observed order {order / 2:.2f} in Δt)")
    floor = float(res["cd_target_mse"])
    test_b = float(res["test_mse"][kinds.index("hnn")].mean())
    test_a = float(res["test_mse"][kinds.index("mlp")].mean())
    claims = Claims((
        Claim("the HNN fits the supervised objective better: 1.8× lower test derivative MSE (ratio of means)",
              "ratio of mean test MSE A/B > 1", times(paper.FIT["test_ratio"]), times(test_a / test_b),
              bool(test_a > test_b)),
        Claim("at T = 2 the HNN's trajectory MSE is lower (ratio 2.2×)", "ratio of means A/B at T = 2 > 1",
              times(paper.TRAJ_MSE["ratio"][0]), times(ma[0] / mb[0]), bool(ma[0] > mb[0])),
        Claim("(ours) both models fit above the floor set by the targets: the CD targets' own error is far "
              "below the models' test MSE", "CD-target MSE < 1/10 of each model's test MSE", "not reported",
              f"floor {sci(floor)}; A {sci(test_a)}, B {sci(test_b)}", bool(10 * floor < min(test_a, test_b))),
        Claim("(ours) the central-difference targets are second order in Δt", "observed order in Δt within 0.1 of 2",
              "O(Δt²) by construction", f"{order / 2:.2f}", bool(abs(order / 2 - 2) < 0.1)),
    ))
    values = {"fit_quality.test_ratio": test_a / test_b, "fit_quality.cd_floor": floor,
              "fit_quality.floor_share_hnn": 100 * floor / test_b}
    return Report(tables={"fit": fit_table, "short": short, "cd": cd_table}, claims=claims, values=values)


def cd_floor(data_cfg: C.DataConfig, steps) -> np.ndarray:
    """Mean squared error of central-difference targets against the true field on the test
    split, for reference trajectories sampled at each step in ``steps`` (same ICs)."""
    import dataclasses

    out = []
    for dt in steps:
        d = generate(dataclasses.replace(data_cfg, dt=dt))
        x, y = d.pairs("test")
        r = (y - d.system.vector_field(x)).numpy()
        out.append(float((r ** 2).sum(1).mean()))
    return np.array(out)


def learned_hamiltonian(res) -> Report:
    """Ĥ against H on the 200 x 200 grid (paper §4.4)."""
    rng = float(res["h_range"])
    gnorm = float(res["grad_norm_mean"])
    rm, li, ge = (mean_std(res[k]) for k in ("h_rmse", "h_linf", "grad_err_mean"))
    rows = (("RMSE of mean-centred Ĥ", pm(*rm), f"{rm[0] / rng:.3%}", sci(7.3e-5), "0.01%"),
            ("L∞ of mean-centred Ĥ", pm(*li), f"{li[0] / rng:.3%}", sci(2.0e-4), "0.02%"),
            ("mean ‖∇Ĥ − ∇H‖", pm(*ge), f"{ge[0] / gnorm:.3%}", sci(3.0e-4), "0.04%"))
    table = Table(("metric", "ours (mean ± std)", "ours, share", "paper", "paper, share"), rows,
                  f"Learned vs true Hamiltonian on a {len(res['grid'])}² grid over [−1, 1]² "
                  "(share: of the range of H, or of the mean ‖∇H‖)")
    i100 = len(res["horizons"]) - 1
    drift_b = float(_per_seed(res, "drift_hnn")[:, i100].mean())
    claims = Claims((
        Claim("Ĥ matches H to RMSE 7.3e-5 (0.01% of the range)", "our mean RMSE within 10× of 7.3e-5",
              sci(7.3e-5), sci(rm[0]), bool(rm[0] <= 10 * 7.3e-5)),
        Claim("the gradient error is 3.0e-4 on average (0.04% of ‖∇H‖)", "our mean gradient error within 10× of 3.0e-4",
              sci(3.0e-4), sci(ge[0]), bool(ge[0] <= 10 * 3.0e-4)),
        Claim("the learned-H error is on the same order of magnitude as the saturated HNN drift",
              "L∞ error and mean drift at the last horizon within 10× of each other",
              "2.0e-4 vs 2.16e-4", f"{sci(li[0])} vs {sci(drift_b)}", bool(0.1 <= li[0] / drift_b <= 10)),
    ))
    values = {"learned_hamiltonian.rmse": rm[0], "learned_hamiltonian.linf": li[0],
              "learned_hamiltonian.grad_err": ge[0], "learned_hamiltonian.drift": drift_b}
    return Report(tables={"grid": table}, claims=claims, values=values)


def terciles(h0: np.ndarray) -> list[np.ndarray]:
    """Indices of the low, medium and high thirds of ``h0`` (sizes differ by at most one)."""
    return [np.sort(a) for a in np.array_split(np.argsort(h0, kind="stable"), 3)]


def energy_stratified(res, horizon: float = 10.0) -> Report:
    """Test trajectories bucketed by H0 into terciles, metrics at ``horizon`` (paper §4.5, Table 4)."""
    hs = list(res["horizons"])
    i = hs.index(horizon) if horizon in hs else len(hs) - 1
    h0 = res["h0"]
    buckets = terciles(h0)
    p_rows = {"Low": ("[0.041, 0.148]", "0.090", (1.24e-6, 1.16e-6), (4.56e-6, 2.65e-6), (4.16e-4, 2.23e-4),
                      (1.26e-4, 0.41e-4)),
              "Medium": ("[0.169, 0.266]", "0.218", (2.08e-6, 1.73e-6), (1.38e-6, 1.06e-6), (7.58e-4, 5.60e-4),
                         (2.11e-4, 0.89e-4)),
              "High": ("[0.340, 0.846]", "0.567", (5.07e-6, 5.38e-6), (9.29e-7, 7.19e-7), (1.78e-3, 1.35e-3),
                       (3.12e-4, 1.48e-4))}
    rows, ours, paper_rows = [], {}, []
    for name, b in zip(("Low", "Medium", "High"), buckets):
        stats = {(m, k): mean_std(nanmean(res[f"{m}_{k}"][:, b, i], 1)) for k in ("mlp", "hnn")
                 for m in ("mse", "drift")}
        ours[name] = stats
        rows.append((name, f"[{h0[b].min():.3f}, {h0[b].max():.3f}]", f"{h0[b].mean():.3f}",
                     pm(*stats["mse", "mlp"]), pm(*stats["mse", "hnn"]), pm(*stats["drift", "mlp"]),
                     pm(*stats["drift", "hnn"])))
        p = p_rows[name]
        paper_rows.append((name, p[0], p[1], pm(*p[2]), pm(*p[3]), pm(*p[4]), pm(*p[5])))
    heads = ("bucket", "H0 range", "mean H0", "A traj. MSE", "B traj. MSE", "A drift", "B drift")
    t_ours = Table(heads, tuple(rows), f"Ours: energy-stratified test analysis at T = {hs[i]:g}, mean ± std over seeds")
    t_paper = Table(tuple(f"{h} (paper)" if i else h for i, h in enumerate(heads)), tuple(paper_rows),
                    "Paper, Table 4 (T = 10)")
    ga = ours["High"]["drift", "mlp"][0] / ours["Low"]["drift", "mlp"][0]
    gb = ours["High"]["drift", "hnn"][0] / ours["Low"]["drift", "hnn"][0]
    max_b = max(ours[n]["drift", "hnn"][0] for n in ours)
    adv_low = ours["Low"]["drift", "mlp"][0] / ours["Low"]["drift", "hnn"][0]
    adv_high = ours["High"]["drift", "mlp"][0] / ours["High"]["drift", "hnn"][0]
    claims = Claims((
        Claim("the MLP's mean drift grows ~4.3× from the low- to the high-energy tercile",
              "growth factor A (high/low) ≥ 2", "4.3×", times(ga), bool(ga >= 2)),
        Claim("the HNN's drift grows less (2.5×) than the MLP's", "growth factor B < growth factor A",
              "2.5× vs 4.3×", f"{times(gb)} vs {times(ga)}", bool(gb < ga)),
        Claim("the HNN's bucket-mean drift never exceeds 3.2e-4", "max bucket-mean B drift ≤ 3.2e-4",
              "3.12e-4", sci(max_b), bool(max_b <= 3.2e-4)),
        Claim("the architectural advantage widens with orbital energy", "drift ratio A/B higher in the high than the low bucket",
              "3.3× → 5.7×", f"{times(adv_low)} → {times(adv_high)}", bool(adv_high > adv_low)),
    ))
    values = {"energy_stratified.growth_mlp": ga, "energy_stratified.growth_hnn": gb}
    return Report(tables={"ours": t_ours, "paper": t_paper}, claims=claims, values=values)


def sample_efficiency(res) -> Report:
    """Test derivative MSE vs training budget (paper §4.6, Table 5) and the crossover."""
    cfg = res.config
    kinds = [m.kind for m in cfg.experiment.models]
    ia, ib = kinds.index("mlp"), kinds.index("hnn")
    p = {8: ((3.31e-5, 0.38e-5), (6.59e-5, 1.72e-5), 0.50), 16: ((1.04e-5, 0.09e-5), (3.46e-6, 1.45e-6), 3.0),
         32: ((2.05e-6, 0.53e-6), (3.89e-7, 1.20e-7), 5.3), 64: ((2.53e-7, 0.73e-7), (9.25e-8, 3.99e-8), 2.7)}
    rows, ratios = [], []
    for k, n in enumerate(res["budgets"]):
        a, b = mean_std(res["test_mse"][k, ia]), mean_std(res["test_mse"][k, ib])
        ratios.append(a[0] / b[0])
        pp = p.get(int(n))
        rows.append((str(n), pm(*a), pm(*b), times(a[0] / b[0]),
                     *((pm(*pp[0]), pm(*pp[1]), times(pp[2])) if pp else ("—",) * 3)))
    table = Table(("N_traj", "A (ours)", "B (ours)", "A/B (ours)", "A (paper)", "B (paper)", "A/B (paper)"),
                  tuple(rows), "Test derivative MSE by training budget, mean ± std over seeds")
    budgets = list(map(int, res["budgets"]))
    mlp_better = [n for n, r in zip(budgets, ratios) if r < 1]
    crossover = ("the MLP is better at N = " + ", ".join(map(str, mlp_better))) if mlp_better else \
        "the HNN is better at every budget"
    claims = Claims((
        Claim("a low-data crossover: at N_traj = 8 the MLP is ~2× better than the HNN",
              "ratio A/B at the smallest budget < 1", "0.50×", times(ratios[0]), bool(ratios[0] < 1)),
        Claim("above that budget the HNN wins consistently", "ratio A/B > 1 at every larger budget",
              "3.0×, 5.3×, 2.7×", ", ".join(times(r) for r in ratios[1:]), bool(all(r > 1 for r in ratios[1:]))),
    ))
    values = {"sample_efficiency.ratio_smallest": ratios[0]}
    return Report(tables={"sweep": table, "crossover": Table(("finding",), ((crossover,),))}, claims=claims,
                  values=values)


def verlet_diagnostic(res) -> Report:
    """HNN + velocity Verlet vs HNN + RK4, and why Verlet cannot be symplectic here (paper §5)."""
    hs = list(res["horizons"])
    rk, vv = _per_seed(res, "drift_hnn"), _per_seed(res, "drift_hnn_verlet")
    rows = []
    for i, h in enumerate(hs):
        j = paper.HORIZONS.index(h) if h in paper.HORIZONS else None
        rows.append((f"{h:g}", sci(rk[0, i]), sci(vv[0, i]), times(vv[0, i] / rk[0, i]), pm(*mean_std(rk[:, i])),
                     pm(*mean_std(vv[:, i])), times(vv[:, i].mean() / rk[:, i].mean()),
                     sci(paper.DRIFT["hnn_verlet_seed42"][j]) if j is not None else "—"))
    drift = Table(("T", "B+RK4 s42", "B+Verlet s42", "Verlet/RK4 s42", "B+RK4 5 seeds", "B+Verlet 5 seeds",
                   "Verlet/RK4 5 seeds", "B+Verlet s42 (paper)"), tuple(rows),
                  "Energy drift of the trained HNN under RK4 and under velocity Verlet (diagnostic)")
    mixed, mmax = mean_std(res["mixed_abs_mean"]), mean_std(res["mixed_abs_max"])
    hqq, hpp = mean_std(res["hqq_abs_mean"]), mean_std(res["hpp_abs_mean"])
    sep = Table(("quantity on the grid", "true H", "learned Ĥ (mean ± std over seeds)"),
                (("mean |∂²H/∂q∂p|", "0 (exactly)", pm(*mixed)), ("max |∂²H/∂q∂p|", "0 (exactly)", pm(*mmax)),
                 ("mean |∂²H/∂q²|", f"{np.mean(np.abs(np.cos(res['grid']))):.3f}", pm(*hqq)),
                 ("mean |∂²H/∂p²|", "1", pm(*hpp))),
                "Non-separability of the learned Ĥ: its mixed second derivative")
    i = len(hs) - 1
    r42 = vv[0, i] / rk[0, i]
    claims = Claims((
        Claim("HNN + Verlet does not improve on HNN + RK4 at long horizon (seed 42: 7.71e-4 vs 2.89e-4, 2.7×)",
              "seed-42 Verlet drift at the last horizon ≥ RK4 drift", "2.7×", times(r42), bool(r42 >= 1)),
        Claim("(ours, 5 seeds) the same holds on average", "mean Verlet drift ≥ mean RK4 drift at the last horizon",
              "seed 42 only", times(vv[:, i].mean() / rk[:, i].mean()), bool(vv[:, i].mean() >= rk[:, i].mean())),
        Claim("the learned Ĥ is not separable, so Verlet's symplecticity guarantee does not apply",
              "mean |∂²Ĥ/∂q∂p| > 1e-6 (it is exactly 0 for H = T(p) + V(q))", "argued, not measured",
              sci(mixed[0]), bool(mixed[0] > 1e-6)),
    ))
    values = {"verlet.ratio_s42": r42, "verlet.mixed_mean": mixed[0], "verlet.mixed_share": mixed[0] / hpp[0] * 100}
    return Report(tables={"drift": drift, "separability": sep}, claims=claims, values=values)


def compute_cost(res, *, rollout_steps: int = 10_000) -> Report:
    """Per-step and per-rollout cost of the inference paths, paper beside ours (paper §4.7)."""
    import platform

    names = list(res["names"])
    single, batched = res["single_s"] * 1e6, res["batched_s"] * 1e6
    rows = []
    for i, n in enumerate(names):
        m, s = single[i].mean(), single[i].std()
        pu = res["paper_us"][i]
        rows.append((n, str(res["evals"][i]), f"{m:,.0f} ± {s:,.0f}", f"{m * rollout_steps / 1e3:,.0f}",
                     f"{batched[i].mean():,.0f}", "—" if np.isnan(pu) else f"{pu:,.0f}",
                     "—" if np.isnan(pu) else f"{pu * rollout_steps / 1e3:,.0f}"))
    cpu = platform.processor() or platform.machine()
    table = Table(("path", "field evals / step", "µs / step (ours)", f"T = 100 rollout, ms (ours)",
                   f"µs / step, batch {int(res['batch'][0])} (ours)", "µs / step (paper)", "rollout ms (paper)"),
                  tuple(rows), f"Per-step cost, one CPU thread, float64, on {cpu}; the paper's machine differs")
    mean = {k: single[i].mean() for i, k in enumerate(res["keys"])}
    analytic = mean["analytic_rk4"]
    learned = [mean[k] for k in ("mlp_rk4", "hnn_autograd_rk4", "hnn_autograd_verlet")]  # the paper's paths
    a_rk, h_rk, h_vv = mean["mlp_rk4"], mean["hnn_autograd_rk4"], mean["hnn_autograd_verlet"]
    fast_rk, fast_vv = mean["hnn_fast_rk4"], mean["hnn_fast_verlet"]
    claims = Claims((
        Claim("RK4 with the analytic field is the fastest path", "each of the paper's learned paths ≥ 2× slower per step",
              "≥ 9×", f"≥ {times(min(learned) / analytic)}", bool(min(learned) >= 2 * analytic)),
        Claim("the HNN + autograd path costs more than the MLP path under RK4", "HNN + autograd + RK4 > MLP + RK4",
              "2.7×", times(h_rk / a_rk), bool(h_rk > a_rk)),
        Claim("Verlet is cheaper than RK4 for the HNN (three field calls per step instead of four)",
              "HNN + autograd + Verlet < HNN + autograd + RK4", "0.62×", times(h_vv / h_rk), bool(h_vv < h_rk)),
        Claim("(ours) the closed-form NumPy J∇Ĥ is several times faster than autograd at inference",
              "closed-form + RK4 at least 2× faster than autograd + RK4, and the same for Verlet", "—",
              f"{times(h_rk / fast_rk)} and {times(h_vv / fast_vv)} faster",
              bool(2 * fast_rk < h_rk and 2 * fast_vv < h_vv)),
        Claim("(ours) compiled with the field, an RK4 step of either learned model is ≥ 5× cheaper than the plain path",
              "MLP: compiled vs forward + RK4, HNN: compiled vs autograd + RK4, both ≥ 5× faster per step", "—",
              f"MLP {times(a_rk / mean['mlp_compiled_rk4'])}, HNN {times(h_rk / mean['hnn_compiled_rk4'])} faster",
              bool(a_rk >= 5 * mean["mlp_compiled_rk4"] and h_rk >= 5 * mean["hnn_compiled_rk4"])),
    ))
    # timings vary run to run: only the claims with a wide margin are shown where nbval compares
    robust = claims.items[:2]
    verdicts = Table(("claim (robust to timing noise)", "verdict"), tuple((c.statement, c.verdict) for c in robust))
    return Report(tables={"cost": table, "verdicts": verdicts}, claims=claims)


def kepler(res) -> Report:
    """The Kepler matched-integrator table (paper §6, Table 7), divergence shown, not hidden.

    Per seed, each metric is the mean over the test trajectories that had not diverged by that
    horizon; the ratio column is the mean ± std over seeds of the per-seed ratio A_s / B_s (the
    paper does not say how its spread is computed; the ratio of means is given beside it).
    """
    hs = list(res["horizons"])
    names = {"mse": "Traj MSE", "drift": "Energy drift", "dL": "Ang. mom. drift"}
    rows, per = [], {}
    for i, h in enumerate(hs):
        j = paper.KEPLER_HORIZONS.index(h) if h in paper.KEPLER_HORIZONS else None
        for m, label in names.items():
            a = nanmean(res[f"{m}_mlp"][:, :, i], 1)
            b = nanmean(res[f"{m}_hnn"][:, :, i], 1)
            ok = np.isfinite(a) & np.isfinite(b)
            r = a[ok] / b[ok]
            per[m, h] = (a, b, r)
            pa = paper.KEPLER[m][j] if j is not None else None
            rows.append((f"{h:g}", label, pm(*mean_std(a[ok])), pm(*mean_std(b[ok])),
                         f"{r.mean():.2f} ± {r.std(ddof=1) if len(r) > 1 else 0:.2f}", times(a[ok].mean() / b[ok].mean()),
                         *((pm(*pa[0]), pm(*pa[1]), f"{pa[2][0]:.1f} ± {pa[2][1]:.1f}") if pa else ("—",) * 3)))
    table = Table(("T", "metric", "A (ours)", "B (ours)", "A/B per seed (ours)", "A/B of means (ours)",
                   "A (paper)", "B (paper)", "A/B (paper)"), tuple(rows),
                  "3D Kepler matched-integrator comparison, mean ± std over seeds")
    div = divergence_table(res, {k: LABELS[k] for k in ("mlp", "hnn")}, "|q| < 0.05 or |x| > 10³")
    i = len(hs) - 1
    ref = Table(("RK4 on the true field at the last horizon", "ours (max over test trajectories)", "paper"),
                (("energy drift", sci(res["ref_drift"][:, i].max()), sci(paper.KEPLER_RK4["drift"])),
                 ("‖L(t) − L(0)‖", sci(res["ref_dL"][:, i].max()), sci(paper.KEPLER_RK4["dL"]))),
                "Sanity check: the reference conserves energy and angular momentum")
    tl = hs[-1]
    ratio = {m: per[m, tl][2] for m in names}
    claims = Claims((
        Claim("the HNN has lower trajectory, energy and angular-momentum drift than the MLP at T = 10",
              "per-seed ratio A/B > 1 at every seed, for all three metrics", "5.5×, 8.0×, 4.2× (means)",
              ", ".join(f"min {ratio[m].min():.2f}" for m in ("mse", "drift", "dL")),
              bool(all(len(ratio[m]) and ratio[m].min() > 1 for m in ratio))),
        *(Claim(f"the HNN's {label} at T = 10 is {p:.1f}× smaller", "mean per-seed ratio within a factor 2 of the paper's",
                f"{p:.1f} ± {ps:.1f}", f"{ratio[m].mean():.2f}", bool(p / 2 <= ratio[m].mean() <= 2 * p))
          for m, label, (p, ps) in (("drift", "energy drift", paper.KEPLER["drift"][-1][2]),
                                    ("dL", "angular-momentum drift", paper.KEPLER["dL"][-1][2]),
                                    ("mse", "trajectory MSE", paper.KEPLER["mse"][-1][2]))),
        Claim("the advantage is 'slightly smaller' than the pendulum's but well outside noise",
              "mean per-seed energy-drift ratio at least 2 standard deviations above 1", "8.0 ± 1.0",
              f"{ratio['drift'].mean():.2f} ± {ratio['drift'].std(ddof=1) if len(ratio['drift']) > 1 else 0:.2f}",
              bool(len(ratio["drift"]) > 1 and ratio["drift"].mean() - 2 * ratio["drift"].std(ddof=1) > 1)),
        Claim("RK4 on the analytic field conserves energy (~7e-12) and L (~1e-12) at T = 10",
              "both below 1e-10", "7e-12, 1e-12",
              f"{sci(res['ref_drift'][:, i].max())}, {sci(res['ref_dL'][:, i].max())}",
              bool(res["ref_drift"][:, i].max() < 1e-10 and res["ref_dL"][:, i].max() < 1e-10)),
    ))
    values = {"kepler.drift_ratio": float(ratio["drift"].mean()), "kepler.dL_ratio": float(ratio["dL"].mean()),
              "kepler.mse_ratio": float(ratio["mse"].mean())}
    return Report(tables={"main": table, "diverged": div, "reference": ref}, claims=claims, values=values)


ROW_LABELS = {"mlp": "MLP", "hnn": "HNN", "separable_hnn": "separable HNN"}
COL_LABELS = {"rk4": "RK4", "verlet": "velocity Verlet", "implicit_midpoint": "implicit midpoint",
              "tao": "Tao (doubled space)"}


def integrator_grid(res) -> Report:
    """The model x integrator table at the longest horizon, 5 seeds (issue 5 §3)."""
    rows_k, cols_k = list(res["rows"]), list(res["cols"])
    hs = list(res["horizons"])
    i, i5 = len(hs) - 1, (hs.index(5.0) if 5.0 in hs and hs[-1] > 5.0 else 0)
    per = {}
    for r, rk in enumerate(rows_k):
        for c, ck in enumerate(cols_k):
            per[rk, ck] = (nanmean(res["drift"][r, c], 1), nanmean(res["mse"][r, c], 1))  # (S, H) each

    def cell(r, c, which):
        rk, ck = rows_k[r], cols_k[c]
        v = per[rk, ck][which][:, i]
        mark = (" ✓" if res["symplectic"][r, c] else " †" if res["extended"][r, c]
                else " (diagnostic)" if res["diagnostic"][r, c] else "")
        return pm(*mean_std(v)) + mark

    def grid_table(fn, caption):
        return Table(("model", *(COL_LABELS[c] for c in cols_k)),
                     tuple((ROW_LABELS[rk], *(fn(r, c) for c in range(len(cols_k)))) for r, rk in enumerate(rows_k)),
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

    def bounded(statement, cell, name):
        return Claim(statement, f"{name} drift at T = {hs[i]:g} within 2× of T = {hs[i5]:g}", "proposed, not run",
                     f"{sci(d5[cell])} → {sci(d[cell])}", bool(d[cell] <= 2 * d5[cell]))

    def beats_diagnostic(statement, cell, name):
        return Claim(statement, f"{name} drift < HNN + Verlet (diagnostic) drift", "proposed, not run",
                     f"{sci(d[cell])} vs {sci(hnn_vd)}", bool(d[cell] < hnn_vd))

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
    values = {"grid.sep_verlet": float(sep_v), "grid.hnn_rk4": float(hnn_rk), "grid.hnn_verlet": float(hnn_vd),
              "grid.hnn_imr": float(hnn_im), "grid.hnn_tao": float(hnn_tao),
              "grid.n_diverged": int(np.isfinite(res["diverged"]).sum())}
    best_t = Table(("model", "lowest-drift integrator", "drift"),
                   tuple((ROW_LABELS[rk], COL_LABELS[best[rk]], sci(d[rk, best[rk]])) for rk in rows_k),
                   "Best cell of each row")
    return Report(tables={"drift": drift, "mse": mse, "evals": evals, "best": best_t, "diverged": diverged},
                  claims=claims, values=values)


def separable_fit(sep_res, main_res) -> Table:
    """Derivative MSE of the separable HNN beside the generic HNN's (same data, seeds, protocol)."""
    kinds = [m.kind for m in main_res.config.models]
    rows = [(ROW_LABELS[k], pm(*mean_std(main_res["val_mse"][kinds.index(k)])),
             pm(*mean_std(main_res["test_mse"][kinds.index(k)]))) for k in kinds]
    rows.append(("separable HNN", pm(*mean_std(sep_res["val_mse"][0])), pm(*mean_std(sep_res["test_mse"][0]))))
    return Table(("model", "best validation MSE", "test MSE"), tuple(rows), "Fit quality, mean ± std over seeds")


def exact_reference(res) -> Report:
    """How exact the RK4 references are (issue 5 §4)."""
    rows = []
    for name in ("pendulum", "kepler"):
        for h, e, dr, de in zip(res[f"{name}_horizons"], res[f"{name}_state_err"], res[f"{name}_drift"],
                                res[f"{name}_exact_drift"]):
            rows.append((name, f"{h:g}", sci(e), sci(dr), sci(de)))
    table = Table(("system", "T", "max ‖x_RK4 − x_exact‖ (test set)", "max RK4 energy drift", "exact solution's drift"),
                  tuple(rows), "RK4 at Δt = 10⁻² against the exact solutions")
    pe, pd = res["pendulum_state_err"][-1], res["pendulum_drift"][-1]
    ke, kd = res["kepler_state_err"][-1], res["kepler_drift"][-1]
    claims = Claims((
        Claim("the pendulum reference's energy drift is at the double-precision floor (~1e-11 over T = 100)",
              "max RK4 drift at T = 100 below 1e-10", "5.00e-11", sci(pd), bool(pd < 1e-10)),
        Claim("(ours) the pendulum reference is accurate far below the models' errors",
              "max state error at T = 100 below 1e-6 (the HNN's trajectory MSE there is ~1e-4)", "not checked",
              sci(pe), bool(pe < 1e-6)),
        Claim("the Kepler reference conserves energy to ~7e-12 at T = 10", "max RK4 drift at T = 10 below 1e-10",
              "7e-12", sci(kd), bool(kd < 1e-10)),
        Claim("(ours) the Kepler reference is accurate far below the models' errors",
              "max state error at T = 10 below 1e-4", "not checked", sci(ke), bool(ke < 1e-4)),
    ))
    return Report(tables={"reference": table}, claims=claims,
                  values={"exact.pendulum_err": float(pe), "exact.kepler_err": float(ke), "exact.kepler_drift": float(kd)})


def henon_heiles(res) -> Report:
    """MLP vs HNN vs separable HNN on Hénon-Heiles (issue 5 §5)."""
    hs = list(res["horizons"])
    labels = [k for k in ("mlp", "hnn", "separable_hnn", "separable_hnn_verlet") if f"drift_{k}" in res.arrays]
    name = {"mlp": "MLP + RK4", "hnn": "HNN + RK4", "separable_hnn": "separable HNN + RK4",
            "separable_hnn_verlet": "separable HNN + Verlet ✓"}

    def per_seed(k, m):
        return nanmean(res[f"{m}_{k}"], 1)  # (S, H)

    rows = []
    for i, h in enumerate(hs):
        rows.append((f"{h:g}", sci(res["ref_drift"][:, i].max()),
                     *(pm(*mean_std(per_seed(k, "drift")[:, i])) for k in labels)))
    drift = Table(("T", "RK4 truth (max)", *(name[k] for k in labels)), tuple(rows),
                  "Energy drift, mean ± std over seeds")
    rows = [(f"{h:g}", *(pm(*mean_std(per_seed(k, "mse")[:, i])) for k in labels)) for i, h in enumerate(hs)]
    mse = Table(("T", *(name[k] for k in labels)), tuple(rows), "Trajectory MSE, mean ± std over seeds")
    vt = res["valid_true"]
    valid = Table(("rollout", "valid-prediction time (mean ± std over seeds)", "share of the truth's own"),
                  (("true system from a 1e-8 perturbed start", f"{vt.mean():.2f} (over test trajectories)", "100%"),
                   *((name[k], pm(*mean_std(res[f"valid_{k}"].mean(1))), f"{res[f'valid_{k}'].mean() / vt.mean():.0%}")
                     for k in labels)),
                  f"Valid-prediction time: first t with ‖x̂(t) − x(t)‖ > 0.1 (horizon {hs[-1]:g})")
    i, i5 = len(hs) - 1, (hs.index(5.0) if 5.0 in hs and hs[-1] > 5.0 else 0)
    d = {k: per_seed(k, "drift")[:, i].mean() for k in labels}
    d5 = {k: per_seed(k, "drift")[:, i5].mean() for k in labels}
    v = {k: res[f"valid_{k}"].mean() for k in labels}
    claims = [
        Claim("the HNN's bounded-drift advantage persists on a chaotic system",
              f"mean drift ratio MLP/HNN at T = {hs[i]:g} ≥ 10×", "open question (c)", times(d["mlp"] / d["hnn"]),
              bool(d["mlp"] / d["hnn"] >= 10)),
        Claim("the HNN's drift stays bounded on Hénon-Heiles",
              f"HNN drift at T = {hs[i]:g} within 2× of T = {hs[i5]:g}", "open question (c)",
              f"{sci(d5['hnn'])} → {sci(d['hnn'])}", bool(d["hnn"] <= 2 * d5["hnn"])),
        Claim("structure buys predictability too: the HNN stays valid longer than the MLP",
              "mean valid-prediction time HNN > MLP", "open question (c)", f"{v['hnn']:.2f} vs {v['mlp']:.2f}",
              bool(v["hnn"] > v["mlp"])),
    ]
    values = {"hh.ratio": float(d["mlp"] / d["hnn"]), "hh.valid_true": float(vt.mean())}
    if "separable_hnn_verlet" in labels:
        sv, sv5 = d["separable_hnn_verlet"], d5["separable_hnn_verlet"]
        claims += [
            Claim("(a) on a chaotic system the separable HNN under Verlet (symplectic for its Ĥ) stays bounded",
                  f"separable HNN + Verlet drift at T = {hs[i]:g} within 2× of T = {hs[i5]:g}", "open questions (a), (c)",
                  f"{sci(sv5)} → {sci(sv)}", bool(sv <= 2 * sv5)),
            Claim("(a) the separable HNN + Verlet drifts no more than the generic HNN + RK4",
                  f"mean drift at T = {hs[i]:g}: separable + Verlet ≤ HNN + RK4", "open questions (a), (c)",
                  f"{sci(sv)} vs {sci(d['hnn'])}", bool(sv <= d["hnn"])),
            Claim("(a) the separable HNN stays valid at least as long as the generic HNN",
                  "mean valid-prediction time: separable + Verlet ≥ HNN + RK4", "open questions (a), (c)",
                  f"{v['separable_hnn_verlet']:.2f} vs {v['hnn']:.2f}", bool(v["separable_hnn_verlet"] >= v["hnn"])),
        ]
        values |= {"hh.sep_verlet_drift": float(sv), "hh.hnn_drift": float(d["hnn"]),
                   "hh.valid_sep": float(v["separable_hnn_verlet"]), "hh.valid_hnn": float(v["hnn"]),
                   "hh.valid_mlp": float(v["mlp"])}
    div = divergence_table(res, {k: name[k] for k in labels}, "a non-finite state or |x| > 10³")
    return Report(tables={"drift": drift, "mse": mse, "valid": valid, "diverged": div}, claims=Claims(tuple(claims)),
                  values=values)


def bootstrap_ratio(a: np.ndarray, b: np.ndarray, *, n: int = 10_000, seed: int = 0, level: float = 0.95):
    """Per-seed paired ratios ``a_s / b_s``: mean, and a percentile bootstrap CI of the mean
    (resampling seeds with replacement, ``n`` resamples, generator seeded by ``seed``)."""
    r = np.asarray(a) / np.asarray(b)
    rng = np.random.default_rng(seed)
    boots = r[rng.integers(0, len(r), size=(n, len(r)))].mean(1)
    lo, hi = np.quantile(boots, [(1 - level) / 2, (1 + level) / 2])
    return float(r.mean()), float(lo), float(hi)


def statistics(pend, kep, *, seed: int = 0) -> Report:
    """Headline ratios with their uncertainty (issue 5 §6): ratio of means (the paper's), per-seed
    paired ratios with a 95 % bootstrap CI, and σ/μ across seeds of each model."""
    rows = []
    ip = len(pend["horizons"]) - 1
    ik = len(kep["horizons"]) - 1
    items = [("pendulum", f"T = {pend['horizons'][ip]:g}", "energy drift", _per_seed(pend, "drift_mlp")[:, ip],
              _per_seed(pend, "drift_hnn")[:, ip], "42×"),
             ("pendulum", f"T = {pend['horizons'][ip]:g}", "trajectory MSE", _per_seed(pend, "mse_mlp")[:, ip],
              _per_seed(pend, "mse_hnn")[:, ip], "15.8×")]
    for m, label, p in (("drift", "energy drift", "8.0 ± 1.0"), ("dL", "ang. mom. drift", "4.2 ± 0.5"),
                        ("mse", "trajectory MSE", "5.5 ± 0.8")):
        items.append(("Kepler", f"T = {kep['horizons'][ik]:g}", label, _per_seed(kep, f"{m}_mlp")[:, ik],
                      _per_seed(kep, f"{m}_hnn")[:, ik], p))
    claims = []
    for sysname, t, label, a, b, paper_v in items:
        mean_r, lo, hi = bootstrap_ratio(a, b, seed=seed)
        rows.append((sysname, t, label, times(a.mean() / b.mean()), f"{mean_r:.3g}", f"[{lo:.3g}, {hi:.3g}]",
                     f"{cv(a):.0%}", f"{cv(b):.0%}", paper_v))
        claims.append(Claim(f"{sysname}, {label} at {t}: the HNN is better than the MLP beyond seed noise",
                            "95% bootstrap CI of the per-seed ratio A/B above 1", paper_v, f"[{lo:.3g}, {hi:.3g}]",
                            bool(lo > 1)))
    table = Table(("system", "horizon", "metric", "ratio of means", "mean per-seed ratio", "95% bootstrap CI",
                   "σ/μ MLP", "σ/μ HNN", "paper"), tuple(rows),
                  "Headline ratios A/B with uncertainty over the 5 seeds")
    return Report(tables={"stats": table}, claims=Claims(tuple(claims)))


def scorecard() -> Table:
    """Every executable claim check of the book in one table (timing claims excluded: they are
    measured live in the compute-cost chapter). Loads stored results; trains nothing that is stored."""
    from hnnbook import experiments as E

    pend = E.pendulum(C.pendulum())
    reports = [
        ("Method", method(C.pendulum())), ("Fit quality", fit_quality(pend)), ("Long horizon", long_horizon(pend)),
        ("Learned Hamiltonian", learned_hamiltonian(pend)), ("Energy-stratified", energy_stratified(pend)),
        ("Sample efficiency", sample_efficiency(E.sample_efficiency(C.sample_efficiency()))),
        ("Verlet diagnostic", verlet_diagnostic(pend)), ("Kepler 3D", kepler(E.kepler(C.kepler()))),
        ("Remedies (beyond)", integrator_grid(E.integrator_grid(C.integrator_grid()))),
        ("Exact references (beyond)", exact_reference(E.exact_reference(C.pendulum(), C.kepler()))),
        ("Hénon-Heiles (beyond)", henon_heiles(E.henon_heiles(C.henon_heiles()))),
        ("Statistics (beyond)", statistics(pend, E.kepler(C.kepler()))),
    ]
    rows = tuple((name, c.statement, c.paper, c.ours, ("✓ " if c.holds else "✗ ") + c.verdict)
                 for name, r in reports for c in r.claims)
    n = sum(r[-1].startswith("✓") for r in rows)
    return Table(("chapter", "claim", "paper", "ours", "verdict"), rows, f"Scorecard: {n} of {len(rows)} claim checks hold")
