"""The implicit midpoint rule, x_{n+1} = x_n + dt f((x_n + x_{n+1}) / 2).

Symplectic for *any* Hamiltonian H (separable or not) and second order: the integrator side of
the paper's compatibility question (§7, future work (b)). The implicit equation is solved per
step by fixed-point iteration from an explicit-Euler guess until the update is below ``tol``
(max norm); it converges for ``dt · Lip(f) < 2``. Each step reports its field evaluations (one
for the guess, one per iteration), which the :class:`~hnnbook.integrators.integrate.Solution` keeps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hnnbook.integrators.integrate import Method


class NotConverged(RuntimeError):
    """The fixed-point iteration did not reach the tolerance."""


@dataclass(frozen=True)
class ImplicitMidpoint(Method):
    """Implicit midpoint by fixed-point iteration to ``tol`` (at most ``max_iter`` sweeps)."""

    tol: float = 1e-13
    max_iter: int = 100
    name: str = "implicit midpoint"
    order: int = 2
    symplectic: bool = True
    needs_separable: bool = False
    #: not fixed: one evaluation for the guess and one per iteration (see the solution's statistics)
    evals_per_step: float = math.nan

    def step(self, f, x, dt: float):
        y = x + dt * f(x)
        for it in range(1, self.max_iter + 1):
            y_new = x + dt * f(0.5 * (x + y))
            delta = float((y_new - y).abs().max())
            y = y_new
            if delta <= self.tol * max(1.0, float(y.abs().max())):
                return y, 1 + it
        raise NotConverged(f"implicit midpoint did not converge to tol={self.tol} in {self.max_iter} iterations "
                           f"(last update {delta:.3g}); reduce dt")
