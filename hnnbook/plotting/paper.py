"""Figures of the chapters that reproduce the paper (§3-§6) and of the integrator grid."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import TwoSlopeNorm
from matplotlib.ticker import NullFormatter

from hnnbook.metrics import terciles
from hnnbook.names import (
    METHOD,
    METHOD_LINESTYLE,
    MODEL,
    SPLIT_COLOR,
    SPLIT_LINESTYLE,
    STYLE,
)
from hnnbook.numbers import sci
from hnnbook.plotting.common import DRIFT, ROLLOUTS, WIDTH, _figure, _points, _seed
from hnnbook.systems.pendulum import energy as pendulum_energy


@_figure
def data_phase_portrait(data):
    """Training, validation and test trajectories in the (q, p) plane (paper §3.1)."""
    fig, ax = plt.subplots(figsize=(WIDTH * 0.62, 4.0))
    for name in ("train", "val", "test"):
        tr = data.trajectories[data.split[name]]
        for k, t in enumerate(tr):
            ax.plot(t[:, 0], t[:, 1], color=SPLIT_COLOR[name], ls=SPLIT_LINESTYLE[name], lw=0.8, alpha=0.8,
                    label=f"{name} ({len(tr)})" if k == 0 else None)
    ax.set(xlabel="$q$", ylabel="$p$", title="Reference trajectories by split", aspect="equal")
    ax.legend(loc="upper right")
    fig.tight_layout()
    return fig


@_figure
def drift_bar(res, horizon: float | None = None):
    """Mean maximum energy drift at ``horizon`` (default: the last) for the four rollouts, log
    scale: mean ± 1 std over seeds as a point with error bars, each seed a dot (paper Fig. 5a)."""
    hs = list(res["horizons"])
    i = hs.index(horizon) if horizon is not None else len(hs) - 1
    fig, ax = plt.subplots(figsize=(WIDTH * 0.75, 3.4))
    names = ("rk4_truth",) + ROLLOUTS
    models = np.array([res.rollout(k).drift[:, :, i].mean(1) for k in ROLLOUTS])
    for x, k in enumerate(ROLLOUTS, 1):
        _points(ax, x, models[x - 1], k, label=False)
    # the axis spans the models' decades; the reference, orders of magnitude lower, is written at
    # the foot of its column with its value instead of squeezing them into a sliver
    lo, hi = np.nanmin(models[models > 0]), np.nanmax(models)
    ax.set_ylim(10 ** np.floor(np.log10(lo) - 0.3), 10 ** np.ceil(np.log10(hi) + 0.1))
    ref = float(res["ref_drift"][:, i].mean())
    ax.annotate(f"{sci(ref, 2)}\n(below the axis)", xy=(0, ax.get_ylim()[0]), xytext=(0, 28), textcoords="offset points",
                ha="center", va="bottom", color=STYLE["rk4_truth"].color, fontsize=8,
                arrowprops={"arrowstyle": "->", "color": STYLE["rk4_truth"].color})
    ax.set_xticks(range(len(names)), [STYLE[k].label.replace(" (", "\n(") for k in names])
    ax.set_xlim(-0.5, len(names) - 0.5)
    ax.set(yscale="log", ylabel=rf"$\max_{{t \leq T}}|H(t) - H(0)|$, $T = {hs[i]:g}$",
           title=f"Energy drift at T = {hs[i]:g} (mean ± 1σ over seeds; dots: seeds)")
    fig.tight_layout()
    return fig


@_figure
def drift_vs_time(res):
    """Running maximum drift vs time, mean over test trajectories, mean ± std band over seeds:
    the bounded-versus-growing signature (paper §4.3)."""
    t = res["t_fig"]
    fig, ax = plt.subplots(figsize=(WIDTH, 3.4))
    for k in ROLLOUTS:
        e = res.rollout(k).energy_seeds  # (S, K, N)
        run = np.maximum.accumulate(np.abs(e - e[:, :1]), axis=1).mean(axis=2)  # (S, K)
        m, s = run.mean(0), run.std(0, ddof=1) if len(run) > 1 else np.zeros(run.shape[1])
        ax.plot(t[1:], m[1:], **STYLE[k].line())
        ax.fill_between(t[1:], np.maximum(m - s, 1e-12)[1:], (m + s)[1:], color=STYLE[k].color, alpha=0.15)
    ax.set(xscale="log", yscale="log", xlabel="$t$", ylabel=DRIFT,
           title="Energy drift vs horizon (mean over test orbits, ±1σ over seeds)")
    ax.legend()
    fig.tight_layout()
    return fig


@_figure
def energy_vs_time(res, *, t_max: float = 10.0, seed_index: int = 0, trajectory: int = 0):
    """H(t) and |H(t) − H(0)| to ``t_max`` for one test trajectory and seed (paper Fig. 5b)."""
    t = res["t_fig"]
    n = int(np.searchsorted(t, t_max, side="right"))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(WIDTH, 3.2))
    for k in ROLLOUTS:
        e = res.rollout(k).energy_seeds[seed_index, :n, trajectory]
        a1.plot(t[:n], e, **STYLE[k].line())
        a2.plot(t[1:n], np.abs(e[1:] - e[0]), color=STYLE[k].color, ls=STYLE[k].ls)
    a1.axhline(res["h0"][trajectory], color="black", ls="-", lw=0.8, label="true $H_0$")
    a1.set(xlabel="$t$", ylabel="$H(t)$", title=f"True energy (seed {_seed(res, seed_index)})")
    a2.set(xlabel="$t$", ylabel="$|H(t) - H(0)|$", yscale="log", title="Energy error")
    a1.legend(fontsize=8)
    fig.tight_layout()
    return fig


@_figure
def long_horizon_portrait(res, *, trajectory: int = 0):
    """Phase portrait, H(t) and log10 |H(t) − H(0)| over the whole rollout, first seed (paper Fig. 6)."""
    t = res["t_fig"]
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(WIDTH, 3.0))
    ref = res["states_ref"][:, trajectory]
    a1.plot(ref[:, 0], ref[:, 1], color="black", lw=2.5, alpha=0.35, label=STYLE["rk4_truth"].label)
    for k in ROLLOUTS:
        x = res.rollout(k).states[:, trajectory]
        e = res.rollout(k).energy_seeds[0, :, trajectory]
        a1.plot(x[:, 0], x[:, 1], color=STYLE[k].color, ls=STYLE[k].ls, lw=0.8, label=STYLE[k].label)
        a2.plot(t, e, color=STYLE[k].color, ls=STYLE[k].ls, lw=0.9)
        a3.plot(t[1:], np.log10(np.abs(e[1:] - e[0]) + 1e-18), color=STYLE[k].color, lw=0.6)
    a1.set(xlabel="$q$", ylabel="$p$", title="Phase space")
    a2.axhline(res["h0"][trajectory], color="black", lw=0.8)
    a2.set(xlabel="$t$", ylabel="$H(t)$", title="True energy")
    a3.set(xlabel="$t$", ylabel=r"$\log_{10}|H(t) - H(0)|$", title="Energy error", ylim=(-9, None))
    fig.legend(*a1.get_legend_handles_labels(), loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle(f"One test orbit to T = {t[-1]:g}, seed {_seed(res)}", fontsize=10)
    fig.tight_layout(rect=(0, 0.09, 1, 1))
    return fig


@_figure
def loss_curves(res, seed_index: int = 0):
    """Training and validation loss over the epochs, one panel per model (paper Fig. 4)."""
    kinds = [m.kind for m in res.config.models]
    fig, axes = plt.subplots(1, len(kinds), figsize=(WIDTH, 3.2), sharey=True)
    for ax, k, hist in zip(np.atleast_1d(axes), kinds, res["history"][:, seed_index], strict=False):
        ep = np.arange(1, len(hist) + 1)
        ax.plot(ep, hist[:, 0], color=STYLE[k].color, ls=STYLE[k].ls, label="train")
        ax.plot(ep, hist[:, 1], color="black", lw=0.8, label="validation")
        best = int(np.argmin(hist[:, 1]))
        ax.plot(ep[best], hist[best, 1], "k*", ms=9, label=f"best (epoch {best + 1})")
        ax.set(yscale="log", xlabel="epoch", title=f"{STYLE[k].label}, seed {res.config.seeds[seed_index]}")
        ax.legend(fontsize=8)
    np.atleast_1d(axes)[0].set_ylabel("derivative MSE")
    fig.tight_layout()
    return fig


@_figure
def short_horizon(res, *, t_max: float = 2.0, trajectories=(0, 1, 2)):
    """Rollouts to ``t_max`` of three test trajectories (first seed) against the RK4 reference (paper Fig. 5)."""
    t = res["t_fig"]
    n = int(np.searchsorted(t, t_max, side="right"))
    fig, axes = plt.subplots(1, 2, figsize=(WIDTH, 3.5), sharey=True)
    for ax, k in zip(axes, ("mlp", "hnn"), strict=False):
        for j in trajectories:
            ref = res["states_ref"][:n, j]
            x = res.rollout(k).states[:n, j]
            ax.plot(ref[:, 0], ref[:, 1], color="black", lw=3, alpha=0.25, label="RK4 truth" if j == trajectories[0] else None)
            ax.plot(x[:, 0], x[:, 1], color=STYLE[k].color, ls=STYLE[k].ls, lw=1.1, label=STYLE[k].label if j == trajectories[0] else None)
            ax.plot(ref[0, 0], ref[0, 1], "ko", ms=3)
        ax.set(xlabel="$q$", title=f"{STYLE[k].label}, T = {t_max:g}, seed {_seed(res)}")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("$p$")
    fig.tight_layout()
    return fig


@_figure
def hamiltonian_contours(res):
    """Mean-centred true H and learned Ĥ (first seed) on the grid, and their difference on a
    colour scale centred on zero (paper Fig. 7)."""
    g = res["grid"]
    qq, pp = np.meshgrid(g, g, indexing="ij")
    h = pendulum_energy(qq, pp)
    h -= h.mean()
    hh = res["hhat_grid"]
    fig, axes = plt.subplots(1, 3, figsize=(WIDTH, 2.9), layout="constrained")
    levels = np.linspace(h.min(), h.max(), 15)
    for ax, z, title in ((axes[0], h, "true $H$"), (axes[1], hh, r"learned $\hat H$")):
        cs = ax.contourf(qq, pp, z, levels=levels, cmap="viridis", extend="both")
        ax.contour(qq, pp, h, levels=levels, colors="white", linewidths=0.4)
        ax.set(xlabel="$q$", title=title, aspect="equal")
    axes[0].set_ylabel("$p$")
    axes[1].set_yticklabels([])
    fig.colorbar(cs, ax=axes[:2], shrink=0.8, format="%.2f", label="mean-centred energy")
    d = hh - h
    v = float(np.abs(d).max())
    m = axes[2].pcolormesh(qq, pp, d, cmap="RdBu_r", norm=TwoSlopeNorm(0.0, -v, v), shading="auto")
    axes[2].set(xlabel="$q$", title=r"$\hat H - H$", aspect="equal")
    axes[2].set_yticklabels([])
    fig.colorbar(m, ax=axes[2], shrink=0.8, format="%.0e")
    fig.suptitle(f"Seed {_seed(res)}; white lines: contours of the true $H$", fontsize=10)
    return fig


@_figure
def mixed_derivative(res):
    """∂²Ĥ/∂q∂p of the learned Hamiltonian (first seed); the true H has exactly 0 (paper §5)."""
    g = res["grid"]
    qq, pp = np.meshgrid(g, g, indexing="ij")
    m = res["mixed_grid"]
    v = np.abs(m).max()
    fig, ax = plt.subplots(figsize=(WIDTH * 0.6, 3.8))
    c = ax.pcolormesh(qq, pp, m, cmap="RdBu_r", vmin=-v, vmax=v, shading="auto")
    fig.colorbar(c, ax=ax)
    ax.set(xlabel="$q$", ylabel="$p$", aspect="equal",
           title=r"$\partial^2\hat H/\partial q\,\partial p$, seed %d (true $H$: 0)" % _seed(res))
    fig.tight_layout()
    return fig


@_figure
def stratified_drift(res, horizon: float = 10.0):
    """Mean drift per H0 tercile at ``horizon`` for both models: mean ± 1 std over seeds as points
    with error bars, each seed a dot (paper §4.5)."""
    hs = list(res["horizons"])
    i = hs.index(horizon) if horizon in hs else len(hs) - 1
    fig, ax = plt.subplots(figsize=(WIDTH * 0.75, 3.4))
    for off, k in ((-0.18, "mlp"), (0.18, "hnn")):
        per = [res.rollout(k).drift[:, b, i].mean(1) for b in terciles(res["h0"])]  # 3 x (S,)
        for x, ps in enumerate(per):
            _points(ax, x, ps, k, offset=off, label=x == 0)
    ax.set_xticks(range(3), ["low $H_0$", "medium $H_0$", "high $H_0$"])
    ax.set_xlim(-0.6, 2.6)
    ax.set(yscale="log", ylabel=rf"$\max_{{t \leq T}}|H(t) - H(0)|$, $T = {hs[i]:g}$",
           title="Energy drift by initial-energy tercile (mean ± 1σ; dots: seeds)")
    ax.legend()
    fig.tight_layout()
    return fig


@_figure
def sample_efficiency(res):
    """Test derivative MSE vs training budget, log-log, mean ± std over seeds (paper Fig. 8)."""
    kinds = [m.kind for m in res.config.experiment.models]
    n = res["budgets"]
    fig, ax = plt.subplots(figsize=(WIDTH * 0.75, 3.6))
    for m, k in enumerate(kinds):
        v = res["test_mse"][:, m]
        sd = v.std(1, ddof=1) if v.shape[1] > 1 else np.zeros(len(n))
        ax.errorbar(n, v.mean(1), yerr=sd, color=STYLE[k].color, ls=STYLE[k].ls, marker=STYLE[k].marker, capsize=3,
                    label=STYLE[k].label)
        side = 1.06 if m else 1 / 1.06  # the seeds as dots beside their mean, each model on its own side
        ax.plot(np.repeat(n * side, v.shape[1]), v.ravel(), ".", color=STYLE[k].color, ms=3.5, alpha=0.6)
    every = res["test_mse"][np.isfinite(res["test_mse"]) & (res["test_mse"] > 0)]
    ax.set_ylim(10 ** np.floor(np.log10(every.min())), 10 ** np.ceil(np.log10(every.max())))  # labelled decades at both ends
    ax.set(xscale="log", yscale="log", xlabel=r"training trajectories $N_{\mathrm{traj}}$",
           ylabel="test derivative MSE", title="Sample efficiency (mean ± 1σ over seeds; dots: seeds)")
    ax.set_xticks(n, [str(int(b)) for b in n])
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.legend()
    fig.tight_layout()
    return fig


@_figure
def kepler_orbit(res, trajectory: int = 0):
    """3D orbit of one test trajectory (first seed): truth, MLP, HNN, the central mass (paper Fig. 9a)."""
    fig = plt.figure(figsize=(WIDTH * 0.7, 4.6))
    ax = fig.add_subplot(projection="3d")
    ax.plot(*res["states_ref"][:, trajectory, :3].T, color="black", lw=2, alpha=0.45, label=STYLE["rk4_truth"].label)
    for k in ("mlp", "hnn"):
        ax.plot(*res.rollout(k).states[:, trajectory, :3].T, color=STYLE[k].color, ls=STYLE[k].ls, lw=1, label=STYLE[k].label)
    ax.scatter([0], [0], [0], color="#F0E442", s=60, edgecolor="black", label="central mass")
    ax.set(xlabel="$x$", ylabel="$y$", zlabel="$z$", title=f"Orbit to T = {res['t_fig'][-1]:g}, seed {_seed(res)}")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return fig


@_figure
def kepler_conservation(res, trajectory: int = 0):
    """|H(t) − H(0)| and ‖L(t) − L(0)‖ on a log scale for one test trajectory (paper Fig. 9b)."""
    t = res["t_fig"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(WIDTH, 3.2))
    for k in ("rk4_truth", "mlp", "hnn"):
        if k == "rk4_truth":
            e, L = res["energy_ref"][:, trajectory], res["L_ref"][:, trajectory]
        else:
            e, L = res.rollout(k).energy[:, trajectory], res.rollout(k).angular_momentum[:, trajectory]
        a1.plot(t[1:], np.abs(e[1:] - e[0]) + 1e-18, **STYLE[k].line())
        a2.plot(t[1:], np.linalg.norm(L[1:] - L[0], axis=-1) + 1e-18, color=STYLE[k].color, ls=STYLE[k].ls)
    a1.set(yscale="log", xlabel="$t$", ylabel="$|H(t) - H(0)|$", title=f"Energy drift, seed {_seed(res)}")
    a2.set(yscale="log", xlabel="$t$", ylabel=r"$\|L(t) - L(0)\|$", title="Angular-momentum drift")
    a1.legend(fontsize=8)
    fig.tight_layout()
    return fig


@_figure
def grid_curves(res):
    """Running mean drift vs time for every model x integrator cell (first seed, mean over test
    trajectories); thick lines are symplectic maps of the model's Ĥ, medium ones Tao's
    (symplectic on the doubled phase space)."""
    t = res["t_fig"]
    fig, axes = plt.subplots(1, len(res["rows"]), figsize=(WIDTH, 3.3), sharey=True)
    colors = ("#0072B2", "#D55E00", "#009E73", "#CC79A7")
    for ax, (r, rk) in zip(axes, enumerate(res["rows"]), strict=False):
        for c, ck in enumerate(res["cols"]):
            lw = 2.2 if res["symplectic"][r, c] else 1.6 if res["extended"][r, c] else 1.0
            ax.plot(t[1:], res["curve"][r, c, 1:], ls=METHOD_LINESTYLE[ck], lw=lw, color=colors[c % 4],
                    label=METHOD[ck])
        ax.set(xscale="log", yscale="log", xlabel="$t$", title=MODEL[rk])
    axes[0].set_ylabel(DRIFT)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="lower center", ncol=len(res["cols"]), frameon=False)
    fig.suptitle(f"Drift vs time by model and integrator (seed {_seed(res)})", fontsize=10)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    return fig
