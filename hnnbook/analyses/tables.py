"""Helpers every chapter analysis shares: per-seed means, horizon lookup, the divergence table,
paper columns and a bootstrap of per-seed ratios.

Conventions: mean ± sample std (ddof = 1) over seeds of the per-seed mean over the test
trajectories; ratios are ratios of means, as in the paper.
"""

from __future__ import annotations

import numpy as np

from hnnbook.book import Estimate, Table, reported
from hnnbook.metrics import nanmean


def per_seed(values: np.ndarray) -> np.ndarray:
    """Per-seed mean over the test trajectories that had not diverged: ``(S, N, H) -> (S, H)``
    (NaN only where every trajectory of a seed had; :func:`divergence_table` counts them)."""
    return nanmean(values, 1)


def early_index(horizons, t: float = 5.0) -> int:
    """The horizon a bounded-drift check compares the last one against: ``t`` (the paper's
    T = 5) where it is evaluated and shorter than the last horizon, else the first."""
    hs = [float(h) for h in horizons]
    return hs.index(t) if t in hs and hs[-1] > t else 0


def divergence_table(res, labels: dict[str, str], criterion: str) -> Table:
    """Rollouts that diverged, per run: how many of all seeds x test trajectories, and the earliest time."""
    rows = []
    for k, label in labels.items():
        t = res.rollout(k).diverged
        hit = np.isfinite(t)
        rows.append((label, str(t.size), str(int(hit.sum())), f"{np.min(t):g}" if hit.any() else "—"))
    return Table(("rollout", "rollouts", "diverged by the last horizon", "earliest divergence time"), tuple(rows),
                 f"Diverged rollouts ({criterion}), excluded from the means from that time on")


def paper_at(table: dict, key: str, horizons, h: float, fmt=lambda v: reported(*v)) -> str:
    """The paper's value of ``table[key]`` at horizon ``h`` (``—`` where the paper has none)."""
    hs = [float(x) for x in horizons]
    return fmt(table[key][hs.index(float(h))]) if float(h) in hs else "—"


def kind_index(cfg, kind: str) -> int:
    """Row of model ``kind`` in arrays ordered like ``cfg.models``."""
    return [m.kind for m in cfg.models].index(kind)


#: Bootstrap resamples of every interval, and the generator's seed (intervals are reproducible).
BOOT_N, BOOT_SEED = 10_000, 0


def boot(stat, *arrays, n: int = BOOT_N, seed: int = BOOT_SEED, level: float = 0.95) -> Estimate:
    """``stat(*arrays)`` with a percentile bootstrap interval, resampling the first axis (the
    seeds, or the orbits of one seed) of every array together, with replacement.

    The resampling is ``scipy.stats.bootstrap`` (``paired=True``, ``method="percentile"``, a
    generator seeded by ``seed``); the interval's ends are quantiles of its bootstrap distribution
    that skip a resample whose statistic is undefined (NaN), as a seed whose every orbit diverged
    makes it.
    """
    import warnings

    from scipy import stats

    arrays = [np.asarray(a, dtype=float) for a in arrays]
    value = float(stat(*arrays))
    if len(arrays[0]) < 2:
        return Estimate.exact(value)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # every resample alike (an exact quantity) is an interval of width 0
        res = stats.bootstrap(arrays, stat, paired=True, vectorized=False, n_resamples=n, confidence_level=level,
                              method="percentile", rng=np.random.default_rng(seed))
    lo, hi = np.nanquantile(res.bootstrap_distribution, [(1 - level) / 2, (1 + level) / 2])
    return Estimate(value, float(lo), float(hi))


def mean_est(x) -> Estimate:
    """The mean over seeds with its interval."""
    return boot(np.mean, x)


def ratio_est(a, b) -> Estimate:
    """The ratio of means ``mean(a) / mean(b)`` (the paper's ratio) with its interval, seeds
    resampled in pairs."""
    return boot(lambda x, y: x.mean() / y.mean(), a, b)


def cv_est(x) -> Estimate:
    """σ/μ across seeds (ddof = 1) with its interval."""
    return boot(lambda v: v.std(ddof=1) / v.mean(), x)


def bootstrap_ratio(a: np.ndarray, b: np.ndarray, *, n: int = BOOT_N, seed: int = BOOT_SEED, level: float = 0.95):
    """Per-seed paired ratios ``a_s / b_s``: mean, and a percentile bootstrap CI of the mean
    (:func:`boot`, seeds resampled in pairs), as ``(mean, lo, hi)``."""
    e = boot(lambda x, y: (x / y).mean(), a, b, n=n, seed=seed, level=level)
    return e.value, e.lo, e.hi
