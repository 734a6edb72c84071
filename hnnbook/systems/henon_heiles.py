"""The Hénon-Heiles system, H = (px² + py²)/2 + (x² + y²)/2 + x²y - y³/3 (paper §7, future work (c)).

A 2-degree-of-freedom, non-integrable Hamiltonian: regular at low energy, largely chaotic as
E approaches the escape energy 1/6. Below 1/6 the region {r < 1, V < E} is the bounded basin
(on the unit circle V = 1/2 + sin(3θ)/3 >= 1/6), so orbits started there never escape.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from hnnbook import validate as v
from hnnbook.systems.base import SeparableSystem, register

#: The Hénon-Heiles escape energy: above it an orbit can leave the basin.
ESCAPE_ENERGY = 1.0 / 6.0


@dataclass(frozen=True, kw_only=True)
class HenonHeilesIC:
    """Energies from U[e_min, e_max] below the escape energy 1/6."""

    e_min: float = 0.05
    e_max: float = 0.16

    def __post_init__(self):
        for name in ("e_min", "e_max"):
            e = getattr(self, name)
            if not (v.finite(e) and 0 < e < ESCAPE_ENERGY):
                v.fail("HenonHeilesIC", name, e, "an energy in (0, 1/6): the Hénon-Heiles escape energy is 1/6")
        if self.e_max < self.e_min:
            v.fail("HenonHeilesIC", "e_max", self.e_max, f"an energy >= e_min={self.e_min}")


@register
@dataclass(frozen=True)
class HenonHeiles(SeparableSystem):
    """State ``x = (x, y, px, py)`` of shape ``(batch, 4)``."""

    name: str = "henon_heiles"
    dim: int = 2
    IC = HenonHeilesIC
    label = "Hénon–Heiles"

    @staticmethod
    def potential(q: torch.Tensor) -> torch.Tensor:
        x, y = q[..., 0], q[..., 1]
        return 0.5 * (x * x + y * y) + x * x * y - y ** 3 / 3.0

    @staticmethod
    def grad_potential(q: torch.Tensor) -> torch.Tensor:
        x, y = q[..., 0:1], q[..., 1:2]
        return torch.cat([x + 2.0 * x * y, y + x * x - y * y], dim=-1)

    def sample_initial_conditions(self, n: int, rng: np.random.Generator,
                                  ic: HenonHeilesIC | None = None) -> np.ndarray:
        """Bound initial conditions with energy ``E ~ U[e_min, e_max]``.

        The position is uniform over the bounded basin {r < 1, V < E} (by rejection), the momentum
        has magnitude sqrt(2 (E - V)) in a uniformly random direction.

        ``ic`` (:class:`HenonHeilesIC`) is validated on construction: ``0 < e_min <=
        e_max < 1/6``.
        """
        ic = ic or HenonHeilesIC()
        e_min, e_max = ic.e_min, ic.e_max
        energy = rng.uniform(e_min, e_max, size=n)
        q = np.empty((n, 2))
        for i, e in enumerate(energy):
            while True:
                x, y = rng.uniform(-1.0, 1.0, size=2)
                v = 0.5 * (x * x + y * y) + x * x * y - y ** 3 / 3.0
                if x * x + y * y < 1.0 and v < e:
                    q[i] = (x, y)
                    break
        v = 0.5 * (q ** 2).sum(1) + q[:, 0] ** 2 * q[:, 1] - q[:, 1] ** 3 / 3.0
        angle = rng.uniform(0.0, 2.0 * np.pi, size=n)
        speed = np.sqrt(2.0 * (energy - v))
        return np.concatenate([q, (speed * np.cos(angle))[:, None], (speed * np.sin(angle))[:, None]], axis=1)
