"""Tao's explicit symplectic method for non-separable Hamiltonians (Tao 2016, Phys. Rev. E 94, 043303).

The phase space is doubled to ``(q, p, x, y)`` with the augmented Hamiltonian

    H̄(q, p, x, y) = H(q, y) + H(x, p) + ω (|q - x|² + |p - y|²) / 2,

whose three parts each have an exact, explicit flow: ``φ_A`` (of ``H(q, y)``) moves ``p`` and
``x``; ``φ_B`` (of ``H(x, p)``) moves ``q`` and ``y``; ``φ_C`` (the binding term) rotates
``(q - x, p - y)`` by the angle ``2ωh``. The second-order step is the Strang composition
``φ_A^{h/2} φ_B^{h/2} φ_C^{h} φ_B^{h/2} φ_A^{h/2}``: four field evaluations, no implicit solve.
It is a symplectic map of H̄ on the doubled space; the copy ``(q, p)`` it returns approximates
the flow of H to second order, and the binding ω keeps the two copies together (Tao's
guidance is ``h ≪ ω^{-1/2}``; ω = 20 at h = 0.01 gives ``ωh² = 2e-3``).

Written through the generic field contract ``f = (∂H/∂p, -∂H/∂q)``: ``φ_A`` needs ``f(q, y)``
and ``φ_B`` needs ``f(x, p)``. The method works on the lifted state ``(batch, 4·dim)``:
:meth:`Tao.lift` doubles an initial state and :meth:`Tao.project` keeps ``(q, p)``;
:func:`hnnbook.integrators.integrate` calls both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from hnnbook.integrators.integrate import Method


@dataclass(frozen=True)
class Tao(Method):
    """Tao's second-order explicit method on the doubled phase space, binding ``omega``."""

    omega: float = 20.0
    name: str = "Tao (extended phase space)"
    order: int = 2
    #: a symplectic map of the augmented H̄ on the doubled space, not exactly of H on (q, p)
    symplectic: bool = False
    symplectic_extended: bool = True
    needs_separable: bool = False
    evals_per_step: int = 4
    rows_independent = True

    def __post_init__(self):
        if not (isinstance(self.omega, (int, float)) and not isinstance(self.omega, bool)
                and math.isfinite(self.omega) and self.omega > 0):
            raise ValueError(f"Tao.omega={self.omega!r} is invalid: allowed a finite number > 0")

    @staticmethod
    def lift(x0: torch.Tensor) -> torch.Tensor:
        """``(q, p) -> (q, p, x, y)`` with the copy ``(x, y) = (q, p)``."""
        return torch.cat([x0, x0], dim=-1)

    @staticmethod
    def project(z: torch.Tensor) -> torch.Tensor:
        """``(q, p, x, y) -> (q, p)``."""
        return z[..., : z.shape[-1] // 2]

    def step(self, f, z, dt: float):
        """One step of the lifted state ``z = (q, p, x, y)`` and its 4 field evaluations."""
        d = z.shape[-1] // 4
        q, p, x, y = z[..., :d], z[..., d:2 * d], z[..., 2 * d:3 * d], z[..., 3 * d:]
        h = 0.5 * dt
        # φ_A^{h}: H(q, y) drives p and x
        g = f(torch.cat([q, y], dim=-1))
        p, x = p + h * g[..., d:], x + h * g[..., :d]
        # φ_B^{h}: H(x, p) drives q and y
        g = f(torch.cat([x, p], dim=-1))
        q, y = q + h * g[..., :d], y + h * g[..., d:]
        # φ_C^{dt}: the binding term rotates (q - x, p - y) by 2ω dt
        c, s = math.cos(2.0 * self.omega * dt), math.sin(2.0 * self.omega * dt)
        u, v, sq, sp = q - x, p - y, q + x, p + y
        q, p = 0.5 * (sq + c * u + s * v), 0.5 * (sp - s * u + c * v)
        x, y = 0.5 * (sq - c * u - s * v), 0.5 * (sp + s * u - c * v)
        g = f(torch.cat([x, p], dim=-1))
        q, y = q + h * g[..., :d], y + h * g[..., d:]
        g = f(torch.cat([q, y], dim=-1))
        p, x = p + h * g[..., d:], x + h * g[..., :d]
        return torch.cat([q, p, x, y], dim=-1), 4

