"""The classical fourth-order Runge-Kutta method.

Paper: §3.1 (reference trajectories), §3.4 (the matched inference integrator).
"""

from __future__ import annotations

from dataclasses import dataclass

from hnnbook.integrators.integrate import Method


@dataclass(frozen=True)
class RK4(Method):
    """Classical RK4: order 4, four field evaluations per step, not symplectic."""

    name: str = "RK4"
    order: int = 4
    symplectic: bool = False
    needs_separable: bool = False
    evals_per_step: int = 4
    rows_independent = True

    @staticmethod
    def step(f, x, dt: float):
        """One step ``x_n -> x_{n+1}`` of ``dx/dt = f(x)``, and its 4 field evaluations."""
        k1 = f(x)
        k2 = f(x + (0.5 * dt) * k1)
        k3 = f(x + (0.5 * dt) * k2)
        k4 = f(x + dt * k3)
        return x + (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4), 4
