"""Figures: a result in, a ``matplotlib`` Figure out, drawn from the arrays it shows.

Colours and names are the book's (:mod:`hnnbook.names`); runs are read through
:meth:`hnnbook.experiments.Result.rollout`.
"""

from __future__ import annotations

import functools

import matplotlib.pyplot as plt
import numpy as np

from hnnbook.metrics import nanmean, terciles
from hnnbook.names import COLOR as COLORS
from hnnbook.names import METHOD, MODEL
from hnnbook.names import RUN as LABELS


def _figure(fn):
    """Close the figure in pyplot before returning it, so the notebook shows it exactly once:
    as the cell's value, never again when pyplot flushes its open figures."""
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        fig = fn(*args, **kwargs)
        plt.close(fig)
        return fig
    return wrapper


ROLLOUTS = ("mlp", "hnn", "hnn_verlet")


@_figure
def data_phase_portrait(data):
    """Training, validation and test trajectories in the (q, p) plane (paper §3.1)."""
    fig, ax = plt.subplots(figsize=(4.6, 4.2))
    for name, c in (("train", "tab:blue"), ("val", "tab:orange"), ("test", "tab:red")):
        tr = data.trajectories[data.split[name]]
        for k, t in enumerate(tr):
            ax.plot(t[:, 0], t[:, 1], color=c, lw=0.6, alpha=0.7, label=f"{name} ({len(tr)})" if k == 0 else None)
    ax.set(xlabel="q", ylabel="p", title="Reference trajectories by split", aspect="equal")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


@_figure
def drift_bar(res, horizon: float | None = None):
    """Mean maximum energy drift at ``horizon`` (default: the last) for the four rollouts, log scale,
    error bars ±1 std over seeds; dots are the individual seeds (paper Fig. 5a)."""
    hs = list(res["horizons"])
    i = hs.index(horizon) if horizon is not None else len(hs) - 1
    fig, ax = plt.subplots(figsize=(5.5, 3.4))
    names = ("rk4_truth",) + ROLLOUTS
    for x, k in enumerate(names):
        per_seed = res["ref_drift"][None, :, i].mean(1) if k == "rk4_truth" else res.rollout(k).drift[:, :, i].mean(1)
        m = per_seed.mean()
        s = per_seed.std(ddof=1) if len(per_seed) > 1 else 0.0
        ax.bar(x, m, color=COLORS[k], alpha=0.75, yerr=s, capsize=4)
        ax.plot(np.full(len(per_seed), x), per_seed, "k.", ms=4)
    ax.set_xticks(range(len(names)), [LABELS[k] for k in names], rotation=12, fontsize=8)
    ax.set(yscale="log", ylabel=f"max |H(t) − H(0)|, T = {hs[i]:g}", title=f"Energy drift at T = {hs[i]:g}")
    fig.tight_layout()
    return fig


@_figure
def drift_vs_time(res):
    """Running maximum drift vs time, mean over test trajectories, mean ± std band over seeds:
    the bounded-versus-growing signature (paper §4.3)."""
    t = res["t_fig"]
    fig, ax = plt.subplots(figsize=(6.5, 3.4))
    for k in ROLLOUTS:
        e = res.rollout(k).energy_seeds  # (S, K, N)
        run = np.maximum.accumulate(np.abs(e - e[:, :1]), axis=1).mean(axis=2)  # (S, K)
        m, s = run.mean(0), run.std(0, ddof=1) if len(run) > 1 else np.zeros(run.shape[1])
        ax.plot(t[1:], m[1:], color=COLORS[k], label=LABELS[k])
        ax.fill_between(t[1:], np.maximum(m - s, 1e-12)[1:], (m + s)[1:], color=COLORS[k], alpha=0.2)
    ax.set(xscale="log", yscale="log", xlabel="t", ylabel="max_{s≤t} |H(s) − H(0)|",
           title="Energy drift vs horizon (mean over test trajectories, ±1σ over seeds)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


@_figure
def energy_vs_time(res, *, t_max: float = 10.0, seed_index: int = 0, trajectory: int = 0):
    """H(t) and |H(t) − H(0)| to ``t_max`` for one test trajectory and seed (paper Fig. 5b)."""
    t = res["t_fig"]
    n = int(np.searchsorted(t, t_max, side="right"))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(8, 3.2))
    for k in ROLLOUTS:
        e = res.rollout(k).energy_seeds[seed_index, :n, trajectory]
        a1.plot(t[:n], e, color=COLORS[k], label=LABELS[k])
        a2.plot(t[1:n], np.abs(e[1:] - e[0]), color=COLORS[k])
    a1.axhline(res["h0"][trajectory], color="black", ls="--", lw=1, label="true H0")
    a1.set(xlabel="t", ylabel="H(t)", title="True energy along each rollout")
    a2.set(xlabel="t", ylabel="|H(t) − H(0)|", yscale="log", title="Energy error")
    a1.legend(fontsize=7)
    fig.tight_layout()
    return fig


@_figure
def long_horizon_portrait(res, *, trajectory: int = 0):
    """Phase portrait, H(t) and log10 |H(t) − H(0)| over the whole rollout, first seed (paper Fig. 6)."""
    t = res["t_fig"]
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(11, 3.4))
    ref = res["states_ref"][:, trajectory]
    a1.plot(ref[:, 0], ref[:, 1], color="black", lw=2.5, alpha=0.4, label=LABELS["rk4_truth"])
    for k in ROLLOUTS:
        x = res.rollout(k).states[:, trajectory]
        e = res.rollout(k).energy_seeds[0, :, trajectory]
        a1.plot(x[:, 0], x[:, 1], color=COLORS[k], lw=0.7, label=LABELS[k])
        a2.plot(t, e, color=COLORS[k], lw=0.8)
        a3.plot(t[1:], np.log10(np.abs(e[1:] - e[0]) + 1e-18), color=COLORS[k], lw=0.6)
    a1.set(xlabel="q", ylabel="p", title="Phase space")
    a2.axhline(res["h0"][trajectory], color="black", ls="--", lw=1)
    a2.set(xlabel="t", ylabel="H(t)", title="True energy")
    a3.set(xlabel="t", ylabel="log10 |H(t) − H(0)|", title="Energy error", ylim=(-9, None))
    a1.legend(fontsize=7)
    fig.tight_layout()
    return fig


@_figure
def loss_curves(res, seed_index: int = 0):
    """Training and validation loss over the epochs, one panel per model (paper Fig. 4)."""
    kinds = [m.kind for m in res.config.models]
    fig, axes = plt.subplots(1, len(kinds), figsize=(8, 3.2), sharey=True)
    for ax, k, hist in zip(np.atleast_1d(axes), kinds, res["history"][:, seed_index], strict=False):
        ep = np.arange(1, len(hist) + 1)
        ax.plot(ep, hist[:, 0], color=COLORS[k], label="train")
        ax.plot(ep, hist[:, 1], color="black", lw=0.8, label="validation")
        best = int(np.argmin(hist[:, 1]))
        ax.plot(ep[best], hist[best, 1], "k*", ms=8, label=f"best (epoch {best + 1})")
        ax.set(yscale="log", xlabel="epoch", title=f"{LABELS[k]}, seed {res.config.seeds[seed_index]}")
        ax.legend(fontsize=7)
    np.atleast_1d(axes)[0].set_ylabel("derivative MSE")
    fig.tight_layout()
    return fig


@_figure
def short_horizon(res, *, t_max: float = 2.0, trajectories=(0, 1, 2)):
    """Rollouts to ``t_max`` of three test trajectories (first seed) against the RK4 reference (paper Fig. 5)."""
    t = res["t_fig"]
    n = int(np.searchsorted(t, t_max, side="right"))
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.6), sharey=True)
    for ax, k in zip(axes, ("mlp", "hnn"), strict=False):
        for j in trajectories:
            ref = res["states_ref"][:n, j]
            x = res.rollout(k).states[:n, j]
            ax.plot(ref[:, 0], ref[:, 1], color="black", lw=3, alpha=0.3)
            ax.plot(x[:, 0], x[:, 1], color=COLORS[k], lw=1)
            ax.plot(ref[0, 0], ref[0, 1], "ko", ms=3)
        ax.set(xlabel="q", title=f"{LABELS[k]} vs RK4 (grey), T = {t_max:g}")
    axes[0].set_ylabel("p")
    fig.tight_layout()
    return fig


@_figure
def hamiltonian_contours(res):
    """Mean-centred true H and learned Ĥ (first seed) on the grid, and their difference (paper Fig. 7)."""
    g = res["grid"]
    qq, pp = np.meshgrid(g, g, indexing="ij")
    h = 0.5 * pp ** 2 + 1 - np.cos(qq)
    h -= h.mean()
    hh = res["hhat_grid"]
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4))
    levels = np.linspace(h.min(), h.max(), 15)
    for ax, z, title in ((axes[0], h, "true H (mean-centred)"), (axes[1], hh, "learned Ĥ (mean-centred)")):
        cs = ax.contourf(qq, pp, z, levels=levels, cmap="viridis")
        ax.contour(qq, pp, h, levels=levels, colors="white", linewidths=0.5)
        ax.set(xlabel="q", ylabel="p", title=title, aspect="equal")
    fig.colorbar(cs, ax=axes[:2], shrink=0.85)
    d = axes[2].pcolormesh(qq, pp, hh - h, cmap="RdBu_r", shading="auto")
    axes[2].set(xlabel="q", title="Ĥ − H (white lines in the others: H)", aspect="equal")
    fig.colorbar(d, ax=axes[2], shrink=0.85)
    return fig


@_figure
def mixed_derivative(res):
    """∂²Ĥ/∂q∂p of the learned Hamiltonian (first seed); the true H has exactly 0 (paper §5)."""
    g = res["grid"]
    qq, pp = np.meshgrid(g, g, indexing="ij")
    m = res["mixed_grid"]
    v = np.abs(m).max()
    fig, ax = plt.subplots(figsize=(4.6, 3.8))
    c = ax.pcolormesh(qq, pp, m, cmap="RdBu_r", vmin=-v, vmax=v, shading="auto")
    fig.colorbar(c, ax=ax)
    ax.set(xlabel="q", ylabel="p", aspect="equal", title="∂²Ĥ/∂q∂p (true H: 0 everywhere)")
    fig.tight_layout()
    return fig


@_figure
def stratified_drift(res, horizon: float = 10.0):
    """Mean drift per H0 tercile at ``horizon`` for both models, error bars over seeds (paper §4.5)."""
    hs = list(res["horizons"])
    i = hs.index(horizon) if horizon in hs else len(hs) - 1
    fig, ax = plt.subplots(figsize=(5.5, 3.4))
    for off, k in ((-0.18, "mlp"), (0.18, "hnn")):
        per = np.array([res.rollout(k).drift[:, b, i].mean(1) for b in terciles(res["h0"])])  # (3, S)
        sd = per.std(1, ddof=1) if per.shape[1] > 1 else np.zeros(3)
        ax.bar(np.arange(3) + off, per.mean(1), width=0.36, yerr=sd, capsize=3, color=COLORS[k], label=LABELS[k])
    ax.set_xticks(range(3), ["low H0", "medium H0", "high H0"])
    ax.set(yscale="log", ylabel=f"max drift, T = {hs[i]:g}", title="Energy drift by initial-energy tercile")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


@_figure
def sample_efficiency(res):
    """Test derivative MSE vs training budget, log-log, mean ± std over seeds (paper Fig. 8)."""
    kinds = [m.kind for m in res.config.experiment.models]
    n = res["budgets"]
    fig, ax = plt.subplots(figsize=(5.2, 3.6))
    for m, k in enumerate(kinds):
        v = res["test_mse"][:, m]
        sd = v.std(1, ddof=1) if v.shape[1] > 1 else np.zeros(len(n))
        ax.errorbar(n, v.mean(1), yerr=sd, color=COLORS[k], marker="o", capsize=3, label=LABELS[k])
    ax.set(xscale="log", yscale="log", xlabel="training trajectories N_traj", ylabel="test derivative MSE",
           title="Sample efficiency")
    ax.set_xticks(n, [str(int(b)) for b in n])
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


@_figure
def kepler_orbit(res, trajectory: int = 0):
    """3D orbit of one test trajectory (first seed): truth, MLP, HNN, the central mass (paper Fig. 9a)."""
    fig = plt.figure(figsize=(5, 4.4))
    ax = fig.add_subplot(projection="3d")
    ax.plot(*res["states_ref"][:, trajectory, :3].T, color="black", lw=2, alpha=0.5, label=LABELS["rk4_truth"])
    for k in ("mlp", "hnn"):
        ax.plot(*res.rollout(k).states[:, trajectory, :3].T, color=COLORS[k], lw=1, label=LABELS[k])
    ax.scatter([0], [0], [0], color="gold", s=60, edgecolor="black", label="central mass")
    ax.set(xlabel="x", ylabel="y", zlabel="z", title=f"Orbit to T = {res['t_fig'][-1]:g}")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return fig


@_figure
def kepler_conservation(res, trajectory: int = 0):
    """|H(t) − H(0)| and ‖L(t) − L(0)‖ on a log scale for one test trajectory (paper Fig. 9b)."""
    t = res["t_fig"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(8.5, 3.2))
    for k in ("ref", "mlp", "hnn"):
        if k == "ref":
            e, L = res["energy_ref"][:, trajectory], res["L_ref"][:, trajectory]
        else:
            e, L = res.rollout(k).energy[:, trajectory], res.rollout(k).angular_momentum[:, trajectory]
        c, lab = (COLORS["rk4_truth"], LABELS["rk4_truth"]) if k == "ref" else (COLORS[k], LABELS[k])
        a1.plot(t[1:], np.abs(e[1:] - e[0]) + 1e-18, color=c, label=lab)
        a2.plot(t[1:], np.linalg.norm(L[1:] - L[0], axis=-1) + 1e-18, color=c)
    a1.set(yscale="log", xlabel="t", ylabel="|H(t) − H(0)|", title="Energy drift")
    a2.set(yscale="log", xlabel="t", ylabel="‖L(t) − L(0)‖", title="Angular-momentum drift")
    a1.legend(fontsize=7)
    fig.tight_layout()
    return fig


@_figure
def grid_curves(res):
    """Running mean drift vs time for every model x integrator cell (seed 0, mean over test
    trajectories); thick lines are symplectic maps of the model's Ĥ, medium ones Tao's
    (symplectic on the doubled phase space)."""
    t = res["t_fig"]
    fig, axes = plt.subplots(1, len(res["rows"]), figsize=(11, 3.4), sharey=True)
    styles = {"rk4": "-", "verlet": "--", "implicit_midpoint": ":", "tao": "-."}
    for ax, (r, rk) in zip(axes, enumerate(res["rows"]), strict=False):
        for c, ck in enumerate(res["cols"]):
            lw = 2.2 if res["symplectic"][r, c] else 1.6 if res["extended"][r, c] else 1.0
            ax.plot(t[1:], res["curve"][r, c, 1:], ls=styles[ck], lw=lw, label=METHOD[ck])
        ax.set(xscale="log", yscale="log", xlabel="t", title=MODEL[rk])
        ax.legend(fontsize=7)
    axes[0].set_ylabel("running max |H(t) − H(0)|")
    fig.tight_layout()
    return fig


@_figure
def poincare_sections(res):
    """Poincaré sections x = 0, px > 0 of the first test trajectory: truth and each model (seed 0)."""
    labels = [k for k in ("mlp", "hnn", "separable_hnn", "separable_hnn_verlet") if k in res.runs]
    names = {"mlp": "MLP + RK4", "hnn": "HNN + RK4", "separable_hnn": "separable + RK4",
             "separable_hnn_verlet": "separable + Verlet"}  # short: four panels side by side
    fig, axes = plt.subplots(1, len(labels) + 1, figsize=(2.6 * (len(labels) + 1), 2.9), sharex=True, sharey=True)
    ref = res["section_ref"]
    axes[0].plot(ref[:, 0], ref[:, 1], "k.", ms=3)
    axes[0].set(title="truth (RK4)", xlabel="y", ylabel="p_y")
    for ax, k in zip(axes[1:], labels, strict=False):
        s = res.rollout(k).section
        ax.plot(ref[:, 0], ref[:, 1], ".", color="0.8", ms=3)
        ax.plot(s[:, 0], s[:, 1], ".", color=COLORS[k], ms=3)
        ax.set(title=names[k], xlabel="y")
    fig.tight_layout()
    return fig


@_figure
def hh_drift(res):
    """Running max drift vs time on Hénon-Heiles, mean over test trajectories (seed 0)."""
    labels = [k for k in ("mlp", "hnn", "separable_hnn", "separable_hnn_verlet") if k in res.runs]
    t = res["t_fig"]
    fig, ax = plt.subplots(figsize=(6, 3.4))
    for k in labels:
        ax.plot(t[1:], nanmean(res.rollout(k).running_drift, 1)[1:], color=COLORS[k], label=k.replace("_", " "))
    ax.set(xscale="log", yscale="log", xlabel="t", ylabel="running max |H(t) − H(0)|",
           title="Hénon-Heiles: energy drift vs time (seed 0)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
