"""Pure metric functions on rollouts (numpy in, numpy out).

Paper: §4.3 (trajectory MSE, maximum energy drift), §4.1 (derivative MSE).
"""

from __future__ import annotations

import warnings

import numpy as np


def horizon_indices(horizons, dt: float) -> np.ndarray:
    """Step index of each horizon ``T`` (``T / dt``)."""
    return np.array([int(round(h / dt)) for h in horizons])


def trajectory_mse(pred: np.ndarray, ref: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Mean over t_n <= T of the squared error ``||x̂(t_n) - x(t_n)||²``, per trajectory and horizon.

    Args:
        pred, ref: states, shape ``(n_points, n_traj, 2*dim)``.
        idx: horizon step indices, shape ``(H,)``.

    Returns:
        Shape ``(n_traj, H)``.
    """
    se = ((pred - ref) ** 2).sum(-1)  # (n_points, n_traj)
    cum = np.cumsum(se, axis=0)
    return (cum[idx] / (idx[:, None] + 1)).T


def max_energy_drift(energy: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``max_{t <= T} |H(t) - H(0)|`` per trajectory and horizon.

    Args:
        energy: true energy along a rollout, shape ``(n_points, n_traj)``.
        idx: horizon step indices, shape ``(H,)``.

    Returns:
        Shape ``(n_traj, H)``.
    """
    drift = np.maximum.accumulate(np.abs(energy - energy[:1]), axis=0)
    return drift[idx].T


def nanmean(a, axis: int) -> np.ndarray:
    """Mean over the entries that are not NaN (diverged), NaN where all are, without a warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(a, axis=axis)


def running_drift(energy: np.ndarray) -> np.ndarray:
    """``max_{s <= t} |H(s) - H(0)|`` along the first axis; NaN from where H stops being finite."""
    with np.errstate(invalid="ignore"):
        run = max_energy_drift(energy, np.arange(len(energy))).T
    return np.where(np.isfinite(run), run, np.nan)


def mean_std(a: np.ndarray, axis: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Mean and sample standard deviation (ddof = 1, as for 5 seeds) along ``axis``."""
    a = np.asarray(a, dtype=float)
    n = a.shape[axis]
    return a.mean(axis), (a.std(axis, ddof=1) if n > 1 else np.zeros_like(a.mean(axis)))


def ratio_of_means(a: np.ndarray, b: np.ndarray, axis: int = 0) -> np.ndarray:
    """``mean(a) / mean(b)`` along ``axis`` (the paper's ratio)."""
    return np.asarray(a).mean(axis) / np.asarray(b).mean(axis)


def cv(a: np.ndarray, axis: int = 0) -> np.ndarray:
    """Coefficient of variation σ/μ across ``axis``."""
    m, s = mean_std(a, axis)
    return s / m


def divergence_index(states: np.ndarray, *, bound: float = 1e3, r_min: float | None = None) -> np.ndarray:
    """First step at which each rollout has diverged, or ``n_points`` if it never does.

    Diverged: a non-finite state, a state with ``max |x_i| > bound``, or (for a singular
    potential) a configuration closer than ``r_min`` to the origin.

    Args:
        states: shape ``(n_points, n_traj, 2*dim)``.

    Returns:
        Integer array of shape ``(n_traj,)``.
    """
    bad = ~np.isfinite(states).all(-1)
    with np.errstate(invalid="ignore"):
        bad |= np.abs(np.nan_to_num(states, nan=np.inf)).max(-1) > bound
        if r_min is not None:
            d = states.shape[-1] // 2
            bad |= np.linalg.norm(np.nan_to_num(states[..., :d], nan=0.0), axis=-1) < r_min
    first = np.where(bad.any(0), bad.argmax(0), states.shape[0])
    return first


def max_vector_drift(values: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``max_{t <= T} ||v(t) - v(0)||`` per trajectory and horizon, for ``values (n_points, n_traj, k)``."""
    d = np.linalg.norm(values - values[:1], axis=-1)
    return np.maximum.accumulate(d, axis=0)[idx].T


def mask_diverged(metric: np.ndarray, first: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """NaN where a trajectory had diverged at or before a horizon: ``metric (n_traj, H)``."""
    out = metric.astype(float).copy()
    out[first[:, None] <= idx[None, :]] = np.nan
    return out


def valid_time(pred: np.ndarray, ref: np.ndarray, threshold: float, dt: float) -> np.ndarray:
    """First time ``||x̂(t) - x(t)|| > threshold`` per trajectory (the whole span if never).

    Args:
        pred, ref: shape ``(n_points, n_traj, 2*dim)``.
    """
    err = np.linalg.norm(np.nan_to_num(pred - ref, nan=np.inf), axis=-1)
    over = err > threshold
    first = np.where(over.any(0), over.argmax(0), len(pred) - 1)
    return first * dt


def poincare_section(traj: np.ndarray) -> np.ndarray:
    """Crossings of x = 0 with px > 0 for a 2-DOF trajectory ``(n_points, 4)``, as (y, py) points
    (linear interpolation between the samples either side of each crossing)."""
    x = traj[:, 0]
    hit = (x[:-1] < 0) & (x[1:] >= 0) & (traj[:-1, 2] > 0)
    i = np.nonzero(hit)[0]
    w = (-x[i] / (x[i + 1] - x[i]))[:, None]
    pts = (1 - w) * traj[i] + w * traj[i + 1]
    return pts[:, [1, 3]]


def terciles(h0: np.ndarray) -> list[np.ndarray]:
    """Indices of the low, medium and high thirds of ``h0`` (sizes differ by at most one)."""
    return [np.sort(a) for a in np.array_split(np.argsort(h0, kind="stable"), 3)]
