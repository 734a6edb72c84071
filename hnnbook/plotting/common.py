"""What every figure shares: the page width, the drift label, closing a figure in pyplot, the
seed a title names, and points with error bars over seeds."""

from __future__ import annotations

import functools

import matplotlib.pyplot as plt
import numpy as np

from hnnbook.names import (
    STYLE,
)

#: Figure width in inches: the book's text column (about 690 px) at 96 px per inch.
WIDTH = 7.2
DRIFT = r"$\max_{s \leq t}\,|H(s) - H(0)|$"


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


def _seed(res, index: int = 0) -> int:
    """The training seed at ``index`` of the result's config (the tables' seed numbers)."""
    cfg = res.config
    for inner in ("experiment", "main"):  # sweeps and grids wrap an experiment's config
        cfg = getattr(cfg, inner, cfg)
    cfg = cfg.bands[0] if hasattr(cfg, "bands") else cfg  # bands share their seeds
    return cfg.seeds[index]


def _points(ax, x, per_seed, run, *, offset=0.0, label=True):
    """Mean ± 1 std over seeds as a point with error bars, the seeds as small dots beside it."""
    per_seed = np.asarray(per_seed, dtype=float)
    m = np.nanmean(per_seed)
    s = np.nanstd(per_seed, ddof=1) if np.isfinite(per_seed).sum() > 1 else 0.0
    lo = min(s, m * 0.999) if m > 0 else s  # a log axis cannot show a bar below zero
    ax.errorbar(x + offset, m, yerr=[[lo], [s]], color=STYLE[run].color, marker=STYLE[run].marker, ms=6, capsize=4,
                ls="none", label=STYLE[run].label if label else None)
    ax.plot(np.full(len(per_seed), x + offset + 0.12), per_seed, ".", color=STYLE[run].color, ms=3.5, alpha=0.6)
