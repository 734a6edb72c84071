"""The Kepler two-body problem in 3D, H(q, p) = ||p||²/2 - 1/||q||, with q, p in R³.

Conserved: the energy and the angular-momentum vector L = q x p (four scalars).

Paper: §6 (equation 11, "Setup": near-circular initial conditions).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from hnnbook.systems.base import SeparableSystem

#: Escape happens at sqrt(2) times the circular speed: a perturbation must stay below sqrt(2) - 1.
MAX_SPEED_PERTURBATION = math.sqrt(2.0) - 1.0


@dataclass(frozen=True)
class Kepler(SeparableSystem):
    """Reduced mass and gravitational constant 1; state ``x = (q, p)`` of shape ``(batch, 6)``."""

    name: str = "kepler"
    dim: int = 3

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

    def sample_initial_conditions(self, n: int, rng: np.random.Generator, *, r_min: float = 0.9,
                                  r_max: float = 1.4, speed_perturbation: float = 0.25) -> np.ndarray:
        """Near-circular initial conditions (paper §6 "Setup").

        ``q0`` is uniform on the sphere of radius ``r0 ~ U[r_min, r_max]``; ``p0`` is perpendicular
        to ``q0`` in a uniformly random tangent direction, with speed ``sqrt(1/r0) (1 + u)``,
        ``u ~ U[-speed_perturbation, speed_perturbation]``; every orbit is bound.

        Returns:
            Array of shape ``(n, 6)``, float64.

        Raises:
            ValueError: ``r_min <= 0``, ``r_max < r_min`` or a perturbation that can reach zero
                speed or the escape speed.
        """
        if not (r_min > 0 and r_max >= r_min):
            raise ValueError(f"r_min={r_min!r}, r_max={r_max!r} are invalid: allowed 0 < r_min <= r_max")
        if not 0 <= speed_perturbation < MAX_SPEED_PERTURBATION:
            raise ValueError(f"speed_perturbation={speed_perturbation!r} is invalid: allowed 0 <= value < "
                             f"{MAX_SPEED_PERTURBATION:.4f} (sqrt(2) - 1: beyond it an orbit can escape)")
        r0 = rng.uniform(r_min, r_max, size=n)
        u = rng.normal(size=(n, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        v = rng.normal(size=(n, 3))
        v -= (v * u).sum(1, keepdims=True) * u
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        speed = np.sqrt(1.0 / r0) * (1.0 + rng.uniform(-speed_perturbation, speed_perturbation, size=n))
        return np.concatenate([r0[:, None] * u, speed[:, None] * v], axis=1)
