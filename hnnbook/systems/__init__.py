"""Hamiltonian systems: each pairs its Hamiltonian with its exact vector field.

Contract: a system is a frozen object with ``dim`` (degrees of freedom), ``separable``,
``hamiltonian(x) -> (batch,)`` and ``vector_field(x) -> dx/dt``, both on float64 tensors of
shape ``(batch, 2*dim)`` holding ``(q, p)``, and ``divergence_radius`` (a rollout closer to
the origin has diverged; None where the potential has no singularity). Separable systems also expose ``grad_kinetic(p)``
and ``grad_potential(q)``. One module per system, so a change to one does not invalidate the
stored results of another.
"""

from hnnbook.systems.double_pendulum import DoublePendulum
from hnnbook.systems.henon_heiles import HenonHeiles
from hnnbook.systems.kepler import Kepler
from hnnbook.systems.pendulum import Pendulum

__all__ = ["DoublePendulum", "HenonHeiles", "Kepler", "Pendulum", "get"]


def get(name: str):
    """The system registered under ``name``."""
    systems = {"pendulum": Pendulum, "kepler": Kepler, "henon_heiles": HenonHeiles, "double_pendulum": DoublePendulum}
    if name not in systems:
        raise ValueError(f"system={name!r} is invalid: allowed one of {tuple(systems)}")
    return systems[name]()
