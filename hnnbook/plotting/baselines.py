"""The figure of the baselines chapter (chapter 15): energy drift against time for every model."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from hnnbook.names import MODEL, ROLLOUT, STYLE
from hnnbook.plotting.common import DRIFT, WIDTH, _figure


@_figure
def baselines_drift(res):
    """Running maximum energy drift against time, the median over seeds of each seed's mean over the
    test orbits, with the seeds' range shaded; every model of the result, log-log."""
    t = res["t_fig"]
    fig, ax = plt.subplots(figsize=(WIDTH, 3.8))
    for j, k in enumerate(str(x) for x in res["kinds"]):
        curves = res[f"curve_{k}"][:, 1:]
        with np.errstate(all="ignore"):
            mid = np.nanmedian(curves, 0)
            lo, hi = np.nanmin(curves, 0), np.nanmax(curves, 0)
        ax.fill_between(t[1:], lo, hi, color=STYLE[k].color, alpha=0.12, lw=0)
        ax.plot(t[1:], mid, color=STYLE[k].color, ls=STYLE[k].ls, marker=STYLE[k].marker, ms=4, markevery=(0.02 * j, 0.12),
                label=f"{MODEL[k]} ({ROLLOUT[k].replace('its learned map', 'own map')})")
    ax.set(xscale="log", yscale="log", xlabel="$t$", ylabel=DRIFT,
           title=f"{res.config.name.removeprefix('baselines_').replace('_', ' ').capitalize()}: energy drift vs time, median over "
                 f"{res['curve_hnn'].shape[0]} seeds (band: their range)")
    # below the axes, where it covers no curve
    ax.legend(fontsize=8, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.2), frameon=False)
    fig.tight_layout()
    return fig
