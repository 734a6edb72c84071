"""Pure metric functions on rollouts (numpy in, numpy out).

Paper: §4.3 (trajectory MSE, maximum energy drift), §4.1 (derivative MSE).
"""

from __future__ import annotations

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
