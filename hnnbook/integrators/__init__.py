"""Fixed-step integrators in the GNI shape: a method declares its order, whether it is
symplectic and whether it needs a separable Hamiltonian; :func:`integrate` rolls any
dynamics out through it.

Contract: a *dynamics* is any object with ``vector_field(x) -> dx/dt`` on float64 tensors of
shape ``(batch, 2*dim)`` and a boolean ``separable``. Integrators never know whether they
roll out a true system, an MLP or an HNN: that is the matched-integrator protocol by
construction (paper §3.4). One method per module. A method on an extended phase space (Tao's)
also has ``lift``/``project``; :func:`integrate_lifted` runs any method from a ``(q, p)`` state.
"""

from __future__ import annotations

from hnnbook.integrators.implicit_midpoint import ImplicitMidpoint, NotConverged
from hnnbook.integrators.integrate import integrate
from hnnbook.integrators.rk4 import RK4
from hnnbook.integrators.tao import Tao, integrate_lifted
from hnnbook.integrators.verlet import VelocityVerlet

__all__ = ["RK4", "VelocityVerlet", "ImplicitMidpoint", "NotConverged", "Tao", "RK4_METHOD", "VERLET",
           "VERLET_DIAGNOSTIC", "integrate", "integrate_lifted", "METHODS"]

RK4_METHOD = RK4()
VERLET = VelocityVerlet()
#: Velocity Verlet applied to a *generic* (non-separable) Ĥ: the paper's §5 diagnostic.
#: It runs, but it is not a symplectic integration of that Ĥ, and its name says so.
VERLET_DIAGNOSTIC = VelocityVerlet(diagnostic=True)
METHODS = (RK4_METHOD, VERLET, VERLET_DIAGNOSTIC, ImplicitMidpoint(), Tao())


def table():
    """The GNI-style method table: name, order, symplectic, needs a separable H."""
    return [(m.name, m.order, m.symplectic, m.needs_separable) for m in METHODS]
