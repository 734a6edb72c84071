"""The Kepler two-body problem in 3D, H(q, p) = ||p||²/2 - 1/||q||, with q, p in R³.

Conserved: the energy and the angular-momentum vector L = q x p (four scalars).

Paper: §6 (equation 11, "Setup": near-circular initial conditions).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from hnnbook import validate as v
from hnnbook.systems.base import SeparableSystem, register

#: sqrt(2) - 1: a larger relative speed perturbation can reach the escape speed.
MAX_SPEED_PERTURBATION = math.sqrt(2) - 1

#: A Kepler rollout closer than this to the origin (or with a coordinate beyond 1e3) has diverged:
#: the divergence radius every Kepler evaluation uses (chapters 09 and 15).
R_MIN = 0.05


@dataclass(frozen=True, kw_only=True)
class KeplerIC:
    """Radii from U[r_min, r_max], speed the circular speed times 1 ± ``speed_perturbation``."""

    r_min: float = 0.9
    r_max: float = 1.4
    speed_perturbation: float = 0.25

    def __post_init__(self):
        if not (v.finite(self.r_min) and self.r_min > 0):
            v.fail("KeplerIC", "r_min", self.r_min, "a finite radius > 0 (the potential is singular at r = 0)")
        if not (v.finite(self.r_max) and self.r_max >= self.r_min):
            v.fail("KeplerIC", "r_max", self.r_max, f"a finite radius >= r_min={self.r_min}")
        if not (v.finite(self.speed_perturbation) and 0 <= self.speed_perturbation < MAX_SPEED_PERTURBATION):
            v.fail("KeplerIC", "speed_perturbation", self.speed_perturbation,
                   f"0 <= value < {MAX_SPEED_PERTURBATION:.4f} (sqrt(2) - 1: beyond it an orbit can escape)")


@register
@dataclass(frozen=True)
class Kepler(SeparableSystem):
    """Reduced mass and gravitational constant 1; state ``x = (q, p)`` of shape ``(batch, 6)``."""

    name: str = "kepler"
    dim: int = 3
    divergence_radius = R_MIN
    IC = KeplerIC
    label = "Kepler"

    @staticmethod
    def potential(q: torch.Tensor) -> torch.Tensor:
        return -1.0 / q.norm(dim=-1)

    @staticmethod
    def grad_potential(q: torch.Tensor) -> torch.Tensor:
        """∂V/∂q = q / ||q||³."""
        r = q.norm(dim=-1, keepdim=True)
        return q / r ** 3

    @staticmethod
    def angular_momentum(x: torch.Tensor) -> torch.Tensor:
        """L = q x p, shape ``(..., 3)``."""
        return torch.linalg.cross(x[..., :3], x[..., 3:], dim=-1)

    def sample_initial_conditions(self, n: int, rng: np.random.Generator, ic: KeplerIC | None = None) -> np.ndarray:
        """Near-circular initial conditions (paper §6 "Setup").

        ``q0`` is uniform on the sphere of radius ``r0 ~ U[r_min, r_max]``; ``p0`` is perpendicular
        to ``q0`` in a uniformly random tangent direction, with speed ``sqrt(1/r0) (1 + u)``,
        ``u ~ U[-speed_perturbation, speed_perturbation]``; every orbit is bound.

        Returns:
            Array of shape ``(n, 6)``, float64.

        ``ic`` (:class:`KeplerIC`) is validated on construction: bound orbits only.
        """
        ic = ic or KeplerIC()
        r_min, r_max, speed_perturbation = ic.r_min, ic.r_max, ic.speed_perturbation
        r0 = rng.uniform(r_min, r_max, size=n)
        u = rng.normal(size=(n, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        v = rng.normal(size=(n, 3))
        v -= (v * u).sum(1, keepdims=True) * u
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        speed = np.sqrt(1.0 / r0) * (1.0 + rng.uniform(-speed_perturbation, speed_perturbation, size=n))
        return np.concatenate([r0[:, None] * u, speed[:, None] * v], axis=1)
