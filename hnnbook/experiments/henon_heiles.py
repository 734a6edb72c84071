"""Hénon-Heiles: MLP vs HNN vs separable HNN under RK4, and the separable one under Verlet, on a
chaotic system (paper §7, open question (c))."""

from __future__ import annotations

import numpy as np

from hnnbook import config as C
from hnnbook import integrators, metrics
from hnnbook.experiments.declare import Experiment, register
from hnnbook.experiments.skeleton import STRIDE, HeldOut, by_kind_seed


def runs(cfg: C.ExperimentConfig) -> list[tuple[str, str, object]]:
    """``(run, model kind, method)``: each model under RK4, the separable HNN also under Verlet."""
    out = [(m.kind, m.kind, integrators.RK4_METHOD) for m in cfg.models]
    return out + [(f"{m.kind}_verlet", m.kind, integrators.VERLET) for m in cfg.models if m.kind == "separable_hnn"]


def compute(cfg: C.ExperimentConfig, trained: dict) -> dict:
    """Besides drift and trajectory MSE: the valid-prediction time of each rollout
    (:meth:`~hnnbook.experiments.skeleton.HeldOut.valid`), against the same time for the *true*
    system (:meth:`~hnnbook.experiments.skeleton.HeldOut.valid_true`); and seed-0 Poincaré
    sections x = 0, px > 0.

    Returns arrays: ``horizons``, ``h0 (N,)``, ``ref_drift``; per run (:func:`runs`): ``drift``,
    ``mse`` (S, N, H), ``diverged``, ``valid`` (S, N), ``section`` (the first test
    trajectory's (y, py) points, seed 0), ``energy`` (the first seed's running drift);
    ``valid_true (N,)``; ``section_ref``.
    """
    by = {k: t.model for k, t in by_kind_seed(trained).items()}
    ts = HeldOut.of(cfg)
    idx, ref, energy = ts.idx, ts.ref, ts.energy
    out = {"horizons": np.array(cfg.horizons), "h0": energy(ref[0]), "t_fig": ts.t_fig,
           "valid_true": ts.valid_true(cfg.data.seed),
           "section_ref": metrics.poincare_section(ref[:, 0]), "ref_drift": metrics.max_energy_drift(energy(ref), idx)}
    for label, kind, method in runs(cfg):
        stacked, scored = ts.score_seeds([by[kind, s] for s in cfg.seeds], method)
        stacked["valid"] = np.stack([ts.valid(r) for r in scored])
        out[f"section_{label}"] = metrics.poincare_section(scored[0].traj[:, 0])
        out[f"energy_{label}"] = metrics.running_drift(scored[0].energy)[::STRIDE]
        out |= {f"{n}_{label}": v for n, v in stacked.items()}
    return out


#: ``energy_<run>`` holds the running drift |H(t) - H(0)| along the first seed's rollout.
EXPERIMENT = register(Experiment("henon_heiles", C.henon_heiles, compute,
                                 layout={"running_drift": "energy", "valid": "valid", "section": "section"},
                                 doc=__doc__))
run, jobs, preset = EXPERIMENT.run, EXPERIMENT.jobs, EXPERIMENT.preset
