"""Fixed-step integrators in the GNI shape: a method declares its order, whether it is
symplectic and whether it needs a separable Hamiltonian; :func:`integrate` rolls any
dynamics out through it.

Contract: a *dynamics* is any object with ``vector_field(x) -> dx/dt`` on float64 tensors of
shape ``(batch, 2*dim)`` and a boolean ``separable``. Integrators never know whether they
roll out a true system, an MLP or an HNN: that is the matched-integrator protocol by
construction (paper §3.4). One method per module; ``step(f, z, dt)`` returns the next state and
the field evaluations it took, and :func:`integrate` returns a :class:`Solution` that keeps
them. A method on an extended phase space (Tao's) lifts and projects the state itself
(``lift``/``project``), so one entry point serves every method.
"""

from __future__ import annotations

from hnnbook.integrators.fused import FusedRK4
from hnnbook.integrators.implicit_midpoint import ImplicitMidpoint, NotConverged
from hnnbook.integrators.integrate import Method, Solution, integrate
from hnnbook.integrators.learned_map import LearnedMap
from hnnbook.integrators.rk4 import RK4
from hnnbook.integrators.tao import Tao
from hnnbook.integrators.verlet import VelocityVerlet

__all__ = ["RK4", "VelocityVerlet", "ImplicitMidpoint", "NotConverged", "Tao", "FusedRK4", "LearnedMap", "LEARNED_MAP", "Method", "Solution",
           "RK4_METHOD", "VERLET", "VERLET_DIAGNOSTIC", "integrate", "METHODS", "table"]

RK4_METHOD = RK4()
VERLET = VelocityVerlet()
#: Velocity Verlet applied to a *generic* (non-separable) Ĥ: the paper's §5 diagnostic.
#: It runs, but it is not a symplectic integration of that Ĥ, and its name says so.
VERLET_DIAGNOSTIC = VelocityVerlet(diagnostic=True)
#: A SympNet's rollout: its own map, iterated (not one of :data:`METHODS`, which integrate fields).
LEARNED_MAP = LearnedMap()
METHODS = (RK4_METHOD, VERLET, VERLET_DIAGNOSTIC, ImplicitMidpoint(), Tao())


#: Columns of :func:`table`, in order.
TABLE_COLUMNS = ("method", "order", "symplectic", "symplectic on the doubled space", "needs a separable H",
                 "field evaluations / step")


def table(methods=METHODS) -> list[tuple]:
    """The GNI-style method table, one row per method as each declares itself (columns
    :data:`TABLE_COLUMNS`; evaluations NaN where they vary from step to step)."""
    return [(m.name, m.order, m.symplectic, m.symplectic_extended, m.needs_separable, m.evals_per_step)
            for m in methods]
