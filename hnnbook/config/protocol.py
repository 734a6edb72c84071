"""The protocol: models, optimisation, experiments and the sweeps built from them (paper §3.2-§3.3,
§4.3, §4.6)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from hnnbook import kinds
from hnnbook import validate as v
from hnnbook.config.data import DataConfig

#: The registered model kinds' names (:data:`hnnbook.kinds.KINDS`, a live view: a kind registered
#: later is valid too).
MODEL_KINDS = kinds.KINDS.keys()
#: The LNN's singular-Hessian guard when a config names none (:attr:`ModelConfig.guard`).
LNN_GUARD = kinds.LNN_GUARD
ACTIVATIONS = ("tanh",)
#: Bounds of a model's sizes (:attr:`ModelConfig.sizes`): at most this many entries, each at most this wide, and
#: hidden-to-hidden weights (the sum of neighbouring widths' products) at most 2**27 (1 GiB of
#: float64), so a size that cannot be built is refused here, not by the allocator (the book's
#: widest entry is 867, the Kepler G-SympNet's modules).
MAX_LAYERS, MAX_WIDTH, MAX_PRODUCTS = 64, 2 ** 16, 2 ** 27
DEVICES = ("cpu", "cuda")
#: How a training step is computed (:attr:`TrainConfig.engine`).
ENGINES = ("numpy", "torch_compiled", "torch")


@dataclass(frozen=True, kw_only=True)
class ModelConfig:
    """One architecture (paper §3.2).

    Attributes:
        kind: a registered model kind (:data:`hnnbook.kinds.KINDS`): ``"mlp"`` (Model A: predicts
            the vector field), ``"hnn"`` (Model B: predicts Ĥ), ``"separable_hnn"`` (Ĥ = T̂(p) +
            V̂(q), two networks), ``"lnn"`` (a Lagrangian network L̂(q, q̇)), ``"g_sympnet"`` or
            ``"la_sympnet"`` (SympNets: learned symplectic maps).
        hidden: layer widths, for the kinds made of layers (MLP, HNN, separable HNN, LNN).
        module_widths: a G-SympNet's gradient modules' widths, one entry per module.
        sublayer_counts: an LA-SympNet's linear sublayer counts, one entry per layer's linear
            module (a final linear module has ``sublayer_counts[-1]`` sublayers).

            A kind uses the one of these three its record names (:attr:`hnnbook.kinds.Kind.sizes`;
            None: the record's default) and leaves the other two None; :attr:`sizes` is its value.
            The store key holds it under ``hidden`` whatever the kind, so no key moved when the
            three meanings got their own fields.
        activation: hidden-layer nonlinearity.
        guard: an LNN's singular-Hessian guard (:mod:`hnnbook.models.lnn`): its Euler–Lagrange
            solve is exact where every |eigenvalue| of ∂²L̂/∂q̇² is at least ``guard``. ``None``
            means the kind's default (:attr:`hnnbook.kinds.Kind.guard`, :data:`LNN_GUARD` for an
            LNN); a kind without a default has none. It changes what the
            LNN learns, so it is part of the LNN's key.
    """

    kind: str
    hidden: tuple[int, ...] | None = None
    module_widths: tuple[int, ...] | None = None
    sublayer_counts: tuple[int, ...] | None = None
    activation: str = "tanh"
    guard: float | None = None

    def __post_init__(self):
        c = "ModelConfig"
        if self.kind not in kinds.KINDS:
            v.fail(c, "kind", self.kind, f"one of {tuple(kinds.KINDS)}")
        record = kinds.KINDS[self.kind]
        for name in kinds.SIZE_FIELDS:
            if name != record.sizes and getattr(self, name) is not None:
                v.fail(c, name, getattr(self, name), f"None for kind {self.kind!r}: its sizes are "
                       f"{record.sizes} ({kinds.SIZE_FIELDS[record.sizes]})")
        if getattr(self, record.sizes) is None:
            object.__setattr__(self, record.sizes, record.default_sizes)
        sizes = self.sizes
        if (not isinstance(sizes, tuple) or not 1 <= len(sizes) <= MAX_LAYERS
                or any(isinstance(w, bool) or not isinstance(w, int) or not 1 <= w <= MAX_WIDTH for w in sizes)
                or sum(a * b for a, b in zip(sizes, sizes[1:], strict=False)) > MAX_PRODUCTS):
            v.fail(c, record.sizes, sizes, f"a tuple of 1 to {MAX_LAYERS} integers in [1, {MAX_WIDTH}] whose "
                                           f"neighbours' products sum to at most {MAX_PRODUCTS} (a model that fits "
                                           "in memory)")
        if self.activation not in ACTIVATIONS:
            v.fail(c, "activation", self.activation, f"one of {ACTIVATIONS}")
        default_guard = kinds.KINDS[self.kind].guard
        if default_guard is not None:
            if self.guard is None:
                object.__setattr__(self, "guard", default_guard)
            v.positive_float(c, "guard", self.guard)
            object.__setattr__(self, "guard", float(self.guard))  # 1 and 1.0: one config, one key
        elif self.guard is not None:
            v.fail(c, "guard", self.guard, f"None for kind {self.kind!r} (only a kind with a default guard, an LNN, "
                                           "has a singular-Hessian guard)")

    @classmethod
    def of(cls, kind: str, sizes: tuple[int, ...], **rest) -> ModelConfig:
        """The config of ``kind`` with ``sizes`` in the field its record names (for code over every kind)."""
        if kind not in kinds.KINDS:
            v.fail("ModelConfig", "kind", kind, f"one of {tuple(kinds.KINDS)}")
        return cls(kind=kind, **{kinds.KINDS[kind].sizes: sizes}, **rest)

    @property
    def sizes(self) -> tuple[int, ...]:
        """The kind's sizes: its layer widths, module widths or sublayer counts (its record says which)."""
        return getattr(self, kinds.KINDS[self.kind].sizes)

    def __repr__(self) -> str:
        # the kind's own size field, and ``guard`` only where it means something (an LNN)
        shown = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if getattr(self, f.name) is not None}
        return f"ModelConfig({', '.join(f'{k}={v!r}' for k, v in shown.items())})"

    def key_dict(self) -> dict:
        """The fields that change this model, as the keys were made: the sizes under ``hidden``
        whatever the kind, ``guard`` only for an LNN (so the other kinds' keys are those they had
        before either change)."""
        d = {"kind": self.kind, "hidden": self.sizes, "activation": self.activation, "guard": self.guard}
        if self.guard is None:
            del d["guard"]
        return d

    @classmethod
    def from_key_dict(cls, d: dict) -> ModelConfig:
        """The config :meth:`key_dict` wrote (its ``hidden`` back into the kind's own size field)."""
        d = dict(d)
        field = kinds.KINDS[d["kind"]].sizes if d.get("kind") in kinds.KINDS else "hidden"
        if "hidden" in d:
            d[field] = d.pop("hidden")
        extra = set(d) - {f.name for f in dataclasses.fields(cls)}
        if extra:
            raise ValueError(f"ModelConfig: unknown field(s) {sorted(extra)}")
        return cls(**d)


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
        v.positive_int(c, "epochs", self.epochs)
        v.positive_int(c, "batch_size", self.batch_size)
        v.positive_float(c, "lr", self.lr)
        v.positive_float(c, "eps", self.eps)
        for name in ("beta1", "beta2"):
            beta = getattr(self, name)
            if isinstance(beta, bool) or not isinstance(beta, (int, float)) or not 0 <= beta < 1:
                v.fail(c, name, beta, "a number in [0, 1)")
        v.seed(c, "seed", self.seed)
        if self.n_train_trajectories is not None:
            v.positive_int(c, "n_train_trajectories", self.n_train_trajectories)
        v.positive_int(c, "threads", self.threads)
        if self.device not in DEVICES:
            v.fail(c, "device", self.device, f"one of {DEVICES}")
        if self.engine not in ENGINES:
            v.fail(c, "engine", self.engine, f"one of {ENGINES}")
        if self.device != "cpu" and self.engine != "torch":
            v.fail(c, "engine", self.engine, f"'torch' with device={self.device!r} (the other engines run on the CPU)")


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
            v.fail(c, "name", self.name, "a non-empty name of letters, digits and '_'")
        v.instance(c, "data", self.data, DataConfig)
        v.instance(c, "train", self.train, TrainConfig)
        v.tuple_of(c, "models", self.models, "ModelConfig")
        if (not self.models or any(not isinstance(m, ModelConfig) for m in self.models)
                or len({m.kind for m in self.models}) != len(self.models)):
            v.fail(c, "models", self.models, "a non-empty tuple of ModelConfig with distinct kinds")
        v.tuple_of(c, "seeds", self.seeds, "integers")
        if not self.seeds or len(set(self.seeds)) != len(self.seeds) or any(
                isinstance(s, bool) or not isinstance(s, int) or not 0 <= s < v.SEED_LIMIT for s in self.seeds):
            v.fail(c, "seeds", self.seeds, "a non-empty tuple of distinct integers in [0, 2**64)")
        v.tuple_of(c, "horizons", self.horizons, "numbers")
        if not self.horizons or any(not v.finite(h) or h <= 0 for h in self.horizons):
            v.fail(c, "horizons", self.horizons, "a non-empty tuple of finite numbers > 0")
        if list(self.horizons) != sorted(self.horizons):
            v.fail(c, "horizons", self.horizons, "horizons in increasing order")
        for h in self.horizons:
            if abs(h / self.data.dt - round(h / self.data.dt)) > 1e-9:
                v.fail(c, "horizons", self.horizons, f"multiples of the step dt={self.data.dt}")
        n_train = self.data.split_counts[0]
        k = self.train.n_train_trajectories
        if k is not None and k > n_train:
            v.fail(c, "train.n_train_trajectories", k, f"at most the {n_train} training trajectories")

    @property
    def t_max(self) -> float:
        return max(self.horizons)


#: The separable HNN: two 45-wide networks (8,552 parameters, 0.3 % below the generic HNN's 8,577).
SEPARABLE = ModelConfig(kind="separable_hnn", hidden=(45, 45, 45))


@dataclass(frozen=True, kw_only=True)
class GridConfig:
    """The model x integrator grid (issue 5 §3): the main experiment's models and the separable
    HNN's, on the same data and seeds, each rolled out by every integrator."""

    main: ExperimentConfig = field(default_factory=ExperimentConfig)
    separable: ExperimentConfig = field(default_factory=lambda: ExperimentConfig(name="separable", models=(SEPARABLE,)))

    def __post_init__(self):
        v.instance("GridConfig", "main", self.main, ExperimentConfig)
        v.instance("GridConfig", "separable", self.separable, ExperimentConfig)
        if self.main.data != self.separable.data or self.main.seeds != self.separable.seeds:
            v.fail("GridConfig", "separable", self.separable.name,
                  "an experiment on the same data and seeds as GridConfig.main")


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
        v.instance("SweepConfig", "experiment", self.experiment, ExperimentConfig)
        v.tuple_of("SweepConfig", "budgets", self.budgets, "integers")
        n_train = self.experiment.data.split_counts[0]
        if (not self.budgets or list(self.budgets) != sorted(set(self.budgets))
                or any(isinstance(b, bool) or not isinstance(b, int) or not 1 <= b <= n_train for b in self.budgets)):
            v.fail("SweepConfig", "budgets", self.budgets,
                  f"increasing distinct integers in 1..{n_train} (the training trajectories)")


@dataclass(frozen=True, kw_only=True)
class DrawsConfig:
    """The data-draw ensemble: the main experiment repeated on other draws of the data (initial
    conditions and split, ``DataConfig.seed``), every model also scored on a large fresh set of
    initial conditions from the same distribution, within each draw's training energy range.

    Attributes:
        experiment: the base experiment (its data seed is replaced by each of ``data_seeds``).
        data_seeds: the draws; the first is the committed main experiment's.
        fresh: initial conditions in each draw's fresh evaluation set.
        fresh_seed: the seed of the fresh initial conditions (the same pool for every draw).
    """

    experiment: ExperimentConfig = field(default_factory=ExperimentConfig)
    data_seeds: tuple[int, ...] = (0, 1, 2, 3, 4)
    fresh: int = 1000
    fresh_seed: int = 20261214

    def __post_init__(self):
        c = "DrawsConfig"
        v.instance(c, "experiment", self.experiment, ExperimentConfig)
        v.tuple_of(c, "data_seeds", self.data_seeds, "integers")
        if not self.data_seeds or len(set(self.data_seeds)) != len(self.data_seeds) or any(
                isinstance(s, bool) or not isinstance(s, int) or not 0 <= s < v.SEED_LIMIT for s in self.data_seeds):
            v.fail(c, "data_seeds", self.data_seeds, "a non-empty tuple of distinct integers in [0, 2**64)")
        v.fresh_set(c, self)


@dataclass(frozen=True, kw_only=True)
class RoundoffConfig:
    """The round-off ensemble: the main experiment trained by each engine, the same protocol with
    arithmetic that differs at round-off, scored like a data draw (on the test orbits and a fresh
    set of ``fresh`` initial conditions, seed ``fresh_seed``).

    Attributes:
        experiment: the base experiment (its engine is replaced by each of ``engines``).
        engines: members of the ensemble (:data:`ENGINES`); the first is the committed one's.
    """

    experiment: ExperimentConfig = field(default_factory=ExperimentConfig)
    engines: tuple[str, ...] = ("numpy", "torch")
    fresh: int = 1000
    fresh_seed: int = 20261214

    def __post_init__(self):
        c = "RoundoffConfig"
        v.instance(c, "experiment", self.experiment, ExperimentConfig)
        v.tuple_of(c, "engines", self.engines, "engine names")
        if not self.engines or len(set(self.engines)) != len(self.engines) or any(e not in ENGINES for e in self.engines):
            v.fail(c, "engines", self.engines, f"distinct names from {ENGINES}")
        v.fresh_set(c, self)


@dataclass(frozen=True, kw_only=True)
class BandsConfig:
    """One system's experiment in several energy bands, each under the same protocol (the double
    pendulum's regular and chaotic bands).

    Attributes:
        bands: one experiment per band.
        labels: the bands' names, in the same order (``"regular"``, ``"chaotic"``).
    """

    bands: tuple[ExperimentConfig, ...]
    labels: tuple[str, ...]

    def __post_init__(self):
        c = "BandsConfig"
        v.tuple_of(c, "bands", self.bands, "ExperimentConfig")
        if not self.bands or any(not isinstance(b, ExperimentConfig) for b in self.bands):
            v.fail(c, "bands", self.bands, "a non-empty tuple of ExperimentConfig")
        v.tuple_of(c, "labels", self.labels, "names")
        if (len(self.labels) != len(self.bands) or len(set(self.labels)) != len(self.labels)
                or any(not isinstance(x, str) or not x.isidentifier() for x in self.labels)):
            v.fail(c, "labels", self.labels, f"{len(self.bands)} distinct identifiers, one per band")


@dataclass(frozen=True, kw_only=True)
class ChaosConfig:
    """How chaotic each band's test orbits are: the maximal Lyapunov exponent of the true system
    (:mod:`hnnbook.lyapunov`) along every test orbit of each data config.

    Attributes:
        bands: the data whose test orbits are measured, one per band.
        labels: the bands' names.
        t_max: the orbit length T of each estimate (λ at T/2 is the convergence check).
        renorm: time between renormalisations; d0: the companion's separation after each.
        floor, drift: an orbit is chaotic when λ(T) > floor and |λ(T) − λ(T/2)| <= drift λ(T)
            (our classification: the paper gives none).
    """

    bands: tuple[DataConfig, ...]
    labels: tuple[str, ...]
    t_max: float = 500.0
    renorm: float = 1.0
    d0: float = 1e-8
    floor: float = 0.02
    drift: float = 0.25

    def __post_init__(self):
        c = "ChaosConfig"
        v.tuple_of(c, "bands", self.bands, "DataConfig")
        if not self.bands or any(not isinstance(b, DataConfig) for b in self.bands):
            v.fail(c, "bands", self.bands, "a non-empty tuple of DataConfig")
        if len(self.labels) != len(self.bands) or len(set(self.labels)) != len(self.labels):
            v.fail(c, "labels", self.labels, f"{len(self.bands)} distinct names, one per band")
        for name in ("t_max", "renorm", "d0", "floor", "drift"):
            v.positive_float(c, name, getattr(self, name))
        if self.t_max < 2 * self.renorm:
            v.fail(c, "t_max", self.t_max, f"at least 2 renormalisations (>= {2 * self.renorm})")
