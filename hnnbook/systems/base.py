"""What every system shares: its registration, and (for most) a separable H(q, p) = |p|²/2 + V(q).

A system is one module under ``hnnbook/systems/`` that defines its class and registers it with
:func:`register`; the package imports every such module, so nothing else lists the systems. The
class carries its declaration:

- ``name`` (its identifier in configs and store paths) and ``dim`` (degrees of freedom);
- ``IC``: its initial-condition settings, a frozen dataclass that validates itself (each error
  names ``<IC class>.<field>``); :attr:`hnnbook.config.DataConfig.ic` holds one;
- ``ic_names``: the stored name of each setting whose name in a store key differs from its own
  (the pendulum's ``box`` is stored as ``ic_box``), so no key moved when the settings left the
  flat :class:`~hnnbook.config.DataConfig`;
- ``divergence_radius``: a rollout closer to the origin has diverged (None: no singularity);
- ``label``: how prose, tables and figures name it (default: its name with spaces);
- ``hamiltonian``, ``vector_field`` and ``sample_initial_conditions(n, rng, ic)``.

A separable system defines ``potential`` and ``grad_potential``; :class:`SeparableSystem` turns
them into the kinetic term, ``hamiltonian`` and Hamilton's equations, identically for all.
"""

from __future__ import annotations

import dataclasses
from types import MappingProxyType

import torch

from hnnbook.catalog import Catalog

#: Every registered system class by name, in the order of registration.
SYSTEMS: Catalog = Catalog("system")


def register(cls: type) -> type:
    """Add the system class ``cls`` to :data:`SYSTEMS` (a class decorator) and return it.

    Raises:
        ValueError: naming what the declaration lacks, or the name another system holds.
    """
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"{cls.__name__}.name={name!r} is invalid: allowed an identifier (a config's system)")
    ic = getattr(cls, "IC", None)
    if not (isinstance(ic, type) and dataclasses.is_dataclass(ic)):
        raise ValueError(f"{cls.__name__}.IC={ic!r} is invalid: allowed a frozen dataclass of its initial-condition "
                         "settings")
    own = {f.name for f in dataclasses.fields(ic)}
    if not set(cls.ic_names) <= own:
        raise ValueError(f"{cls.__name__}.ic_names={dict(cls.ic_names)!r} is invalid: allowed names of {ic.__name__}'s "
                         f"fields {sorted(own)}")
    if cls.label is None:
        cls.label = name.replace("_", " ")
    return SYSTEMS.add(name, cls, cls.__name__)


def stored_names(cls: type) -> dict[str, str]:
    """Each initial-condition setting of system class ``cls`` and the name a store key gives it."""
    return {f.name: cls.ic_names.get(f.name, f.name) for f in dataclasses.fields(cls.IC)}


class System:
    """What a system declares beyond its physics (see the module's docstring)."""

    #: How prose, tables and figures name it (its ``name`` where that reads well).
    label = None
    #: Settings whose stored name differs from their own (setting -> stored name).
    ic_names = MappingProxyType({})
    #: A rollout closer than this to the origin has diverged (a singular potential's); None: no such radius.
    divergence_radius = None


class SeparableSystem(System):
    """H(q, p) = T(p) + V(q) with T(p) = |p|²/2; subclasses give ``potential`` and ``grad_potential``."""

    separable = True

    @staticmethod
    def kinetic(p: torch.Tensor) -> torch.Tensor:
        """T(p) = |p|²/2, summed over the last axis."""
        return 0.5 * (p * p).sum(-1)

    @staticmethod
    def grad_kinetic(p: torch.Tensor) -> torch.Tensor:
        """∂T/∂p = p."""
        return p

    def hamiltonian(self, x: torch.Tensor) -> torch.Tensor:
        """H(x) for ``x`` of shape ``(..., 2*dim)``; returns shape ``(...)``."""
        d = self.dim
        return self.kinetic(x[..., d:]) + self.potential(x[..., :d])

    def vector_field(self, x: torch.Tensor) -> torch.Tensor:
        """Hamilton's equations: (dq/dt, dp/dt) = (∂T/∂p, -∂V/∂q)."""
        d = self.dim
        return torch.cat([self.grad_kinetic(x[..., d:]), -self.grad_potential(x[..., :d])], dim=-1)
