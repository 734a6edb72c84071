"""Figures of the chapters on chaotic systems: Hénon-Heiles (chapter 12) and the double pendulum
with the Lyapunov exponents of every test orbit (chapter 14)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from hnnbook.metrics import nanmean
from hnnbook.names import (
    BAND,
    STYLE,
    model_with_method,
    run_with_method,
)
from hnnbook.plotting.common import DRIFT, WIDTH, _figure, _seed

_HH_RUNS = ("mlp", "hnn", "separable_hnn", "separable_hnn_verlet")


@_figure
def poincare_sections(res):
    """Poincaré sections x = 0, px > 0 of the first test trajectory: truth and each model (first seed)."""
    labels = [k for k in _HH_RUNS if k in res.runs]
    rows = 2 if len(labels) > 2 else 1
    cols = -(-(len(labels) + 1) // rows)
    fig, axes = plt.subplots(rows, cols, figsize=(WIDTH, 2.5 * rows), sharex=True, sharey=True)
    axes = np.atleast_1d(axes).ravel()
    ref = res["section_ref"]
    axes[0].plot(ref[:, 0], ref[:, 1], "k.", ms=3)
    axes[0].set(title="truth (RK4)")
    for ax, k in zip(axes[1:], labels, strict=False):
        s = res.rollout(k).section
        ax.plot(ref[:, 0], ref[:, 1], ".", color="0.8", ms=3)
        ax.plot(s[:, 0], s[:, 1], STYLE[k].marker, color=STYLE[k].color, ms=2.5, ls="none")
        ax.set(title=run_with_method(k).replace(" (diagnostic)", ""))
    for ax in axes[len(labels) + 1:]:
        ax.set_visible(False)
    for ax in axes[-cols:]:
        ax.set_xlabel("$y$")
    for ax in axes[::cols]:
        ax.set_ylabel("$p_y$")
    fig.suptitle(f"Poincaré sections $x = 0$, $p_x > 0$ (seed {_seed(res)}; grey: truth)", fontsize=10)
    fig.tight_layout()
    return fig


@_figure
def hh_drift(res):
    """Running max drift vs time on Hénon-Heiles, mean over test trajectories (first seed)."""
    labels = [k for k in _HH_RUNS if k in res.runs]
    t = res["t_fig"]
    fig, ax = plt.subplots(figsize=(WIDTH, 3.4))
    for j, k in enumerate(labels):  # markers, staggered, so curves that coincide stay distinguishable
        ax.plot(t[1:], nanmean(res.rollout(k).running_drift, 1)[1:], color=STYLE[k].color, ls=STYLE[k].ls,
                marker=STYLE[k].marker, ms=4, markevery=(0.025 * j, 0.1), label=run_with_method(k))
    ax.set(xscale="log", yscale="log", xlabel="$t$", ylabel=DRIFT,
           title=f"Hénon-Heiles: energy drift vs time (seed {_seed(res)})")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


#: The double-pendulum runs the drift figure draws (the MLP under RK4 for scale).
_DP_RUNS = ("mlp_rk4", "hnn_rk4", "hnn_implicit_midpoint", "hnn_tao", "separable_hnn_rk4", "separable_hnn_verlet")
_DP_STYLE = {"mlp_rk4": ("#D55E00", "--", "s"), "hnn_rk4": ("#0072B2", "-", "o"),
             "hnn_implicit_midpoint": ("#CC79A7", ":", "^"), "hnn_tao": ("#E69F00", "-.", "v"),
             "separable_hnn_rk4": ("#009E73", "-", "D"), "separable_hnn_verlet": ("#56B4E9", "--", "P")}


@_figure
def double_pendulum_drift(res):
    """Running maximum energy drift vs time on the double pendulum, one panel per band (first seed,
    mean over the test orbits): the generic HNN under RK4, implicit midpoint and Tao, the separable
    HNN under RK4 and Verlet, the MLP for scale. Markers, staggered, tell coinciding curves apart."""
    labels = [str(b) for b in res["labels"]]
    t = res["t_fig"]
    fig, axes = plt.subplots(1, len(labels), figsize=(WIDTH, 3.4), sharey=True)
    for ax, band in zip(np.atleast_1d(axes), labels, strict=False):
        for j, r in enumerate(_DP_RUNS):
            c, ls, mk = _DP_STYLE[r]
            ax.plot(t[1:], res[f"{band}__curve_{r}"][1:], color=c, ls=ls, marker=mk, ms=4,
                    markevery=(0.02 * j, 0.12), label=model_with_method(r))
        ax.set(xscale="log", yscale="log", xlabel="$t$", title=f"{band} band")
    np.atleast_1d(axes)[0].set_ylabel(DRIFT)
    fig.legend(*np.atleast_1d(axes)[0].get_legend_handles_labels(), loc="lower center", ncol=3, frameon=False,
               fontsize=8)
    fig.suptitle(f"Double pendulum: energy drift vs time (seed {_seed(res)})", fontsize=10)
    fig.tight_layout(rect=(0, 0.16, 1, 1))
    return fig


@_figure
def lyapunov_exponents(chaos):
    """Each test orbit's maximal Lyapunov exponent λ(T) against its energy, one panel per system;
    filled markers: chaotic by the book's classification, open: regular."""
    labels = [str(b) for b in chaos["labels"]]
    systems = {"double pendulum": [b for b in labels if b.startswith("double")],
               "Hénon-Heiles": [b for b in labels if b.startswith("henon")]}
    colors = ("#0072B2", "#D55E00")
    fig, axes = plt.subplots(1, 2, figsize=(WIDTH, 3.2))
    for ax, (system, bands) in zip(axes, systems.items(), strict=True):
        for k, b in enumerate(bands):
            lam, ch, h0 = chaos[f"lyapunov_{b}"], chaos[f"chaotic_{b}"].astype(bool), chaos[f"h0_{b}"]
            ax.plot(h0[ch], lam[ch], "o", color=colors[k], ms=5, label=f"{BAND[b]} (chaotic)")
            ax.plot(h0[~ch], lam[~ch], "o", mfc="none", color=colors[k], ms=5, label=f"{BAND[b]} (regular)")
        ax.set(yscale="log", xlabel="$H_0$", title=system)
        ax.legend(fontsize=7)
    axes[0].set_ylabel(rf"$\lambda(T = {float(chaos['t_max']):g})$")
    fig.tight_layout()
    return fig
