"""How the data are generated (paper §3.1): :class:`DataConfig`.

A :class:`DataConfig` holds its system's initial-condition settings as one value,
:attr:`DataConfig.ic`, an instance of the settings class the system declares (``Pendulum.IC``,
:mod:`hnnbook.systems`), validated on construction (the samplers trust it). Its stored, keyed form
(:meth:`DataConfig.key_dict`) keeps the settings flat beside the common fields, under the names
the system gives them, so keys written before the settings had their own class still match.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass

from hnnbook import systems
from hnnbook import validate as v

#: The registered systems' names (a live view of :data:`hnnbook.systems.SYSTEMS`).
SYSTEMS = systems.SYSTEMS.keys()


@dataclass(frozen=True, kw_only=True)
class DataConfig:
    """How the training data are generated (paper §3.1).

    Attributes:
        system: name of the Hamiltonian system.
        n_trajectories: number of initial conditions (train + validation + test).
        t_end: length of each reference trajectory.
        dt: RK4 step of the reference trajectories and of every rollout.
        ic: the system's initial-condition settings: an instance of its ``IC`` class (``Kepler.IC(r_min=0.8)``),
            a mapping of some of its fields (``{"r_min": 0.8}``; the rest keep their defaults), or None
            for the defaults (each system's class lists its settings: :mod:`hnnbook.systems`).
        split: train / validation / test fractions, applied by trajectory.
        seed: data seed, fixed and independent of the training seeds.
    """

    system: str = "pendulum"
    n_trajectories: int = 100
    t_end: float = 10.0
    dt: float = 1e-2
    ic: object = None
    split: tuple[float, float, float] = (0.7, 0.15, 0.15)
    seed: int = 0

    def __post_init__(self):
        c = "DataConfig"
        if self.system not in SYSTEMS:
            v.fail(c, "system", self.system, f"one of {tuple(SYSTEMS)}")
        object.__setattr__(self, "ic", self._settings(self.ic))
        v.positive_int(c, "n_trajectories", self.n_trajectories)
        if self.n_trajectories < 3:
            v.fail(c, "n_trajectories", self.n_trajectories, "at least 3 (one per split)")
        v.positive_float(c, "t_end", self.t_end)
        v.positive_float(c, "dt", self.dt)
        if self.t_end / self.dt < 2:
            v.fail(c, "dt", self.dt, f"a step with at least 2 steps in t_end={self.t_end}")
        if abs(self.t_end / self.dt - round(self.t_end / self.dt)) > 1e-9:
            v.fail(c, "dt", self.dt, f"a step that divides t_end={self.t_end} (trajectories would end short of it)")
        v.tuple_of(c, "split", self.split, "three fractions")
        if (len(self.split) != 3 or any(not v.finite(s) or s <= 0 for s in self.split)
                or abs(sum(self.split) - 1) > 1e-9):
            v.fail(c, "split", self.split, "three finite fractions > 0 that sum to 1")
        v.seed(c, "seed", self.seed)
        if min(self.split_counts) < 1:
            v.fail(c, "n_trajectories", self.n_trajectories, "enough trajectories for one in every split")

    def _settings(self, ic):
        cls = systems.SYSTEMS[self.system].IC
        if ic is None:
            return cls()
        if isinstance(ic, Mapping):
            own = {f.name for f in dataclasses.fields(cls)}
            if not set(ic) <= own:
                v.fail("DataConfig", "ic", dict(ic), f"settings of {cls.__name__}: {sorted(own)}")
            return cls(**ic)
        if type(ic) is not cls:
            v.fail("DataConfig", "ic", ic, f"a {cls.__name__} (system={self.system!r}), a mapping of its fields or "
                   "None for its defaults")
        return ic

    def key_dict(self) -> dict:
        """The stored, keyed form: the common fields, and this system's settings under their stored names."""
        common = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "ic"}
        names = systems.stored_names(systems.SYSTEMS[self.system])
        return common | {stored: getattr(self.ic, own) for own, stored in names.items()}

    @classmethod
    def from_key_dict(cls, d: dict) -> DataConfig:
        """The config :meth:`key_dict` wrote.

        Raises:
            ValueError: an unknown system or field, naming the allowed ones.
        """
        d = dict(d)
        system = d.get("system", "pendulum")
        if system not in SYSTEMS:
            v.fail("DataConfig", "system", system, f"one of {tuple(SYSTEMS)}")
        names = systems.stored_names(systems.SYSTEMS[system])
        ic = {own: d.pop(stored) for own, stored in names.items() if stored in d}
        common = {f.name for f in dataclasses.fields(cls)} - {"ic"}
        if set(d) - common:
            raise ValueError(f"DataConfig: unknown field(s) {sorted(set(d) - common)}; allowed {sorted(common)} and "
                             f"{system}'s settings {sorted(names.values())}")
        return cls(**d, ic=ic)

    @property
    def n_steps(self) -> int:
        """Number of RK4 steps per reference trajectory (1,000 for the paper)."""
        return int(round(self.t_end / self.dt))

    @property
    def split_counts(self) -> tuple[int, int, int]:
        """Trajectories in train / validation / test (70 / 15 / 15 for the paper)."""
        n_train = int(round(self.split[0] * self.n_trajectories))
        n_val = int(round(self.split[1] * self.n_trajectories))
        return n_train, n_val, self.n_trajectories - n_train - n_val
