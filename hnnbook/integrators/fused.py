"""Classical RK4 compiled together with a field (Numba): one step is one machine-code call.

At batch 1 a learned field is a few thousand multiply-adds, so what a step costs is the
dispatch of each array operation around them; compiling the RK4 stages with the field removes
it. The arithmetic is :class:`~hnnbook.integrators.rk4.RK4`'s, unchanged (a test asserts the two
agree to round-off). The compiled fields live in :mod:`hnnbook.models.compiled`; the
compute-cost chapter times this method, the book's rollouts do not use it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from hnnbook.integrators.integrate import Method


def rk4_of(field):
    """The RK4 step ``step(ws, bs, x, dt, d)`` of a compiled ``field(ws, bs, x, d)``, compiled
    with the field bound in (a field passed as an argument instead costs ~5 µs of dispatch a
    call, more than the step's arithmetic at batch 1)."""

    @njit
    def step(ws, bs, x, dt, d):
        k1 = field(ws, bs, x, d)
        k2 = field(ws, bs, x + (0.5 * dt) * k1, d)
        k3 = field(ws, bs, x + (0.5 * dt) * k2, d)
        k4 = field(ws, bs, x + dt * k3, d)
        return x + (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)

    return step


@dataclass(frozen=True)
class FusedRK4(Method):
    """Classical RK4 with the field compiled in: order 4, four field evaluations a step;
    ``step(f, x, dt)`` with ``f`` an object whose ``rk4_step(x, dt)`` runs the compiled step
    (:class:`hnnbook.models.compiled.CompiledField`)."""

    name: str = "RK4 (compiled with the field)"
    order: int = 4
    symplectic: bool = False
    needs_separable: bool = False
    evals_per_step: int = 4

    @staticmethod
    def step(f, x, dt: float) -> tuple[np.ndarray, int]:
        return f.rk4_step(x, dt), 4
