"""Configuration values for every experiment in the book.

Contract: every config is a frozen, keyword-only dataclass that validates itself on
construction and raises a ``ValueError`` naming the field, the value given and what is
allowed. Configs are values: change them with :func:`dataclasses.replace`, hash them with
:func:`to_json`. The profile (``full`` = the paper's protocol, the default; ``quick`` for
tests) is read in exactly one place, :func:`profile`, and shrinks sizes, never methods.

Paper: §3 (data, models, training protocol, seeds), §4.3 (horizons).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from dataclasses import dataclass, field

PROFILES = ("full", "quick")
MODEL_KINDS = ("mlp", "hnn", "separable_hnn")
ACTIVATIONS = ("tanh",)
SYSTEMS = ("pendulum", "kepler", "henon_heiles")
DEVICES = ("cpu", "cuda")
#: How a training step is computed (:attr:`TrainConfig.engine`).
ENGINES = ("numpy", "torch_compiled", "torch")


def _fail(cls: str, name: str, value, allowed: str):
    raise ValueError(f"{cls}.{name}={value!r} is invalid: allowed {allowed}")


def _positive_int(cls, name, value):
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        _fail(cls, name, value, "an integer >= 1")


def _positive_float(cls, name, value):
    if not _finite(value) or value <= 0:
        _fail(cls, name, value, "a finite number > 0")


def _finite(value) -> bool:
    """A real, finite number (bools are not numbers here)."""
    return not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)


#: Seeds reach NumPy's and torch's generators, which take at most 64 bits.
SEED_LIMIT = 2 ** 64


def _seed(cls, name, value):
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < SEED_LIMIT:
        _fail(cls, name, value, "an integer in [0, 2**64)")


def _tuple(cls, name, value, what: str):
    """Tuples, not lists: configs are hashable values (use ``tuple(...)``)."""
    if not isinstance(value, tuple):
        _fail(cls, name, value, f"a tuple of {what} (configs are hashable values: pass tuple(...))")


def _instance(cls, name, value, kind):
    if not isinstance(value, kind):
        _fail(cls, name, value, f"a {kind.__name__}")


@dataclass(frozen=True, kw_only=True)
class DataConfig:
    """How the training data are generated (paper §3.1).

    Attributes:
        system: name of the Hamiltonian system.
        n_trajectories: number of initial conditions (train + validation + test).
        t_end: length of each reference trajectory.
        dt: RK4 step of the reference trajectories and of every rollout.
        ic_box: initial conditions are drawn from U([-ic_box, ic_box]^2).
        max_energy: initial conditions with H0 >= max_energy are rejected (libration: < 2).
        r_min, r_max: Kepler only: initial radii are drawn from U[r_min, r_max].
        speed_perturbation: Kepler only: initial speed is the circular speed times 1 ± this.
        e_min, e_max: Hénon-Heiles only: initial energies are drawn from U[e_min, e_max] (< 1/6).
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

    def __post_init__(self):
        c = "DataConfig"
        if self.system not in SYSTEMS:
            _fail(c, "system", self.system, f"one of {SYSTEMS}")
        _positive_int(c, "n_trajectories", self.n_trajectories)
        if self.n_trajectories < 3:
            _fail(c, "n_trajectories", self.n_trajectories, "at least 3 (one per split)")
        _positive_float(c, "t_end", self.t_end)
        _positive_float(c, "dt", self.dt)
        if self.t_end / self.dt < 2:
            _fail(c, "dt", self.dt, f"a step with at least 2 steps in t_end={self.t_end}")
        if abs(self.t_end / self.dt - round(self.t_end / self.dt)) > 1e-9:
            _fail(c, "dt", self.dt, f"a step that divides t_end={self.t_end} (trajectories would end short of it)")
        _positive_float(c, "ic_box", self.ic_box)
        if self.system == "pendulum" and not (0 < self.max_energy <= 2):
            _fail(c, "max_energy", self.max_energy, "0 < max_energy <= 2 (the pendulum librates only below H = 2)")
        _tuple(c, "split", self.split, "three fractions")
        if (len(self.split) != 3 or any(not _finite(s) or s <= 0 for s in self.split)
                or abs(sum(self.split) - 1) > 1e-9):
            _fail(c, "split", self.split, "three finite fractions > 0 that sum to 1")
        _seed(c, "seed", self.seed)
        if self.system == "kepler":
            if not (_finite(self.r_min) and self.r_min > 0):
                _fail(c, "r_min", self.r_min, "a finite radius > 0 (the potential is singular at r = 0)")
            if not (_finite(self.r_max) and self.r_max >= self.r_min):
                _fail(c, "r_max", self.r_max, f"a finite radius >= r_min={self.r_min}")
            limit = math.sqrt(2) - 1
            if not (isinstance(self.speed_perturbation, (int, float)) and 0 <= self.speed_perturbation < limit):
                _fail(c, "speed_perturbation", self.speed_perturbation,
                      f"0 <= value < {limit:.4f} (sqrt(2) - 1: beyond it an orbit can escape)")
        if self.system == "henon_heiles":
            for name in ("e_min", "e_max"):
                v = getattr(self, name)
                if not (isinstance(v, (int, float)) and 0 < v < 1 / 6):
                    _fail(c, name, v, "an energy in (0, 1/6): the Hénon-Heiles escape energy is 1/6")
            if self.e_max < self.e_min:
                _fail(c, "e_max", self.e_max, f"an energy >= e_min={self.e_min}")
        if min(self.split_counts) < 1:
            _fail(c, "n_trajectories", self.n_trajectories, "enough trajectories for one in every split")

    #: Fields that only matter for one system: the others are left out of its key.
    SYSTEM_FIELDS = {"pendulum": ("ic_box", "max_energy"), "kepler": ("r_min", "r_max", "speed_perturbation"),
                     "henon_heiles": ("e_min", "e_max")}

    def ic_params(self) -> dict:
        """Keyword arguments of the system's initial-condition sampler."""
        if self.system == "kepler":
            return {"r_min": self.r_min, "r_max": self.r_max, "speed_perturbation": self.speed_perturbation}
        if self.system == "henon_heiles":
            return {"e_min": self.e_min, "e_max": self.e_max}
        return {"box": self.ic_box, "max_energy": self.max_energy}

    def key_dict(self) -> dict:
        """The fields that change this config's data (common ones and its system's)."""
        own = set(self.SYSTEM_FIELDS[self.system])
        other = {f for fs in self.SYSTEM_FIELDS.values() for f in fs} - own
        return {k: v for k, v in dataclasses.asdict(self).items() if k not in other}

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


@dataclass(frozen=True, kw_only=True)
class ModelConfig:
    """One architecture (paper §3.2).

    Attributes:
        kind: ``"mlp"`` (Model A: predicts the vector field), ``"hnn"`` (Model B: predicts Ĥ) or
            ``"separable_hnn"`` (Ĥ = T̂(p) + V̂(q), two networks).
        hidden: widths of the hidden layers.
        activation: hidden-layer nonlinearity.
    """

    kind: str
    hidden: tuple[int, ...] = (64, 64, 64)
    activation: str = "tanh"

    def __post_init__(self):
        c = "ModelConfig"
        if self.kind not in MODEL_KINDS:
            _fail(c, "kind", self.kind, f"one of {MODEL_KINDS}")
        if (not isinstance(self.hidden, tuple) or not self.hidden
                or any(isinstance(w, bool) or not isinstance(w, int) or w < 1 for w in self.hidden)):
            _fail(c, "hidden", self.hidden, "a non-empty tuple of integers >= 1")
        if self.activation not in ACTIVATIONS:
            _fail(c, "activation", self.activation, f"one of {ACTIVATIONS}")


@dataclass(frozen=True, kw_only=True)
class TrainConfig:
    """The optimisation protocol (paper §3.3), identical for both models.

    Attributes:
        epochs: passes over the training pairs; the best-validation checkpoint is kept.
        batch_size: mini-batch size.
        lr, beta1, beta2, eps: Adam hyperparameters.
        seed: training seed; seeds the weight initialisation and the batch order.
        n_train_trajectories: use only the first N training trajectories (None: all of them).
        threads: torch threads used while training; fixed so results are bit-reproducible.
        device: ``"cpu"`` (the book's results) or ``"cuda"`` (optional; never required). A CUDA
            result is a different result: the device is part of every stored model's key.
        engine: how the closed-form loss gradient is computed: ``"numpy"`` (the book's path:
            OpenBLAS products and Numba-fused elementwise passes, :mod:`hnnbook.models.npkernels`;
            CPU only), ``"torch_compiled"`` (the torch kernels through ``torch.compile``; CPU only,
            needs a C++ compiler) or ``"torch"`` (the torch kernels, eager; any device). All three
            are the same arithmetic to round-off but not the same bits, so the engine is part of
            every stored model's key.
    """

    epochs: int = 300
    batch_size: int = 512
    lr: float = 1e-3
    beta1: float = 0.9
    beta2: float = 0.999
    eps: float = 1e-8
    seed: int = 42
    n_train_trajectories: int | None = None
    threads: int = 1
    device: str = "cpu"
    engine: str = "numpy"

    def __post_init__(self):
        c = "TrainConfig"
        _positive_int(c, "epochs", self.epochs)
        _positive_int(c, "batch_size", self.batch_size)
        _positive_float(c, "lr", self.lr)
        _positive_float(c, "eps", self.eps)
        for name in ("beta1", "beta2"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v < 1:
                _fail(c, name, v, "a number in [0, 1)")
        _seed(c, "seed", self.seed)
        if self.n_train_trajectories is not None:
            _positive_int(c, "n_train_trajectories", self.n_train_trajectories)
        _positive_int(c, "threads", self.threads)
        if self.device not in DEVICES:
            _fail(c, "device", self.device, f"one of {DEVICES}")
        if self.engine not in ENGINES:
            _fail(c, "engine", self.engine, f"one of {ENGINES}")
        if self.device != "cpu" and self.engine != "torch":
            _fail(c, "engine", self.engine, f"'torch' with device={self.device!r} (the other engines run on the CPU)")


@dataclass(frozen=True, kw_only=True)
class ExperimentConfig:
    """The matched-integrator comparison: data, two models, one protocol, several seeds.

    Attributes:
        name: experiment name; names its folder in the result store.
        data: how the data are generated.
        models: the architectures compared, each trained on the same data and seeds.
        train: the optimisation protocol (its ``seed`` is replaced by each of ``seeds``).
        seeds: training seeds (paper: 42-46).
        horizons: rollout horizons at which metrics are reported (paper: 2-100).
    """

    name: str = "pendulum"
    data: DataConfig = field(default_factory=DataConfig)
    models: tuple[ModelConfig, ...] = (ModelConfig(kind="mlp"), ModelConfig(kind="hnn"))
    train: TrainConfig = field(default_factory=TrainConfig)
    seeds: tuple[int, ...] = (42, 43, 44, 45, 46)
    horizons: tuple[float, ...] = (2.0, 5.0, 10.0, 20.0, 50.0, 100.0)

    def __post_init__(self):
        c = "ExperimentConfig"
        if not isinstance(self.name, str) or not self.name or not self.name.replace("_", "").isalnum():
            _fail(c, "name", self.name, "a non-empty name of letters, digits and '_'")
        _instance(c, "data", self.data, DataConfig)
        _instance(c, "train", self.train, TrainConfig)
        _tuple(c, "models", self.models, "ModelConfig")
        if (not self.models or any(not isinstance(m, ModelConfig) for m in self.models)
                or len({m.kind for m in self.models}) != len(self.models)):
            _fail(c, "models", self.models, "a non-empty tuple of ModelConfig with distinct kinds")
        _tuple(c, "seeds", self.seeds, "integers")
        if not self.seeds or len(set(self.seeds)) != len(self.seeds) or any(
                isinstance(s, bool) or not isinstance(s, int) or not 0 <= s < SEED_LIMIT for s in self.seeds):
            _fail(c, "seeds", self.seeds, "a non-empty tuple of distinct integers in [0, 2**64)")
        _tuple(c, "horizons", self.horizons, "numbers")
        if not self.horizons or any(not _finite(h) or h <= 0 for h in self.horizons):
            _fail(c, "horizons", self.horizons, "a non-empty tuple of finite numbers > 0")
        if list(self.horizons) != sorted(self.horizons):
            _fail(c, "horizons", self.horizons, "horizons in increasing order")
        for h in self.horizons:
            if abs(h / self.data.dt - round(h / self.data.dt)) > 1e-9:
                _fail(c, "horizons", self.horizons, f"multiples of the step dt={self.data.dt}")
        n_train = self.data.split_counts[0]
        k = self.train.n_train_trajectories
        if k is not None and k > n_train:
            _fail(c, "train.n_train_trajectories", k, f"at most the {n_train} training trajectories")

    @property
    def t_max(self) -> float:
        return max(self.horizons)


def profile() -> str:
    """The active profile, from ``HNNBOOK_PROFILE`` (default ``full``: the paper's protocol)."""
    name = os.environ.get("HNNBOOK_PROFILE", "full")
    if name not in PROFILES:
        raise ValueError(f"HNNBOOK_PROFILE={name!r} is invalid: allowed one of {PROFILES}")
    return name


def _shrink(cfg: ExperimentConfig) -> ExperimentConfig:
    """The ``quick`` profile: fewer trajectories, epochs, seeds and a shorter horizon."""
    if profile() == "full":
        return cfg
    return dataclasses.replace(
        cfg,
        data=dataclasses.replace(cfg.data, n_trajectories=20, t_end=2.0),
        train=dataclasses.replace(cfg.train, epochs=3),
        seeds=cfg.seeds[:2],
        horizons=tuple(h for h in cfg.horizons if h <= 10.0) or cfg.horizons[:1],
    )


def pendulum() -> ExperimentConfig:
    """The paper's main pendulum experiment (§3, §4.1-§4.5, §5): 5 seeds x {MLP, HNN}."""
    return _shrink(ExperimentConfig())


def kepler() -> ExperimentConfig:
    """The paper's §6 Kepler experiment: 60 near-circular orbits of T = 6, 6→128³→{6, 1} networks."""
    cfg = ExperimentConfig(
        name="kepler", data=DataConfig(system="kepler", n_trajectories=60, t_end=6.0),
        models=(ModelConfig(kind="mlp", hidden=(128, 128, 128)), ModelConfig(kind="hnn", hidden=(128, 128, 128))),
        horizons=(1.0, 2.0, 5.0, 10.0))
    if profile() == "quick":
        return dataclasses.replace(cfg, data=dataclasses.replace(cfg.data, n_trajectories=20, t_end=2.0),
                                   train=dataclasses.replace(cfg.train, epochs=3), seeds=cfg.seeds[:2],
                                   horizons=(1.0, 2.0))
    return cfg


SEPARABLE = ModelConfig(kind="separable_hnn", hidden=(45, 45, 45))


def separable() -> ExperimentConfig:
    """The separable HNN on the pendulum protocol (future work (a)): 5 seeds, 45-wide twin networks
    (8,552 parameters, 0.3 % below the generic HNN's 8,577)."""
    return _shrink(ExperimentConfig(name="separable", models=(SEPARABLE,)))


def henon_heiles() -> ExperimentConfig:
    """Hénon-Heiles under the pendulum protocol (future work (c)): MLP vs HNN vs separable HNN.

    MLP 4→64³→4 (8,900 parameters), HNN 4→64³→1 (8,705), separable HNN 2 x (2→45³→1) (8,642,
    0.7 % below the HNN: the 45-wide pair matched on the pendulum, kept for both systems).
    """
    return _shrink(ExperimentConfig(
        name="henon_heiles", data=DataConfig(system="henon_heiles"),
        models=(ModelConfig(kind="mlp"), ModelConfig(kind="hnn"), SEPARABLE)))


@dataclass(frozen=True, kw_only=True)
class GridConfig:
    """The model x integrator grid (issue 5 §3): the main experiment's models and the separable
    HNN's, on the same data and seeds, each rolled out by every integrator."""

    main: ExperimentConfig = field(default_factory=ExperimentConfig)
    separable: ExperimentConfig = field(default_factory=lambda: ExperimentConfig(name="separable", models=(SEPARABLE,)))

    def __post_init__(self):
        _instance("GridConfig", "main", self.main, ExperimentConfig)
        _instance("GridConfig", "separable", self.separable, ExperimentConfig)
        if self.main.data != self.separable.data or self.main.seeds != self.separable.seeds:
            _fail("GridConfig", "separable", self.separable.name,
                  "an experiment on the same data and seeds as GridConfig.main")


def integrator_grid() -> GridConfig:
    return GridConfig(main=pendulum(), separable=separable())


def to_json(cfg) -> str:
    """A canonical JSON text of a config (sorted keys), used for hashing and sidecars."""
    return json.dumps(to_dict(cfg), sort_keys=True, separators=(",", ":"))


def to_dict(cfg) -> dict:
    """A config as plain JSON-ready data, with its class name."""
    d = {f.name: (to_dict(v) if dataclasses.is_dataclass(v) else
                  [to_dict(x) if dataclasses.is_dataclass(x) else x for x in v] if isinstance(v, tuple) else v)
         for f in dataclasses.fields(cfg) for v in [getattr(cfg, f.name)]}
    if hasattr(cfg, "key_dict"):
        d = {k: d[k] for k in cfg.key_dict()}
    d["__type__"] = type(cfg).__name__
    return d


def from_dict(d: dict):
    """The config :func:`to_dict` wrote (lists back to tuples), validated on construction.

    Raises:
        ValueError: not a config this version knows, naming the type or field.
    """
    if not isinstance(d, dict) or d.get("__type__") not in _TYPES:
        raise ValueError(f"not a stored config: __type__={d.get('__type__') if isinstance(d, dict) else d!r}; "
                         f"allowed one of {sorted(_TYPES)}")
    cls = _TYPES[d["__type__"]]
    names = {f.name for f in dataclasses.fields(cls)}
    extra = set(d) - names - {"__type__"}
    if extra:
        raise ValueError(f"{cls.__name__}: unknown field(s) {sorted(extra)}")

    def value(v):
        if isinstance(v, dict):
            return from_dict(v)
        if isinstance(v, list):
            return tuple(value(x) for x in v)
        return v

    return cls(**{k: value(v) for k, v in d.items() if k != "__type__"})


@dataclass(frozen=True, kw_only=True)
class SweepConfig:
    """The sample-efficiency sweep (paper §4.6): the main experiment at smaller training budgets.

    Attributes:
        experiment: the base experiment (data, models, protocol, seeds).
        budgets: numbers of training trajectories; each uses the *first* N trajectories of the
            fixed training split, so the subsets are nested.
    """

    experiment: ExperimentConfig = field(default_factory=ExperimentConfig)
    budgets: tuple[int, ...] = (8, 16, 32, 64)

    def __post_init__(self):
        _instance("SweepConfig", "experiment", self.experiment, ExperimentConfig)
        _tuple("SweepConfig", "budgets", self.budgets, "integers")
        n_train = self.experiment.data.split_counts[0]
        if (not self.budgets or list(self.budgets) != sorted(set(self.budgets))
                or any(isinstance(b, bool) or not isinstance(b, int) or not 1 <= b <= n_train for b in self.budgets)):
            _fail("SweepConfig", "budgets", self.budgets,
                  f"increasing distinct integers in 1..{n_train} (the training trajectories)")


def sample_efficiency() -> SweepConfig:
    """The paper's sample-efficiency sweep: N_traj in {8, 16, 32, 64}, 5 seeds, both models."""
    if profile() == "quick":
        return SweepConfig(experiment=pendulum(), budgets=(4, 8))
    return SweepConfig()


_TYPES = {c.__name__: c for c in (DataConfig, ModelConfig, TrainConfig, ExperimentConfig, GridConfig, SweepConfig)}
