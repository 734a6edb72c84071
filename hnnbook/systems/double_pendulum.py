"""The planar double pendulum with unit masses, unit lengths and g = 1 (paper §7, future work (c)-(d)).

    H(q, p) = (p1² + 2 p2² − 2 p1 p2 cos(q1 − q2)) / (2 (1 + sin²(q1 − q2))) − 2 cos q1 − cos q2

with ``q1`` the upper arm's angle from the downward vertical and ``q2`` the lower arm's. The
kinetic term depends on ``q`` (through q1 − q2), so H is *not separable*: T(p) + V(q) models and
Verlet's guarantee do not fit it, which is what makes it the test of architecture–integrator
compatibility. It is integrable only near the bottom (small oscillations) and largely chaotic at
higher energies; the book measures which (:mod:`hnnbook.lyapunov`).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import torch

from hnnbook import validate as v
from hnnbook.systems.base import System, register


@dataclass(frozen=True, kw_only=True)
class DoublePendulumIC:
    """Energies from U[e_min, e_max] above the ground energy −3 (both arms hanging down)."""

    e_min: float = -2.5
    e_max: float = -2.0

    def __post_init__(self):
        for name in ("e_min", "e_max"):
            e = getattr(self, name)
            if not (v.finite(e) and e > -3):
                v.fail("DoublePendulumIC", name, e, "a finite energy > -3 (the double pendulum's ground energy)")
        if self.e_max < self.e_min:
            v.fail("DoublePendulumIC", "e_max", self.e_max, f"an energy >= e_min={self.e_min}")


def _kinetic_parts(q, p):
    """``(N, D, s, c)`` with T = N / (2 D): N = p1² + 2p2² − 2p1p2 cos Δ, D = 1 + sin² Δ, Δ = q1 − q2."""
    delta = q[..., 0] - q[..., 1]
    s, c = torch.sin(delta), torch.cos(delta)
    p1, p2 = p[..., 0], p[..., 1]
    return p1 * p1 + 2.0 * p2 * p2 - 2.0 * p1 * p2 * c, 1.0 + s * s, s, c


@register
@dataclass(frozen=True)
class DoublePendulum(System):
    """State ``x = (q1, q2, p1, p2)`` of shape ``(batch, 4)``."""

    name: str = "double_pendulum"
    dim: int = 2
    separable: bool = False
    #: No singular potential: a rollout diverges only by leaving every bound.
    divergence_radius = None
    IC = DoublePendulumIC
    #: Stored as ``dp_e_min`` / ``dp_e_max`` (the flat config held Hénon-Heiles' ``e_min`` beside them).
    ic_names = MappingProxyType({"e_min": "dp_e_min", "e_max": "dp_e_max"})

    @staticmethod
    def potential(q: torch.Tensor) -> torch.Tensor:
        return -2.0 * torch.cos(q[..., 0]) - torch.cos(q[..., 1])

    def hamiltonian(self, x: torch.Tensor) -> torch.Tensor:
        q, p = x[..., :2], x[..., 2:]
        n, d, _, _ = _kinetic_parts(q, p)
        return n / (2.0 * d) + self.potential(q)

    def vector_field(self, x: torch.Tensor) -> torch.Tensor:
        """Hamilton's equations in closed form (``tests/test_systems.py`` checks them against autograd)."""
        q, p = x[..., :2], x[..., 2:]
        p1, p2 = p[..., 0], p[..., 1]
        n, d, s, c = _kinetic_parts(q, p)
        dq1 = (p1 - p2 * c) / d
        dq2 = (2.0 * p2 - p1 * c) / d
        dt_ddelta = p1 * p2 * s / d - n * s * c / (d * d)  # ∂T/∂(q1 − q2)
        dp1 = -dt_ddelta - 2.0 * torch.sin(q[..., 0])
        dp2 = dt_ddelta - torch.sin(q[..., 1])
        return torch.stack([dq1, dq2, dp1, dp2], dim=-1)

    def sample_initial_conditions(self, n: int, rng: np.random.Generator,
                                  ic: DoublePendulumIC | None = None) -> np.ndarray:
        """Initial conditions with energy ``E ~ U[e_min, e_max]``: angles uniform over
        [−π, π]² where V(q) < E (by rejection), the momentum in a uniformly random direction u,
        scaled so that H = E exactly (T is quadratic in p: T(q, s u) = s² T(q, u)).

        ``ic`` (:class:`DoublePendulumIC`) is validated on construction: ``−3 <
        e_min <= e_max``.
        """
        ic = ic or DoublePendulumIC()
        energy = rng.uniform(ic.e_min, ic.e_max, size=n)
        q = np.empty((n, 2))
        for i, e in enumerate(energy):
            while True:
                a = rng.uniform(-np.pi, np.pi, size=2)
                if -2.0 * np.cos(a[0]) - np.cos(a[1]) < e:
                    q[i] = a
                    break
        angle = rng.uniform(0.0, 2.0 * np.pi, size=n)
        u = np.stack([np.cos(angle), np.sin(angle)], axis=1)
        delta = q[:, 0] - q[:, 1]
        t_u = (u[:, 0] ** 2 + 2 * u[:, 1] ** 2 - 2 * u[:, 0] * u[:, 1] * np.cos(delta)) / (2 * (1 + np.sin(delta) ** 2))
        v = -2.0 * np.cos(q[:, 0]) - np.cos(q[:, 1])
        return np.concatenate([q, np.sqrt((energy - v) / t_u)[:, None] * u], axis=1)
