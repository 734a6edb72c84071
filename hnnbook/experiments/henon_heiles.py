"""Hénon-Heiles: MLP vs HNN vs separable HNN under RK4, and the separable one under Verlet, on a
chaotic system (paper §7, open question (c))."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from hnnbook import config as C
from hnnbook import integrators, metrics
from hnnbook.experiments.skeleton import STRIDE, HeldOut, Result, by_kind_seed, evaluate, rollout, train_all
from hnnbook.experiments.trained import Job, experiment_jobs

WHAT = "henon_heiles"
preset = C.henon_heiles
#: ``energy_<run>`` holds the running drift |H(t) - H(0)| along the first seed's rollout.
LAYOUT = {"running_drift": "energy", "valid": "valid", "section": "section"}


def jobs(cfg: C.ExperimentConfig) -> list[Job]:
    return experiment_jobs(cfg)


def runs(cfg: C.ExperimentConfig) -> list[tuple[str, str, object]]:
    """``(run, model kind, method)``: each model under RK4, the separable HNN also under Verlet."""
    out = [(m.kind, m.kind, integrators.RK4_METHOD) for m in cfg.models]
    return out + [(f"{m.kind}_verlet", m.kind, integrators.VERLET) for m in cfg.models if m.kind == "separable_hnn"]


def run(cfg: C.ExperimentConfig | None = None, *, root: Path | None = None, progress=None,
        threshold: float = 0.1, perturbation: float = 1e-8) -> Result:
    """Besides drift and trajectory MSE: the valid-prediction time (first time ``||x̂ - x|| >
    threshold``) of each rollout, against the same time for the *true* system started
    ``perturbation`` away (its own sensitivity); and seed-0 Poincaré sections x = 0, px > 0.

    Returns arrays: ``horizons``, ``h0 (N,)``, ``ref_drift``; per run (:func:`runs`): ``drift``,
    ``mse`` (S, N, H), ``diverged``, ``valid`` (S, N), ``section`` (the first test
    trajectory's (y, py) points, seed 0), ``energy`` (the first seed's running drift);
    ``valid_true (N,)``; ``section_ref``.
    """
    cfg = cfg or preset()
    trained = train_all(jobs(cfg), root, progress)
    by = {k: t.model for k, t in by_kind_seed(trained).items()}

    def compute():
        ts = HeldOut.of(cfg)
        system, dt, x0, idx, ref, energy = ts.system, ts.dt, ts.x0, ts.idx, ts.ref, ts.energy
        rng = np.random.default_rng(cfg.data.seed)
        d = rng.normal(size=x0.shape)
        x0p = x0 + torch.from_numpy(perturbation * d / np.linalg.norm(d, axis=1, keepdims=True))
        out = {"horizons": np.array(cfg.horizons), "h0": energy(ref[0]), "t_fig": ts.t_fig,
               "valid_true": metrics.valid_time(rollout(system, x0p, cfg.t_max, dt), ref, threshold, dt),
               "section_ref": metrics.poincare_section(ref[:, 0]), "ref_drift": metrics.max_energy_drift(energy(ref), idx)}
        for label, kind, method in runs(cfg):
            stacked, scored = ts.score_seeds([by[kind, s] for s in cfg.seeds], method)
            stacked["valid"] = np.stack([metrics.valid_time(r.traj, ref, threshold, dt) for r in scored])
            out[f"section_{label}"] = metrics.poincare_section(scored[0].traj[:, 0])
            out[f"energy_{label}"] = metrics.running_drift(scored[0].energy)[::STRIDE]
            out |= {f"{n}_{label}": v for n, v in stacked.items()}
        return out

    return evaluate(WHAT, cfg, trained, compute, root, LAYOUT)
