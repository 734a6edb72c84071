"""The baselines of :mod:`hnnbook.experiments.baselines` on Kepler (d = 3): MLP, HNN and separable
HNN and the LNN under RK4, the SympNets by their learned maps, the same evaluation with Kepler's
divergence radius."""

from __future__ import annotations

from pathlib import Path

from hnnbook import config as C
from hnnbook.experiments import baselines, kepler
from hnnbook.experiments.skeleton import Result
from hnnbook.experiments.trained import Job, experiment_jobs

WHAT = "baselines_kepler"
preset = C.baselines_kepler


def jobs(cfg: C.ExperimentConfig) -> list[Job]:
    return experiment_jobs(cfg)


def run(cfg: C.ExperimentConfig | None = None, *, root: Path | None = None, progress=None) -> Result:
    """The arrays of :func:`hnnbook.experiments.baselines.run`, on the Kepler test orbits."""
    return baselines.run(cfg or preset(), root=root, progress=progress, what=WHAT, r_min=kepler.R_MIN)
