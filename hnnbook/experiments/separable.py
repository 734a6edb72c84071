"""The separable HNN trained on the pendulum protocol (paper §7, future work (a)); its rollouts
are scored in :mod:`hnnbook.experiments.integrator_grid`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hnnbook import config as C
from hnnbook.data import generate
from hnnbook.experiments.skeleton import Result, evaluate, fit_mse, train_all
from hnnbook.experiments.trained import Job, experiment_jobs

WHAT = "separable"
preset = C.separable


def jobs(cfg: C.ExperimentConfig) -> list[Job]:
    return experiment_jobs(cfg)


def run(cfg: C.ExperimentConfig | None = None, *, root: Path | None = None, progress=None) -> Result:
    """Returns ``val_mse``, ``test_mse`` (1, S) and ``history`` (1, S, epochs, 2)."""
    cfg = cfg or preset()
    trained = train_all(jobs(cfg), root, progress)

    def compute():
        x_te, y_te = generate(cfg.data).pairs("test")
        ts = list(trained.values())
        return {"val_mse": np.array([[t.best_val for t in ts]]),
                "test_mse": np.array([fit_mse([t.model for t in ts], x_te, y_te)]),
                "history": np.array([[t.history for t in ts]])}

    return evaluate(WHAT, cfg, trained, compute, root)
