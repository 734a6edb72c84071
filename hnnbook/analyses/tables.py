"""Helpers every chapter analysis shares: per-seed means, horizon lookup, the divergence table,
paper columns and a bootstrap of per-seed ratios.

Conventions: mean ± sample std (ddof = 1) over seeds of the per-seed mean over the test
trajectories; ratios are ratios of means, as in the paper.
"""

from __future__ import annotations

import dataclasses
import functools
import warnings

import numpy as np

from hnnbook import kinds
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

    The resamples are those of ``scipy.stats.bootstrap`` (``paired=True``, ``method="percentile"``,
    a generator seeded by ``seed``: the row indices ``rng.integers(0, len, (n, len))``), drawn here
    and evaluated once per distinct row of indices (:func:`bootstrap_distribution`; at five seeds
    10,000 resamples hold about 3,000 distinct rows); the interval's ends are quantiles of the
    bootstrap distribution that skip a resample whose statistic is undefined (NaN), as a seed whose
    every orbit diverged makes it.
    """
    arrays = [np.asarray(a, dtype=float) for a in arrays]
    value = float(stat(*arrays))
    if len(arrays[0]) < 2:
        return Estimate.exact(value)
    dist = bootstrap_distribution(stat, *arrays, n=n, seed=seed)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a distribution all NaN has no quantile
        lo, hi = np.nanquantile(dist, [(1 - level) / 2, (1 + level) / 2])
    return Estimate(value, float(lo), float(hi))


def bootstrap_distribution(stat, *arrays, n: int = BOOT_N, seed: int = BOOT_SEED) -> np.ndarray:
    """The ``n`` values of ``stat`` on the paired bootstrap resamples of ``arrays`` (their first
    axis resampled together) that ``scipy.stats.bootstrap(arrays, stat, paired=True,
    vectorized=False, n_resamples=n, method="percentile", rng=np.random.default_rng(seed))``
    evaluates, in its order and to the bit (a test holds it to SciPy's), without SciPy's per-resample
    machinery: ``stat`` runs once per distinct row of indices, on the same gathered arrays.

    Raises:
        ValueError: the arrays differ in length along their first axis.
    """
    arrays = [np.asarray(a, dtype=float) for a in arrays]
    m = len(arrays[0])
    if any(len(a) != m for a in arrays):
        raise ValueError(f"arrays of lengths {[len(a) for a in arrays]} are invalid: a paired bootstrap needs one length")
    idx = np.random.default_rng(seed).integers(0, m, (n, m))
    rows, inverse = np.unique(idx, axis=0, return_inverse=True)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a resample may make the statistic undefined (NaN)
        values = np.array([stat(*(a[r] for a in arrays)) for r in rows], dtype=float)
    return values[inverse.reshape(-1)]


@functools.lru_cache(maxsize=64)
def _t_quantile(n: int, level: float) -> float:
    """Student's t quantile for a two-sided ``level`` interval with ``n - 1`` degrees of freedom
    (remembered: the coverage study asks for the same few thousands of times, and SciPy's ``ppf``
    costs ~0.3 ms a call)."""
    from scipy import stats

    return float(stats.t.ppf((1 + level) / 2, n - 1))


def mean_est(x, level: float = 0.95) -> Estimate:
    """The mean over seeds with its interval: Student's t with ``n - 1`` degrees of freedom on the
    log of the mean (delta-method standard error ``s / (sqrt(n) * mean)``), mapped back, for
    positive values; on the raw scale where a value is <= 0; the percentile bootstrap
    (:func:`boot`) where a value is not finite. Its coverage at five seeds is measured by
    :func:`coverage` (the statistics chapter shows it)."""
    x = np.asarray(x, dtype=float)
    n, m = len(x), float(np.mean(x)) if len(x) else float("nan")
    if n < 2 or np.all(x == x[0]):
        return Estimate.exact(m)
    if not np.all(np.isfinite(x)):
        return boot(np.mean, x, level=level)
    if np.all(x > 0):
        _, lo, hi = log_t_mean(x, level)
        return Estimate(m, float(lo), float(hi))
    q, s = _t_quantile(n, level), float(x.std(ddof=1))
    return Estimate(m, m - q * s / np.sqrt(n), m + q * s / np.sqrt(n))


def log_t_mean(x, level: float = 0.95) -> tuple:
    """:func:`mean_est`'s interval of positive values, for every row of ``x`` at once (the mean
    over the last axis): ``(mean, lo, hi)``, arrays of ``x``'s leading shape."""
    n = x.shape[-1]
    m, s = x.mean(-1), x.std(-1, ddof=1)
    half = _t_quantile(n, level) * s / (np.sqrt(n) * m)
    return m, m * np.exp(-half), m * np.exp(half)


def ratio_est(a, b, level: float = 0.95) -> Estimate:
    """The ratio of means ``mean(a) / mean(b)`` (the paper's ratio) with its interval, the seeds
    paired: Student's t with ``n - 1`` degrees of freedom on the log of the ratio, whose
    delta-method variance is ``(va/ma² + vb/mb² - 2 cov/(ma mb)) / n``, mapped back; the
    percentile bootstrap (:func:`boot`, seeds resampled in pairs) where a value is not finite or
    not positive. Its coverage at five seeds is measured by :func:`coverage`."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n = len(a)
    value = float(a.mean() / b.mean()) if n else float("nan")
    if n < 2 or (np.all(a == a[0]) and np.all(b == b[0])):
        return Estimate.exact(value)
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b)) and np.all(a > 0) and np.all(b > 0)):
        return boot(lambda x, y: x.mean() / y.mean(), a, b, level=level)
    _, lo, hi = log_t_ratio(a, b, level)
    return Estimate(value, float(lo), float(hi))


def log_t_ratio(a, b, level: float = 0.95) -> tuple:
    """:func:`ratio_est`'s interval of positive values, for every pair of rows of ``a`` and ``b``
    at once (seeds on the last axis): ``(ratio of means, lo, hi)``, arrays of the leading shape."""
    n = a.shape[-1]
    ma, mb = a.mean(-1), b.mean(-1)
    value = ma / mb
    da, db = a - ma[..., None], b - mb[..., None]
    vaa, vbb, vab = ((u * v).sum(-1) / (n - 1) for u, v in ((da, da), (db, db), (da, db)))
    var = np.maximum(vaa / ma**2 + vbb / mb**2 - 2 * vab / (ma * mb), 0.0) / n
    half = _t_quantile(n, level) * np.sqrt(var)
    return value, value * np.exp(-half), value * np.exp(half)


def coverage(cv: float, *, which: str = "ratio", method: str = "log-t", n: int = 5, reps: int = 2000,
             rho: float = 0.0, seed: int = 0, level: float = 0.95) -> float:
    """The fraction of ``reps`` simulated experiments of ``n`` seeds whose interval covers the
    truth: seeds drawn lognormal with coefficient of variation ``cv`` (a mean, ``which="mean"``, or
    the ratio of means of two such groups with log-correlation ``rho``, ``which="ratio"``, whose
    truth is 1). ``method``: ``"log-t"`` (:func:`mean_est`, :func:`ratio_est`, called as the book
    calls them) or ``"percentile"`` (the percentile bootstrap of :data:`BOOT_N` resamples the book
    used before, computed here in one vectorised pass with the same algorithm)."""
    rng = np.random.default_rng(seed)
    sigma = float(np.sqrt(np.log1p(cv**2)))
    z = rng.standard_normal((reps, n))
    a = np.exp(sigma * z)
    b = np.exp(sigma * (rho * z + np.sqrt(1 - rho**2) * rng.standard_normal((reps, n))))
    truth = float(np.exp(sigma**2 / 2)) if which == "mean" else 1.0
    if method == "log-t":
        # lognormal seeds are positive, finite and (almost surely) not all equal, so every
        # experiment takes mean_est's or ratio_est's log-t branch: its function, on all at once
        _, lo, hi = log_t_mean(a, level) if which == "mean" else log_t_ratio(a, b, level)
    elif method == "percentile":
        lo, hi = np.empty(reps), np.empty(reps)

        def resampled_means(x, idx):  # x[:, idx].mean(-1) seed by seed (its order of sums for n < 8), no 3-D gather
            return functools.reduce(np.add, (x[:, idx[:, j]] for j in range(1, n)), x[:, idx[:, 0]]) / n

        for start in range(0, reps, 100):  # 100 experiments x BOOT_N resamples at a time
            idx = rng.integers(0, n, size=(BOOT_N, n))
            sa = resampled_means(a[start:start + 100], idx)
            st = sa if which == "mean" else sa / resampled_means(b[start:start + 100], idx)
            lo[start:start + 100], hi[start:start + 100] = np.quantile(st, [(1 - level) / 2, (1 + level) / 2], axis=1)
    else:
        raise ValueError(f"method={method!r} is invalid: allowed 'log-t' or 'percentile'")
    return float(np.mean((lo <= truth) & (truth <= hi)))


def cv_est(x) -> Estimate:
    """σ/μ across seeds (ddof = 1) with its interval."""
    return boot(lambda v: v.std(ddof=1) / v.mean(), x)


def bootstrap_ratio(a: np.ndarray, b: np.ndarray, *, n: int = BOOT_N, seed: int = BOOT_SEED, level: float = 0.95):
    """Per-seed paired ratios ``a_s / b_s``: mean, and a percentile bootstrap CI of the mean
    (:func:`boot`, seeds resampled in pairs), as ``(mean, lo, hi)``."""
    e = boot(lambda x, y: (x / y).mean(), a, b, n=n, seed=seed, level=level)
    return e.value, e.lo, e.hi


def describe_model(kind: str, cfg, dim: int) -> str:
    """The architecture of ``cfg``'s model of ``kind`` in words (``"2→64→64→64→1"``)."""
    m = next(m for m in cfg.models if m.kind == kind)
    return kinds.get(kind).describe(m.sizes, dim)


def setup_values(cfg) -> dict:
    """The protocol, data and architecture facts a chapter's prose names, read from the experiment
    config ``cfg``, so that a reader who changes a setting gets prose that matches: ``seeds`` (how
    many), ``seed_first``, ``seed_last``, ``epochs``, ``lr``, ``batch``, ``trajectories``, ``split``
    (trajectories in train / validation / test, ``"70/15/15"``), ``n_test``, ``dt``, ``t_end``,
    ``horizon`` (the longest), every initial-condition setting of the system under its own name
    (``e_min`` and ``e_max``, the energies' range, for the systems drawn by energy), and for each model kind ``arch_<kind>`` (:func:`describe_model`) and
    ``params_<kind>`` (its parameter count, as text with thousands separators)."""
    from hnnbook import models, systems

    dim = systems.get(cfg.data.system).dim
    counts = cfg.data.split_counts
    out = {"seeds": len(cfg.seeds), "seed_first": min(cfg.seeds), "seed_last": max(cfg.seeds),
           "epochs": cfg.train.epochs, "lr": cfg.train.lr, "batch": cfg.train.batch_size,
           "trajectories": cfg.data.n_trajectories, "split": "/".join(map(str, counts)), "n_test": counts[2],
           "dt": cfg.data.dt, "t_end": cfg.data.t_end, "horizon": max(cfg.horizons)}
    out |= {k: val for k, val in dataclasses.asdict(cfg.data.ic).items() if k not in out}  # the system's settings
    for m in cfg.models:
        out[f"arch_{m.kind}"] = describe_model(m.kind, cfg, dim)
        out[f"params_{m.kind}"] = f"{models.count_parameters(models.build(m, dim, dt=cfg.data.dt)):,}"
    return out


def late_slopes(per_seed_drift, horizons, late) -> np.ndarray:
    """Least-squares slope of log(drift) against log(T) over the ``late`` horizons, one per seed
    (``(S, H)`` in, ``(S,)`` out)."""
    x = np.log(np.asarray(horizons, dtype=float)[late])
    return np.array([np.polyfit(x, np.log(row[late]), 1)[0] for row in per_seed_drift])


def late_slope(per_seed_drift, horizons, late) -> Estimate:
    """:func:`late_slopes` as a mean over seeds with its interval."""
    return mean_est(late_slopes(per_seed_drift, horizons, late))


def draw_values(draws, name: str, kind: str, j: int | None = None) -> np.ndarray:
    """One model's ``(draws, seeds)`` values of an ensemble's per-seed array ``name`` (``fresh_drift``
    at horizon index ``j``; ``fit_test_mse``, ``val_mse`` without one)."""
    a = np.asarray(draws[name])[:, list(draws["kinds"]).index(kind)]
    return a if j is None else a[..., j]


def draw_ratio(draws, name: str, j: int | None = None, a: str = "mlp", b: str = "hnn") -> Estimate:
    """The ratio of means A/B over an ensemble: each draw's mean over its seeds (NaN-aware), then
    :func:`ratio_est` over the draws, paired, so the interval covers what varies between draws (the
    data, the seeds within each, the orbits they are scored on)."""
    return ratio_est(nanmean(draw_values(draws, name, a, j), 1), nanmean(draw_values(draws, name, b, j), 1))


def draw_mean(draws, name: str, kind: str, j: int | None = None) -> Estimate:
    """One model's mean over an ensemble: each draw's mean over its seeds, then :func:`mean_est`
    over the draws."""
    return mean_est(nanmean(draw_values(draws, name, kind, j), 1))


def draw_seed_ratio(draws, name: str, j: int | None = None, a: str = "mlp", b: str = "hnn") -> Estimate:
    """The mean per-seed ratio A_s / B_s over an ensemble: each draw's mean over its seeds, then
    :func:`mean_est` over the draws."""
    return mean_est(nanmean(draw_values(draws, name, a, j) / draw_values(draws, name, b, j), 1))


def on_ensemble(claim, ours: Estimate, draws, where: str = "fresh"):
    """``claim`` judged again on the ensemble ``draws``: the same statement and paper value, our
    estimate ``ours``, the design ``"ensemble"``; ``where`` says what each model was scored on
    (``"fresh"``: its draw's fresh set; ``"test"``: its draw's own test split)."""
    d, s = np.asarray(draws["fit_test_mse"]).shape[:3:2]
    on = (f"{draws.config.fresh:,} fresh orbits per draw within its training energies" if where == "fresh"
          else "each draw's own test split")
    return dataclasses.replace(claim, ours=ours, design="ensemble",
                               quantity=f"{claim.quantity}, over {d} data draws × {s} seeds on {on} "
                                        "(interval over the draws)")


def beside(items, draws, estimates: dict, where: str = "fresh") -> tuple:
    """``items`` with, right after each item ``i`` of ``estimates``, its twin judged on the ensemble
    ``draws`` (:func:`on_ensemble`; ``estimates[i]()`` our estimate there); ``items`` alone when
    ``draws`` is None."""
    out = []
    for i, c in enumerate(items):
        out.append(c)
        if draws is not None and i in estimates:
            out.append(on_ensemble(c, estimates[i](), draws, where))
    return tuple(out)


def horizon_index(draws, t: float) -> int:
    """The index of horizon ``t`` in an ensemble's horizons (its last where ``t`` is not evaluated)."""
    hs = [float(h) for h in draws["horizons"]]
    return hs.index(t) if t in hs else len(hs) - 1


def design_values(items, names) -> dict:
    """Glue values of each claim judged on both designs (the pairs :func:`beside` made, in order,
    named by ``names``): ``<name>_paper`` and ``<name>_ensemble`` the two verdicts,
    ``<name>_ensemble_ours`` the ensemble's value with its interval."""
    pairs = [(a, b) for a, b in zip(items, items[1:], strict=False) if b.design == "ensemble" and a.design == "paper"]
    out = {}
    for name, (a, b) in zip(names, pairs, strict=False):
        out |= {f"{name}_paper": a.tier, f"{name}_ensemble": b.tier, f"{name}_ensemble_ours": b.ours_text}
    return out
