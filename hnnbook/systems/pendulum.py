"""The normalised nonlinear pendulum, H(q, p) = p²/2 + (1 - cos q).

Paper: §2 "The pendulum"; §3.1 (initial conditions restricted to libration, H0 < 2).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import torch

from hnnbook import validate as v
from hnnbook.systems.base import SeparableSystem, register


@dataclass(frozen=True, kw_only=True)
class PendulumIC:
    """U([-box, box]²) initial conditions, rejected at or above ``max_energy`` (libration: < 2)."""

    box: float = 1.0
    max_energy: float = 2.0

    def __post_init__(self):
        v.positive_float("PendulumIC", "box", self.box)
        if not (v.finite(self.max_energy) and 0 < self.max_energy <= 2):
            v.fail("PendulumIC", "max_energy", self.max_energy,
                   "0 < max_energy <= 2 (the pendulum librates only below H = 2)")


def energy(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """H(q, p) = p²/2 + (1 - cos q) on NumPy arrays of any (equal) shape: the one NumPy spelling of
    the pendulum's Hamiltonian (its sampler, the exact solution and the contour figure read it)."""
    return 0.5 * p ** 2 + 1.0 - np.cos(q)


@register
@dataclass(frozen=True)
class Pendulum(SeparableSystem):
    """Unit mass, length and gravity; state ``x = (q, p)`` of shape ``(batch, 2)``."""

    name: str = "pendulum"
    dim: int = 1
    IC = PendulumIC
    ic_names = MappingProxyType({"box": "ic_box"})

    @staticmethod
    def potential(q: torch.Tensor) -> torch.Tensor:
        """V(q) = 1 - cos q, summed over the last axis."""
        return (1.0 - torch.cos(q)).sum(-1)

    @staticmethod
    def grad_potential(q: torch.Tensor) -> torch.Tensor:
        """∂V/∂q = sin q."""
        return torch.sin(q)

    def sample_initial_conditions(self, n: int, rng: np.random.Generator, ic: PendulumIC | None = None) -> np.ndarray:
        """``n`` initial conditions from U([-box, box]²) with H0 < max_energy, by rejection.

        Args:
            n: number of initial conditions.
            rng: the data generator (seeded from ``DataConfig.seed``).
            ic: the half-width ``box`` of the sampling square and the rejection threshold
                ``max_energy`` (2 is the separatrix), validated on construction.

        Returns:
            Array of shape ``(n, 2)``, float64.
        """
        ic = ic or PendulumIC()
        box, max_energy = ic.box, ic.max_energy
        out = np.empty((0, 2))
        while len(out) < n:
            x = rng.uniform(-box, box, size=(n, 2))
            h = energy(x[:, 0], x[:, 1])
            out = np.concatenate([out, x[h < max_energy]])
        return out[:n]
