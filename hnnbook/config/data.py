"""How the data are generated (paper §3.1): :class:`DataConfig`, and the initial-condition
settings of each system, validated once here (the samplers trust them).

A :class:`DataConfig` keeps every system's initial-condition fields flat (its stored, keyed
form: a key covers the common fields and its own system's only, :meth:`DataConfig.key_dict`);
:attr:`DataConfig.ic` is its own system's settings as one value, what the sampler takes.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from hnnbook.config import validate as v

SYSTEMS = ("pendulum", "kepler", "henon_heiles", "double_pendulum")
#: Errors name the field of DataConfig that holds the setting.
_OWNER = "DataConfig"


@dataclass(frozen=True, kw_only=True)
class PendulumIC:
    """U([-box, box]²) initial conditions, rejected at or above ``max_energy`` (libration: < 2)."""

    box: float = 1.0
    max_energy: float = 2.0

    def __post_init__(self):
        v.positive_float(_OWNER, "ic_box", self.box)
        if not (v.finite(self.max_energy) and 0 < self.max_energy <= 2):
            v.fail(_OWNER, "max_energy", self.max_energy, "0 < max_energy <= 2 (the pendulum librates only below H = 2)")


#: sqrt(2) - 1: a larger relative speed perturbation can reach the escape speed.
MAX_SPEED_PERTURBATION = math.sqrt(2) - 1


@dataclass(frozen=True, kw_only=True)
class KeplerIC:
    """Radii from U[r_min, r_max], speed the circular speed times 1 ± ``speed_perturbation``."""

    r_min: float = 0.9
    r_max: float = 1.4
    speed_perturbation: float = 0.25

    def __post_init__(self):
        if not (v.finite(self.r_min) and self.r_min > 0):
            v.fail(_OWNER, "r_min", self.r_min, "a finite radius > 0 (the potential is singular at r = 0)")
        if not (v.finite(self.r_max) and self.r_max >= self.r_min):
            v.fail(_OWNER, "r_max", self.r_max, f"a finite radius >= r_min={self.r_min}")
        if not (v.finite(self.speed_perturbation) and 0 <= self.speed_perturbation < MAX_SPEED_PERTURBATION):
            v.fail(_OWNER, "speed_perturbation", self.speed_perturbation,
                   f"0 <= value < {MAX_SPEED_PERTURBATION:.4f} (sqrt(2) - 1: beyond it an orbit can escape)")


#: The Hénon-Heiles escape energy: above it an orbit can leave the basin.
ESCAPE_ENERGY = 1.0 / 6.0


@dataclass(frozen=True, kw_only=True)
class HenonHeilesIC:
    """Energies from U[e_min, e_max] below the escape energy 1/6."""

    e_min: float = 0.05
    e_max: float = 0.16

    def __post_init__(self):
        for name in ("e_min", "e_max"):
            e = getattr(self, name)
            if not (v.finite(e) and 0 < e < ESCAPE_ENERGY):
                v.fail(_OWNER, name, e, "an energy in (0, 1/6): the Hénon-Heiles escape energy is 1/6")
        if self.e_max < self.e_min:
            v.fail(_OWNER, "e_max", self.e_max, f"an energy >= e_min={self.e_min}")


@dataclass(frozen=True, kw_only=True)
class DoublePendulumIC:
    """Energies from U[e_min, e_max] above the ground energy −3 (both arms hanging down)."""

    e_min: float = -2.5
    e_max: float = -2.0

    def __post_init__(self):
        for name in ("e_min", "e_max"):
            e = getattr(self, name)
            if not (v.finite(e) and e > -3):
                v.fail(_OWNER, f"dp_{name}", e, "a finite energy > -3 (the double pendulum's ground energy)")
        if self.e_max < self.e_min:
            v.fail(_OWNER, "dp_e_max", self.e_max, f"an energy >= dp_e_min={self.e_min}")


#: Each system's initial-condition settings: the class, and the DataConfig field of each setting.
IC = {"pendulum": (PendulumIC, {"box": "ic_box", "max_energy": "max_energy"}),
      "kepler": (KeplerIC, {"r_min": "r_min", "r_max": "r_max", "speed_perturbation": "speed_perturbation"}),
      "henon_heiles": (HenonHeilesIC, {"e_min": "e_min", "e_max": "e_max"}),
      "double_pendulum": (DoublePendulumIC, {"e_min": "dp_e_min", "e_max": "dp_e_max"})}


@dataclass(frozen=True, kw_only=True)
class DataConfig:
    """How the training data are generated (paper §3.1).

    Attributes:
        system: name of the Hamiltonian system.
        n_trajectories: number of initial conditions (train + validation + test).
        t_end: length of each reference trajectory.
        dt: RK4 step of the reference trajectories and of every rollout.
        ic_box: pendulum: initial conditions are drawn from U([-ic_box, ic_box]^2).
        max_energy: pendulum: initial conditions with H0 >= max_energy are rejected (libration: < 2).
        r_min, r_max: Kepler: initial radii are drawn from U[r_min, r_max].
        speed_perturbation: Kepler: initial speed is the circular speed times 1 ± this.
        e_min, e_max: Hénon-Heiles: initial energies are drawn from U[e_min, e_max] (< 1/6).
        dp_e_min, dp_e_max: double pendulum: initial energies are drawn from U[dp_e_min, dp_e_max]
            (> −3, the ground energy).
        split: train / validation / test fractions, applied by trajectory.
        seed: data seed, fixed and independent of the training seeds.
    """

    system: str = "pendulum"
    n_trajectories: int = 100
    t_end: float = 10.0
    dt: float = 1e-2
    ic_box: float = 1.0
    max_energy: float = 2.0
    split: tuple[float, float, float] = (0.7, 0.15, 0.15)
    seed: int = 0
    r_min: float = 0.9
    r_max: float = 1.4
    speed_perturbation: float = 0.25
    e_min: float = 0.05
    e_max: float = 0.16
    dp_e_min: float = -2.5
    dp_e_max: float = -2.0

    def __post_init__(self):
        c = "DataConfig"
        if self.system not in SYSTEMS:
            v.fail(c, "system", self.system, f"one of {SYSTEMS}")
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
        _ = self.ic  # building this system's initial-condition settings validates them
        if min(self.split_counts) < 1:
            v.fail(c, "n_trajectories", self.n_trajectories, "enough trajectories for one in every split")

    @property
    def ic(self):
        """This system's initial-condition settings (:data:`IC`), validated."""
        cls, fields = IC[self.system]
        return cls(**{k: getattr(self, f) for k, f in fields.items()})

    def key_dict(self) -> dict:
        """The fields that change this config's data (common ones and its system's)."""
        own = set(IC[self.system][1].values())
        other = {f for _, fs in IC.values() for f in fs.values()} - own
        return {k: val for k, val in dataclasses.asdict(self).items() if k not in other}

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
