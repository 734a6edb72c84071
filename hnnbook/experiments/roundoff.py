"""The round-off ensemble: the main pendulum experiment trained by each engine (NumPy, the book's,
and torch), the same protocol with arithmetic that differs at round-off, each member scored like a
data draw (:func:`hnnbook.experiments.ensemble.score_member`).

The engines compute the same closed-form gradients (tests hold them to 1e-12 per step); over 300
epochs the difference grows until some seeds settle in other minima. This measures how far that
alone moves each headline ratio.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from hnnbook import config as C
from hnnbook.experiments.ensemble import run_ensemble
from hnnbook.experiments.skeleton import Result
from hnnbook.experiments.trained import Job, experiment_jobs

WHAT = "roundoff"
preset = C.roundoff


def member(cfg: C.RoundoffConfig, engine: str) -> C.ExperimentConfig:
    """The base experiment trained by ``engine``."""
    exp = cfg.experiment
    return dataclasses.replace(exp, train=dataclasses.replace(exp.train, engine=engine))


def jobs(cfg: C.RoundoffConfig) -> list[Job]:
    return [j for e in cfg.engines for j in experiment_jobs(member(cfg, e))]


def run(cfg: C.RoundoffConfig | None = None, *, root: Path | None = None, progress=None) -> Result:
    """Returns ``engines (E,)`` and, stacked over engines, the arrays of
    :func:`hnnbook.experiments.data_draws.run` (``test_drift (E, M, S, N, H)``, ``fresh_mse
    (E, M, S, H)``, ...), with ``horizons`` and ``kinds``."""
    cfg = cfg or preset()
    return run_ensemble(WHAT, cfg, {e: member(cfg, e) for e in cfg.engines}, "engines", root, progress)
