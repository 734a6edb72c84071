"""Error of the RK4 reference trajectories against the exact solutions: the pendulum test set
to T = 100 and the Kepler test set to T = 10. Cheap, so not stored."""

from __future__ import annotations

import numpy as np

from hnnbook import config as C
from hnnbook import exact, metrics
from hnnbook.experiments.skeleton import HeldOut, Result


def run(pend: C.ExperimentConfig | None = None, kep: C.ExperimentConfig | None = None) -> Result:
    """Returns arrays: ``<sys>_horizons``, ``<sys>_state_err`` (H,) max over trajectories of
    ``max_{t<=T} ||x_RK4 - x_exact||``, ``<sys>_drift`` (H,) max RK4 energy drift, and
    ``<sys>_exact_drift`` (H,) the exact solution's own (round-off) drift, for sys in pendulum, kepler.
    """
    out = {}
    for name, cfg, solve in (("pendulum", pend or C.pendulum(), exact.pendulum),
                             ("kepler", kep or C.kepler(), exact.kepler)):
        ts = HeldOut.of(cfg)
        ex = solve(ts.x0.numpy(), np.arange(len(ts.ref)) * ts.dt)
        err = np.maximum.accumulate(np.linalg.norm(ts.ref - ex, axis=-1), axis=0)[ts.idx].max(1)
        out |= {f"{name}_horizons": np.array(cfg.horizons), f"{name}_state_err": err,
                f"{name}_drift": metrics.max_energy_drift(ts.energy(ts.ref), ts.idx).max(0),
                f"{name}_exact_drift": metrics.max_energy_drift(ts.energy(ex), ts.idx).max(0)}
    return Result(config=(pend, kep), arrays=out)
