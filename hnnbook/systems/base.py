"""What every system here shares: a separable H(q, p) = |p|²/2 + V(q) with unit mass.

A system module defines ``name``, ``dim`` and its potential ``V`` with its gradient; this base
turns them into the kinetic term, ``hamiltonian`` and Hamilton's equations, identically for all.
"""

from __future__ import annotations

import torch


class SeparableSystem:
    """H(q, p) = T(p) + V(q) with T(p) = |p|²/2; subclasses give ``potential`` and ``grad_potential``."""

    separable = True
    #: A rollout closer than this to the origin has diverged (a singular potential's); None: no such radius.
    divergence_radius = None

    @staticmethod
    def kinetic(p: torch.Tensor) -> torch.Tensor:
        """T(p) = |p|²/2, summed over the last axis."""
        return 0.5 * (p * p).sum(-1)

    @staticmethod
    def grad_kinetic(p: torch.Tensor) -> torch.Tensor:
        """∂T/∂p = p."""
        return p

    def hamiltonian(self, x: torch.Tensor) -> torch.Tensor:
        """H(x) for ``x`` of shape ``(..., 2*dim)``; returns shape ``(...)``."""
        d = self.dim
        return self.kinetic(x[..., d:]) + self.potential(x[..., :d])

    def vector_field(self, x: torch.Tensor) -> torch.Tensor:
        """Hamilton's equations: (dq/dt, dp/dt) = (∂T/∂p, -∂V/∂q)."""
        d = self.dim
        return torch.cat([self.grad_kinetic(x[..., d:]), -self.grad_potential(x[..., :d])], dim=-1)
