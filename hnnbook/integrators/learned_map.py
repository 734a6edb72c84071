"""Iterating a learned map: how a SympNet is rolled out.

A SympNet learns the time-Δt flow map itself, so it is its own integrator; this method only
applies that map once per step. It is the one place in the book where the matched-integrator
premise cannot hold (no solver is shared with the other models); what is compared instead is the
rollout at the same step Δt from the same initial conditions.
"""

from __future__ import annotations

from dataclasses import dataclass

from hnnbook.integrators.integrate import Method


@dataclass(frozen=True)
class LearnedMap(Method):
    """``x_{n+1} = Φ̂(x_n)``: the map's order is what it learned, and it is symplectic when the map is."""

    name: str = "learned map"
    order: int | None = None
    symplectic: bool = True
    needs_separable: bool = False
    evals_per_step: int = 1
    #: :func:`~hnnbook.integrators.integrate` hands ``step`` the dynamics' ``flow_map``, not its field.
    uses_map: bool = True

    @staticmethod
    def step(f, x, dt: float):
        """One application of the map ``f`` (its step is checked against ``dt`` by ``integrate``)."""
        return f(x), 1
