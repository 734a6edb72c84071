"""Sample efficiency: both models trained at each budget of training trajectories (paper §4.6, Table 5)."""

from __future__ import annotations

import numpy as np

from hnnbook import config as C
from hnnbook.data import generate
from hnnbook.experiments.declare import Experiment, register
from hnnbook.experiments.skeleton import fit_mse
from hnnbook.experiments.trained import Job, experiment_jobs


def jobs(cfg: C.SweepConfig) -> list[Job]:
    """Every model x seed at every budget."""
    return [j for n in cfg.budgets for j in experiment_jobs(cfg.experiment, n)]


def compute(cfg: C.SweepConfig, trained: dict) -> dict:
    """Test derivative MSE of both models at each training budget.

    Returns arrays: ``budgets (B,)``, ``test_mse (B, M, S)``, ``val_mse (B, M, S)``.
    """
    exp = cfg.experiment
    x_te, y_te = generate(exp.data).pairs("test")
    per = {(j.train.n_train_trajectories, j.model.kind, j.train.seed): t for j, t in trained.items()}
    cell = [[[per[n, m.kind, s] for s in exp.seeds] for m in exp.models] for n in cfg.budgets]
    return {"budgets": np.array(cfg.budgets),
            "test_mse": np.array([[fit_mse([t.model for t in row], x_te, y_te) for row in b] for b in cell]),
            "val_mse": np.array([[[t.best_val for t in row] for row in b] for b in cell])}


EXPERIMENT = register(Experiment("sample_efficiency", C.sample_efficiency, compute, jobs, doc=__doc__))
run, preset = EXPERIMENT.run, EXPERIMENT.preset
