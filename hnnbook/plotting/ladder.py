"""The figure of the ladder chapter (chapter 16): each rung's error against the HNN's, per system."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from hnnbook import systems
from hnnbook.metrics import nanmean
from hnnbook.names import MODEL, STYLE
from hnnbook.plotting.common import WIDTH, _figure

#: The rungs in the ladder's order (no structure → the full Hamiltonian one).
RUNGS = ("mlp", "second_order", "newtonian", "separable_hnn", "hnn")


@_figure
def ladder_ratios(results: dict):
    """Per system (a column) and metric (a row: energy drift, trajectory MSE at the longest horizon),
    each rung's seeds as dots, seed ``s``'s mean over the test orbits divided by the HNN's mean over
    seeds, and the ratio of means as a bar; 1 is the HNN, log scale; every rung rolled out by RK4."""
    fig, axes = plt.subplots(2, len(results), figsize=(WIDTH, 5.2), sharey="row", squeeze=False)
    for col, res in enumerate(results.values()):
        for row, (metric, label) in enumerate((("drift", "energy drift / HNN's"), ("mse", "traj. MSE / HNN's"))):
            ax = axes[row, col]
            hnn = float(np.nanmean(nanmean(res[f"{metric}_hnn"], 1)[:, -1]))
            for x, k in enumerate(RUNGS):
                seeds = nanmean(res[f"{metric}_{k}"], 1)[:, -1] / hnn
                ax.bar(x, float(np.nanmean(seeds)), color=STYLE[k].color, alpha=0.35, width=0.7)
                ax.plot(np.full(len(seeds), x), seeds, STYLE[k].marker, color=STYLE[k].color, ms=4, ls="none")
            ax.axhline(1.0, color="0.4", lw=0.8, ls=":")
            ax.set(yscale="log", xticks=range(len(RUNGS)))
            ax.set_xticklabels([MODEL[k].replace(" net", "").replace("separable ", "sep. ") for k in RUNGS] if row else [],
                               rotation=35, ha="right", fontsize=8)
            if col == 0:
                ax.set_ylabel(label)
            if row == 0:
                name = systems.get(res.config.data.system).label
                ax.set_title(f"{name[0].upper() + name[1:]}, T = {float(res['horizons'][-1]):g}", fontsize=9)
    fig.tight_layout()
    return fig
