"""The data-draw ensemble: the main pendulum experiment on several draws of the data, each model
scored on its draw's 15 test orbits and on a large fresh set of initial conditions.

The paper reports one draw (its Table 4 puts the test energies in [0.041, 0.846]); ours
(``DataConfig.seed = 0``) puts 2 of the 15 test orbits above the highest training energy. Here
the draw is varied (initial conditions and split), and every model is also scored on
``DrawsConfig.fresh`` initial conditions from the same distribution, within its draw's training
energy range, so the noise of 15 test orbits is separated from the noise of training.
"""

from __future__ import annotations

import dataclasses

from hnnbook import config as C
from hnnbook.experiments.declare import Experiment, register
from hnnbook.experiments.ensemble import FRESH_AXIS, member_jobs, score_members
from hnnbook.experiments.trained import Job


def draw(cfg: C.DrawsConfig, data_seed: int) -> C.ExperimentConfig:
    """The base experiment on the draw ``data_seed``."""
    exp = cfg.experiment
    return dataclasses.replace(exp, data=dataclasses.replace(exp.data, seed=data_seed))


def members(cfg: C.DrawsConfig) -> dict:
    """Label -> experiment config of each member."""
    return {k: draw(cfg, k) for k in cfg.data_seeds}


def jobs(cfg: C.DrawsConfig) -> list[Job]:
    return member_jobs(members(cfg))


def compute(cfg: C.DrawsConfig, trained: dict) -> dict:
    """Returns arrays (D draws, M models, S seeds, N test orbits, H horizons):
    ``data_seeds (D,)``, ``horizons``, ``kinds (M,)``; ``h0_test (D, N)``, ``train_h0 (D, 2)``
    (min, max over the training split), ``in_range (D, N)`` (test orbit within it);
    ``test_drift``, ``test_mse`` (D, M, S, N, H) on the test orbits (RK4; NaN from divergence),
    ``test_diverged (D, M, S, N)``; ``fresh_drift``, ``fresh_mse`` (D, M, S, H), the per-seed means
    over the fresh set, ``fresh_diverged (D, M, S)`` how many of it diverged, ``fresh_h0 (D, 2)``
    its energy range; ``val_mse``, ``fit_test_mse`` (D, M, S) derivative MSE.
    """
    return score_members(cfg, members(cfg), "data_seeds", trained)


#: The slowest evaluation (a 1,000-orbit fresh set per draw): evaluated first.
EXPERIMENT = register(Experiment("data_draws", C.data_draws, compute, jobs, doc=__doc__, priority=5,
                                 fresh_axis=FRESH_AXIS))
run, preset = EXPERIMENT.run, EXPERIMENT.preset

#: The same on Kepler (issue 29): its first draw's models are the Kepler experiment's; the arrays
#: add the angular-momentum drift, ``test_dL (D, M, S, N, H)`` and ``fresh_dL (D, M, S, H)``.
KEPLER = register(Experiment(
    "kepler_draws", C.kepler_draws, compute, jobs, priority=2, fresh_axis=FRESH_AXIS,
    doc="The Kepler experiment on 5 draws of the data, each model scored on its draw's test orbits and on "
        "1,000 fresh initial conditions within its training energies (angular-momentum drift included)."))
