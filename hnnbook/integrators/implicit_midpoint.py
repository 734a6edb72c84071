"""The implicit midpoint rule, x_{n+1} = x_n + dt f((x_n + x_{n+1}) / 2).

Symplectic for *any* Hamiltonian H (separable or not) and second order: the integrator side of
the paper's compatibility question (§7, future work (b)). The implicit equation is solved per
step by fixed-point iteration from an explicit-Euler guess until the update is below ``tol``
(max norm); it converges for ``dt · Lip(f) < 2``. Iteration counts are recorded in ``stats``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch


class NotConverged(RuntimeError):
    """The fixed-point iteration did not reach the tolerance."""


@dataclass(frozen=True)
class ImplicitMidpoint:
    """Implicit midpoint by fixed-point iteration to ``tol`` (at most ``max_iter`` sweeps)."""

    tol: float = 1e-13
    max_iter: int = 100
    name: str = "implicit midpoint"
    order: int = 2
    symplectic: bool = True
    needs_separable: bool = False
    stats: list = field(default_factory=list, compare=False, repr=False)

    @property
    def evals_per_step(self) -> float:
        """Mean field evaluations per step so far (one per iteration, one for the guess)."""
        return 1.0 + sum(self.stats) / len(self.stats) if self.stats else float("nan")

    def step(self, f, x, dt: float):
        y = x + dt * f(x)
        for it in range(1, self.max_iter + 1):
            y_new = x + dt * f(0.5 * (x + y))
            delta = float((y_new - y).abs().max())
            y = y_new
            if delta <= self.tol * max(1.0, float(y.abs().max())):
                self.stats.append(it)
                return y
        raise NotConverged(f"implicit midpoint did not converge to tol={self.tol} in {self.max_iter} iterations "
                           f"(last update {delta:.3g}); reduce dt")
