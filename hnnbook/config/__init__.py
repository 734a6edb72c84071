"""Configuration values for every experiment in the book.

Contract: every config is a frozen, keyword-only dataclass that validates itself on
construction and raises a ``ValueError`` naming the field, the value given and what is
allowed. Configs are values: change them with :func:`dataclasses.replace`, hash them with
:func:`to_json`. The profile is read in one place (:func:`profile`) and applied in one
(:func:`apply_profile`).

Modules: :mod:`~hnnbook.config.data` (the data and each system's initial conditions),
:mod:`~hnnbook.config.protocol` (models, training, experiments, sweeps),
:mod:`~hnnbook.config.presets` (the book's experiments under the profile),
:mod:`~hnnbook.config.serial` (JSON); the shared checks are :mod:`hnnbook.validate`.

Paper: §3 (data, models, training protocol, seeds), §4.3 (horizons).
"""

from hnnbook.config.data import SYSTEMS, DataConfig
from hnnbook.config.presets import (
    DOUBLE_PENDULUM_BANDS,
    DOUBLE_PENDULUM_BASELINES,
    KEPLER_BASELINES,
    LADDER_WIDTHS,
    PENDULUM_BASELINES,
    PROFILES,
    QUICK,
    apply_profile,
    baselines_double_pendulum,
    baselines_kepler,
    baselines_pendulum,
    chaos,
    data_draws,
    double_pendulum,
    double_pendulum_bands,
    henon_heiles,
    integrator_grid,
    kepler,
    kepler_draws,
    ladder,
    pendulum,
    profile,
    roundoff,
    sample_efficiency,
    separable,
)
from hnnbook.config.protocol import (
    ACTIVATIONS,
    DEVICES,
    ENGINES,
    LNN_GUARD,
    MODEL_KINDS,
    SEPARABLE,
    BandsConfig,
    ChaosConfig,
    DrawsConfig,
    ExperimentConfig,
    GridConfig,
    ModelConfig,
    RoundoffConfig,
    SweepConfig,
    TrainConfig,
)
from hnnbook.config.serial import from_dict, to_dict, to_json
from hnnbook.validate import SEED_LIMIT

__all__ = ["DOUBLE_PENDULUM_BASELINES", "baselines_double_pendulum", "KEPLER_BASELINES", "LADDER_WIDTHS", "ladder", "PENDULUM_BASELINES", "baselines_kepler", "baselines_pendulum", "BandsConfig", "ChaosConfig", "chaos", "double_pendulum_bands", "ACTIVATIONS", "DEVICES", "ENGINES", "LNN_GUARD", "MODEL_KINDS", "PROFILES", "QUICK", "SEED_LIMIT", "SEPARABLE",
           "SYSTEMS", "DataConfig", "DrawsConfig", "ExperimentConfig", "GridConfig", "ModelConfig",
           "RoundoffConfig", "SweepConfig", "TrainConfig", "apply_profile", "data_draws", "double_pendulum", "DOUBLE_PENDULUM_BANDS", "from_dict", "henon_heiles", "integrator_grid",
           "kepler", "kepler_draws", "pendulum", "profile", "roundoff", "sample_efficiency", "separable", "to_dict", "to_json"]
