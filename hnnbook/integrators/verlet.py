"""Velocity (Störmer-) Verlet.

For a separable H = T(p) + V(q) it is the symplectic, second-order splitting

    p_{n+1/2} = p_n - dt/2 ∇V(q_n),  q_{n+1} = q_n + dt ∇T(p_{n+1/2}),
    p_{n+1}   = p_{n+1/2} - dt/2 ∇V(q_{n+1}).

Written through the generic field contract, ``-∇V(q)`` is the p-part of ``f(q, p)`` and
``∇T(p)`` its q-part; this costs three field evaluations per step. Applied to a generic,
non-separable Ĥ the same update is still explicit and second order, but it is no longer
symplectic for Ĥ: that use is the paper's §5 *diagnostic* and needs ``diagnostic=True``.

Paper: §3.4 (diagnostic rollout), §5 (equations 8-10).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from hnnbook.integrators.integrate import Method


@dataclass(frozen=True)
class VelocityVerlet(Method):
    """Velocity Verlet; ``diagnostic=True`` lifts the separability requirement (paper §5)."""

    diagnostic: bool = False
    order: int = 2
    evals_per_step: int = 3
    rows_independent = True

    @property
    def name(self) -> str:
        return "velocity Verlet (diagnostic)" if self.diagnostic else "velocity Verlet"

    @property
    def symplectic(self) -> bool:
        """Symplectic only when the dynamics is separable, which the non-diagnostic form requires."""
        return not self.diagnostic

    @property
    def needs_separable(self) -> bool:
        return not self.diagnostic

    @staticmethod
    def step(f, x, dt: float):
        """One step ``x_n -> x_{n+1}`` and its 3 field evaluations; ``x`` holds ``(q, p)`` halves on the last axis."""
        d = x.shape[-1] // 2
        q, p = x[..., :d], x[..., d:]
        p_half = p + (0.5 * dt) * f(x)[..., d:]
        q_new = q + dt * f(torch.cat([q, p_half], dim=-1))[..., :d]
        x_mid = torch.cat([q_new, p_half], dim=-1)
        p_new = p_half + (0.5 * dt) * f(x_mid)[..., d:]
        return torch.cat([q_new, p_new], dim=-1), 3
