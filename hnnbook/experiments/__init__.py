"""Experiments: train (through the store) and evaluate the matched-integrator comparison.

One module per experiment, each declaring an :class:`~hnnbook.experiments.declare.Experiment`
(its name, config, trainings, compute step and that step's version) and registering it:
``pendulum.run(cfg)`` returns a :class:`~hnnbook.experiments.skeleton.Result` of named arrays,
cached in the store under a key of (config, trained-model keys, compute version, numerics version),
and ``pendulum.jobs(cfg)`` lists the trainings it needs, so ``reproduce`` can run them in parallel
before the (cheap) evaluation. :mod:`registry` lists the registered experiments;
:mod:`skeleton` holds the scoring they share; :mod:`trained` puts training behind the store.

Paper: §4.1-§4.5 and §5 (pendulum), §4.6 (sample efficiency), §4.7 (compute cost), §6 (Kepler),
§7 (separable HNN, integrator grid, Hénon-Heiles, the double pendulum and the Lyapunov exponents
of every test set, the SympNet and LNN baselines), and the exact references.
"""

from hnnbook.experiments import (
    baselines,
    chaos,
    compute_cost,
    data_draws,
    declare,
    double_pendulum,
    ensemble,
    exact_reference,
    henon_heiles,
    integrator_grid,
    kepler,
    pendulum,
    protocol,
    registry,
    roundoff,
    sample_efficiency,
    separable,
    skeleton,
    trained,
)
from hnnbook.experiments.declare import Experiment
from hnnbook.experiments.registry import EXPERIMENTS, expected_artifacts
from hnnbook.experiments.skeleton import HeldOut, Result, Rollouts
from hnnbook.experiments.trained import Job, experiment_jobs

__all__ = ["EXPERIMENTS", "Experiment", "HeldOut", "Job", "Result", "Rollouts", "baselines", "chaos", "compute_cost", "data_draws", "declare", "double_pendulum", "ensemble", "exact_reference",
           "expected_artifacts", "experiment_jobs", "henon_heiles", "integrator_grid", "kepler", "pendulum",
           "protocol", "registry", "roundoff", "sample_efficiency", "separable", "skeleton", "trained"]
