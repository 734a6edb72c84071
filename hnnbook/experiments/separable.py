"""The separable HNN trained on the pendulum protocol (paper §7, future work (a)); its rollouts
are scored in :mod:`hnnbook.experiments.integrator_grid`."""

from __future__ import annotations

import numpy as np

from hnnbook import config as C
from hnnbook.data import generate
from hnnbook.experiments.declare import Experiment, register
from hnnbook.experiments.skeleton import fit_mse


def compute(cfg: C.ExperimentConfig, trained: dict) -> dict:
    """Returns ``val_mse``, ``test_mse`` (1, S) and ``history`` (1, S, epochs, 2)."""
    x_te, y_te = generate(cfg.data).pairs("test")
    ts = list(trained.values())
    return {"val_mse": np.array([[t.best_val for t in ts]]),
            "test_mse": np.array([fit_mse([t.model for t in ts], x_te, y_te)]),
            "history": np.array([[t.history for t in ts]])}


EXPERIMENT = register(Experiment("separable", C.separable, compute, doc=__doc__))
run, jobs, preset = EXPERIMENT.run, EXPERIMENT.jobs, EXPERIMENT.preset
