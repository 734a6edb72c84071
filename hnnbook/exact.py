"""Exact solutions, to measure the error of the RK4 reference trajectories themselves.

Pendulum (libration, H0 < 2): with m = k² = H0 / 2,
    q(t) = 2 arcsin(k sn(t + u0 | m)),  p(t) = 2k cn(t + u0 | m),
where sn(u0) = sin(q0/2)/k and cn(u0) = p0/(2k) fix the phase (Jacobi elliptic functions,
``scipy.special.ellipj``). Kepler (bound orbits): Lagrange's f and g functions with the
eccentric-anomaly difference ΔE solved from Kepler's equation by Newton's method.

Paper: §2 says the RK4 reference drifts ~1e-11 over T = 100 "without checking against an exact
solution"; this module checks it.
"""

from __future__ import annotations

import numpy as np
from scipy import special

from hnnbook.systems.pendulum import energy as pendulum_energy


def pendulum(x0: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Exact pendulum states for librating initial conditions.

    Args:
        x0: shape ``(n, 2)`` with H0 < 2 (and not the rest point).
        t: times, shape ``(T,)``.

    Returns:
        Shape ``(T, n, 2)``.
    """
    q0, p0 = x0[:, 0], x0[:, 1]
    h0 = pendulum_energy(q0, p0)
    if np.any(h0 >= 2) or np.any(h0 <= 0):
        raise ValueError("exact.pendulum needs librating initial conditions, 0 < H0 < 2")
    m = h0 / 2.0
    k = np.sqrt(m)
    s = np.clip(np.sin(q0 / 2.0) / k, -1.0, 1.0)
    u0 = special.ellipkinc(np.arcsin(s), m)
    kk = special.ellipk(m)
    u0 = np.where(p0 >= 0, u0, 2.0 * kk - u0)  # cn(u0) has the sign of p0
    sn, cn, _, _ = special.ellipj(t[:, None] + u0[None, :], m[None, :])
    return np.stack([2.0 * np.arcsin(k * sn), 2.0 * k * cn], axis=-1)


def kepler(x0: np.ndarray, t: np.ndarray, *, tol: float = 1e-15, max_iter: int = 50) -> np.ndarray:
    """Exact Kepler states (μ = 1) for bound initial conditions.

    Args:
        x0: shape ``(n, 6)`` = (q, p) with negative energy.
        t: times, shape ``(T,)``.

    Returns:
        Shape ``(T, n, 6)``.
    """
    q0, p0 = x0[:, :3], x0[:, 3:]
    r0 = np.linalg.norm(q0, axis=1)
    v2 = (p0 ** 2).sum(1)
    a = 1.0 / (2.0 / r0 - v2)
    if np.any(a <= 0):
        raise ValueError("exact.kepler needs bound orbits (negative energy)")
    sigma = (q0 * p0).sum(1)
    sa = np.sqrt(a)
    n = a ** -1.5
    c0, s0 = 1.0 - r0 / a, sigma / sa  # e cos E0, e sin E0
    M = n[None, :] * t[:, None]
    dE = M.copy()
    for _ in range(max_iter):
        f = dE - c0 * np.sin(dE) + s0 * (1.0 - np.cos(dE)) - M
        fp = 1.0 - c0 * np.cos(dE) + s0 * np.sin(dE)
        step = f / fp
        dE -= step
        if np.abs(step).max() < tol:
            break
    r = a + (r0 - a) * np.cos(dE) + sigma * sa * np.sin(dE)
    F = 1.0 - a / r0 * (1.0 - np.cos(dE))
    G = t[:, None] - a ** 1.5 * (dE - np.sin(dE))
    Fd = -sa / (r * r0) * np.sin(dE)
    Gd = 1.0 - a / r * (1.0 - np.cos(dE))
    q = F[..., None] * q0 + G[..., None] * p0
    p = Fd[..., None] * q0 + Gd[..., None] * p0
    return np.concatenate([q, p], axis=-1)
