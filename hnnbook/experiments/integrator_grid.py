"""Every model {MLP, HNN, separable HNN} under every integrator {RK4, velocity Verlet, implicit
midpoint, Tao} on the pendulum test set (paper §7, future work (a)-(b)).

Each cell's flags are what its method declares (``symplectic``, ``symplectic_extended``,
``diagnostic``) for a model that has a Hamiltonian; its cost is the solver's own count of field
evaluations.
"""

from __future__ import annotations

import numpy as np

from hnnbook import config as C
from hnnbook import integrators, metrics
from hnnbook.experiments.declare import Experiment, register
from hnnbook.experiments.skeleton import STRIDE, HeldOut, by_kind_seed
from hnnbook.experiments.trained import Job, experiment_jobs

#: The grid's columns. Verlet runs as itself on a separable model and as the diagnostic on a
#: non-separable one (:func:`method_for`); Tao's method runs on the doubled phase space.
METHODS = {"rk4": integrators.RK4_METHOD, "verlet": integrators.VERLET,
           "implicit_midpoint": integrators.ImplicitMidpoint(), "tao": integrators.Tao()}


def jobs(cfg: C.GridConfig) -> list[Job]:
    """The main experiment's trainings, then the separable HNN's."""
    return experiment_jobs(cfg.main) + experiment_jobs(cfg.separable)


def method_for(column: str, model):
    """The integrator of grid column ``column`` for ``model``."""
    if column == "verlet" and not model.separable:
        return integrators.VERLET_DIAGNOSTIC
    return METHODS[column]


def compute(cfg: C.GridConfig, trained: dict) -> dict:
    """Returns arrays: ``rows``, ``cols``, ``horizons``; ``drift`` and ``mse`` (R, C, S, N, H), NaN
    from the horizon a rollout had diverged at; ``diverged`` (R, C, S, N) its time (inf: never);
    ``symplectic (R, C)`` (the rollout is a symplectic map of the model's Hamiltonian);
    ``extended (R, C)`` (symplectic for the augmented Hamiltonian on the doubled phase space: Tao);
    ``diagnostic (R, C)`` (Verlet on a non-separable field); ``evals (R, C)`` field
    evaluations per step (seed 0); ``curve (R, C, K)`` seed-0 mean running drift for figures.
    """
    main, sep = cfg.main, cfg.separable
    by = {k: t.model for k, t in by_kind_seed(trained).items()}
    rows = [m.kind for m in main.models] + [m.kind for m in sep.models]
    ts = HeldOut.of(main)
    R, K = len(rows), len(METHODS)
    drift = np.empty((R, K, len(main.seeds), len(ts.x0), len(ts.idx)))
    mse = np.empty_like(drift)
    diverged = np.empty(drift.shape[:4])
    curve = np.empty((R, K, (len(ts.ref) - 1) // STRIDE + 1))
    symp, ext, diag = (np.zeros((R, K), bool) for _ in range(3))
    evals = np.zeros((R, K))
    for r, kind in enumerate(rows):
        hamiltonian = kind != "mlp"
        for c, column in enumerate(METHODS):
            seeds = [by[kind, s] for s in main.seeds]
            method = method_for(column, seeds[0])  # a kind's seeds are all separable or none is
            for si, sc in enumerate(ts.score_seeds(seeds, method)[1]):
                drift[r, c, si], mse[r, c, si], diverged[r, c, si] = sc.drift, sc.mse, sc.diverged
                if si == 0:
                    curve[r, c] = metrics.nanmean(metrics.running_drift(sc.energy), 1)[::STRIDE]
                    evals[r, c] = sc.evals_per_step
                    symp[r, c] = hamiltonian and method.symplectic
                    ext[r, c] = hamiltonian and method.symplectic_extended
                    diag[r, c] = method.diagnostic
    return {"rows": np.array(rows), "cols": np.array(list(METHODS)), "horizons": np.array(main.horizons),
            "drift": drift, "mse": mse, "diverged": diverged, "symplectic": symp, "extended": ext,
            "diagnostic": diag, "evals": evals, "curve": curve, "t_fig": ts.t_fig}


EXPERIMENT = register(Experiment("integrator_grid", C.integrator_grid, compute, jobs, doc=__doc__, priority=2))
run, preset = EXPERIMENT.run, EXPERIMENT.preset
