"""Hamiltonian systems: each pairs its Hamiltonian with its exact vector field, and declares its
initial-condition settings and invariants (:mod:`hnnbook.systems.base`).

Contract: a system is a frozen object with ``dim`` (degrees of freedom), ``separable``,
``hamiltonian(x) -> (batch,)`` and ``vector_field(x) -> dx/dt``, both on float64 tensors of
shape ``(batch, 2*dim)`` holding ``(q, p)``, ``divergence_radius`` and its settings class ``IC``.
Separable systems also expose ``grad_kinetic(p)`` and ``grad_potential(q)``. One module per
system, registered where it is defined: this package imports every module in it, so adding a
system is adding its module. One module per system also means a change to one does not
invalidate the stored results of another.
"""

import importlib
import pkgutil

from hnnbook.systems.base import SYSTEMS, register, stored_names

for _m in pkgutil.iter_modules(__path__):
    if _m.name != "base":
        importlib.import_module(f"{__name__}.{_m.name}")

# Each registered class under its own name (``hnnbook.systems.Pendulum``), with its settings class
# (``hnnbook.systems.PendulumIC``).
globals().update({c.__name__: c for c in SYSTEMS.values()} | {c.IC.__name__: c.IC for c in SYSTEMS.values()})

__all__ = ["SYSTEMS", "get", "register", "stored_names",
           *sorted(c.__name__ for c in SYSTEMS.values()), *sorted(c.IC.__name__ for c in SYSTEMS.values())]


def get(name: str):
    """The system registered under ``name``.

    Raises:
        ValueError: naming the registered systems.
    """
    return SYSTEMS.find(name)()
