"""The fixed-step rollout loop shared by every method (see :mod:`hnnbook.integrators`)."""

from __future__ import annotations

from dataclasses import dataclass

import torch


class Method:
    """What every method shares: it runs on the state it is given unless it says otherwise.

    A method on an extended phase space (Tao's) overrides :meth:`lift` and :meth:`project`;
    :func:`integrate` calls both, so one entry point serves every method. ``diagnostic`` marks
    a method used outside its guarantee (velocity Verlet on a non-separable Ĥ), and
    ``symplectic_extended`` one that is symplectic only for an augmented Hamiltonian.
    """

    diagnostic = False
    symplectic_extended = False
    #: A method that iterates a learned map (:class:`~hnnbook.integrators.learned_map.LearnedMap`).
    uses_map = False
    #: Whether each row of the batch is stepped by its own arithmetic alone, so that rows stepped
    #: together get the bits they get stepped apart (false for implicit midpoint, whose
    #: iterations stop when the whole batch has converged).
    rows_independent = False

    @staticmethod
    def lift(x0: torch.Tensor) -> torch.Tensor:
        return x0

    @staticmethod
    def project(z: torch.Tensor) -> torch.Tensor:
        return z


@dataclass(frozen=True, eq=False)
class Solution:
    """A rollout and its solver statistics.

    Attributes:
        states: ``(n_steps + 1, batch, 2*dim)`` (row 0 is ``x0``), on the phase space of the
            dynamics whatever space the method stepped in.
        evals: field evaluations of each step, ``(n_steps,)`` (fixed for explicit methods, the
            iteration count plus one for implicit midpoint).
        method: the method's name.
    """

    states: torch.Tensor
    evals: list
    method: str

    @property
    def evals_per_step(self) -> float:
        """Mean field evaluations per step (NaN for a rollout of no steps)."""
        return sum(self.evals) / len(self.evals) if self.evals else float("nan")


def integrate(dynamics, x0: torch.Tensor, *, dt: float, n_steps: int, method) -> Solution:
    """Roll ``dynamics`` out from ``x0`` with a fixed step.

    Args:
        dynamics: object with ``vector_field(x)`` and ``separable`` (a system or a model).
        x0: initial states, shape ``(batch, 2*dim)``, float64.
        dt: step size (> 0).
        n_steps: number of steps (>= 0).
        method: an integrator instance, e.g. ``hnnbook.integrators.RK4_METHOD``; its
            ``step(f, z, dt)`` returns the next state and the field evaluations it took.

    Returns:
        The :class:`Solution`.

    Raises:
        ValueError: on a bad step, or a separable-only method asked to integrate a
            non-separable dynamics (use ``VERLET_DIAGNOSTIC`` for the paper's diagnostic).
    """
    if not dt > 0:
        raise ValueError(f"dt={dt!r} is invalid: allowed a number > 0")
    if isinstance(n_steps, bool) or not isinstance(n_steps, int) or n_steps < 0:
        raise ValueError(f"n_steps={n_steps!r} is invalid: allowed an integer >= 0")
    if x0.dtype != torch.float64:
        raise ValueError(f"x0.dtype={x0.dtype} is invalid: allowed torch.float64 (the physics path is float64)")
    if method.needs_separable and not getattr(dynamics, "separable", False):
        raise ValueError(
            f"{method.name} needs a separable Hamiltonian H = T(p) + V(q), and {type(dynamics).__name__} "
            "is not separable; for the paper's §5 diagnostic on a generic Ĥ use "
            "hnnbook.integrators.VERLET_DIAGNOSTIC")
    is_map = getattr(dynamics, "is_map", False)
    if is_map and not method.uses_map:
        raise ValueError(f"{type(dynamics).__name__} is a learned map with no vector field for {method.name}: "
                         "roll it out with hnnbook.integrators.LEARNED_MAP")
    if method.uses_map:
        if not is_map:
            raise ValueError(f"{method.name} iterates a learned map, and {type(dynamics).__name__} is not one: "
                             "allowed a SympNet")
        if abs(dt - dynamics.dt) > 1e-12 * dynamics.dt:
            raise ValueError(f"dt={dt!r} is invalid for this map: allowed {dynamics.dt}, the step it was trained on")
    f = dynamics.flow_map if method.uses_map else dynamics.vector_field
    z = method.lift(x0)
    out = torch.empty((n_steps + 1, *z.shape), dtype=z.dtype)
    out[0] = z
    evals = []
    with torch.no_grad():
        for n in range(n_steps):
            z, k = method.step(f, z, dt)
            out[n + 1] = z
            evals.append(k)
    return Solution(states=method.project(out), evals=evals, method=method.name)
