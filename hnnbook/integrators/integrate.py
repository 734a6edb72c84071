"""The fixed-step rollout loop shared by every method (see :mod:`hnnbook.integrators`)."""

from __future__ import annotations

import torch


def integrate(dynamics, x0: torch.Tensor, *, dt: float, n_steps: int, method) -> torch.Tensor:
    """Roll ``dynamics`` out from ``x0`` with a fixed step.

    Args:
        dynamics: object with ``vector_field(x)`` and ``separable`` (a system or a model).
        x0: initial states, shape ``(batch, 2*dim)``, float64.
        dt: step size (> 0).
        n_steps: number of steps (>= 0).
        method: an integrator instance, e.g. ``hnnbook.integrators.RK4_METHOD``.

    Returns:
        Trajectory of shape ``(n_steps + 1, batch, 2*dim)``; row 0 is ``x0``.

    Raises:
        ValueError: on a bad step, or a separable-only method asked to integrate a
            non-separable dynamics (use ``VERLET_DIAGNOSTIC`` for the paper's diagnostic).
    """
    if not dt > 0:
        raise ValueError(f"dt={dt!r} is invalid: allowed a number > 0")
    if isinstance(n_steps, bool) or not isinstance(n_steps, int) or n_steps < 0:
        raise ValueError(f"n_steps={n_steps!r} is invalid: allowed an integer >= 0")
    if x0.dtype != torch.float64:
        raise ValueError(f"x0.dtype={x0.dtype} is invalid: allowed torch.float64 (the physics path is float64)")
    if method.needs_separable and not getattr(dynamics, "separable", False):
        raise ValueError(
            f"{method.name} needs a separable Hamiltonian H = T(p) + V(q), and {type(dynamics).__name__} "
            "is not separable; for the paper's §5 diagnostic on a generic Ĥ use "
            "hnnbook.integrators.VERLET_DIAGNOSTIC")
    out = torch.empty((n_steps + 1, *x0.shape), dtype=x0.dtype)
    out[0] = x0
    x = x0
    with torch.no_grad():
        for n in range(n_steps):
            x = method.step(dynamics.vector_field, x, dt)
            out[n + 1] = x
    return out
