"""The round-off ensemble: the main pendulum experiment trained by each engine (NumPy, the book's,
and torch), the same protocol with arithmetic that differs at round-off, each member scored like a
data draw (:func:`hnnbook.experiments.ensemble.score_member`).

The engines compute the same closed-form gradients (tests hold them to 1e-12 per step); over 300
epochs the difference grows until some seeds settle in other minima. This measures how far that
alone moves each headline ratio.
"""

from __future__ import annotations

import dataclasses

from hnnbook import config as C
from hnnbook.experiments.declare import Experiment, register
from hnnbook.experiments.ensemble import FRESH_AXIS, member_jobs, score_members
from hnnbook.experiments.trained import Job


def member(cfg: C.RoundoffConfig, engine: str) -> C.ExperimentConfig:
    """The base experiment trained by ``engine``."""
    exp = cfg.experiment
    return dataclasses.replace(exp, train=dataclasses.replace(exp.train, engine=engine))


def members(cfg: C.RoundoffConfig) -> dict:
    """Label -> experiment config of each member."""
    return {k: member(cfg, k) for k in cfg.engines}


def jobs(cfg: C.RoundoffConfig) -> list[Job]:
    return member_jobs(members(cfg))


def compute(cfg: C.RoundoffConfig, trained: dict) -> dict:
    """Returns ``engines (E,)`` and, stacked over engines, the arrays of
    :func:`hnnbook.experiments.data_draws.run` (``test_drift (E, M, S, N, H)``, ``fresh_mse
    (E, M, S, H)``, ...), with ``horizons`` and ``kinds``."""
    return score_members(cfg, members(cfg), "engines", trained)


EXPERIMENT = register(Experiment("roundoff", C.roundoff, compute, jobs, doc=__doc__, fresh_axis=FRESH_AXIS, priority=3))
run, preset = EXPERIMENT.run, EXPERIMENT.preset
