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
from hnnbook.metrics import cv, mean_std, ratio_of_means

LABELS = {"mlp": "Model A (MLP)", "hnn": "Model B (HNN)", "hnn_verlet": "HNN + Verlet (diagnostic)",
          "rk4_truth": "RK4 truth"}


def _per_seed(res, name: str) -> np.ndarray:
    """Per-seed mean over test trajectories: ``(S, N, H) -> (S, H)``."""
    return res[name].mean(axis=1)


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
    s42 = 0  # seed 42 is the first seed
    for i, h in enumerate(hs):
        da, db, dv = (mean_std(drift[k][:, i]) for k in ("mlp", "hnn", "hnn_verlet"))
        rows.append((f"{h:g}", sci(truth[i]), pm(*da), pm(*db), sci(drift["hnn_verlet"][s42, i]), pm(*dv),
                     times(da[0] / db[0]),
                     sci(paper.DRIFT["rk4_truth"][p_idx[h]]) if h in p_idx else "—",
                     paper_pm("mlp", paper.DRIFT, h), paper_pm("hnn", paper.DRIFT, h),
                     sci(paper.DRIFT["hnn_verlet_seed42"][p_idx[h]]) if h in p_idx else "—"))
    drift_table = Table(("T", "RK4 truth", "A (ours)", "B (ours)", "B+Verlet s42 (ours)", "B+Verlet 5 seeds (ours)",
                         "A/B (ours)", "RK4 truth (paper)", "A (paper)", "B (paper)", "B+Verlet s42 (paper)"),
                        tuple(rows), "Maximum energy drift max_{t≤T} |H(t) − H(0)| under the true H")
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
    return Report(tables={"mse": mse_table, "drift": drift_table}, claims=claims, values=values)
