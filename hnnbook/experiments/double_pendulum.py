"""The double pendulum, a non-separable Hamiltonian, in a regular and a chaotic energy band:
MLP, HNN and separable HNN, each under RK4, implicit midpoint and Tao's method, the separable HNN
also under Verlet (paper §7, future work (c)-(d): where architecture and integrator must fit)."""

from __future__ import annotations

import numpy as np

from hnnbook import config as C
from hnnbook import integrators, metrics
from hnnbook.experiments.declare import Experiment, register
from hnnbook.experiments.skeleton import STRIDE, HeldOut, by_kind_seed
from hnnbook.experiments.trained import Job, experiment_jobs

#: The integrators every model runs under (Verlet, for the separable HNN, is added by :func:`runs`).
METHODS = {"rk4": integrators.RK4_METHOD, "implicit_midpoint": integrators.ImplicitMidpoint(),
           "tao": integrators.Tao()}


def jobs(cfg: C.BandsConfig) -> list[Job]:
    """Every band's trainings, band by band."""
    return [j for band in cfg.bands for j in experiment_jobs(band)]


def runs(cfg: C.ExperimentConfig) -> list[tuple[str, str, object]]:
    """``(run, model kind, method)``: every model under every method of :data:`METHODS`, the
    separable HNN also under Verlet (a symplectic map of its own Ĥ)."""
    out = [(f"{m.kind}_{name}", m.kind, method) for m in cfg.models for name, method in METHODS.items()]
    return out + [(f"{m.kind}_verlet", m.kind, integrators.VERLET) for m in cfg.models if m.kind == "separable_hnn"]


def compute(cfg: C.BandsConfig, trained: dict) -> dict:
    """Per band label ``b`` and run ``r`` (:func:`runs`): ``<b>__drift_<r>``, ``<b>__mse_<r>``
    (S, N, H), ``<b>__diverged_<r>`` (S, N), ``<b>__valid_<r>`` (S, N) the valid-prediction time
    (:meth:`~hnnbook.experiments.skeleton.HeldOut.valid`), ``<b>__evals_<r>`` field evaluations per step (seed 0),
    ``<b>__curve_<r>`` the first seed's mean running drift; per band ``<b>__h0``, ``<b>__ref_drift``,
    ``<b>__valid_true`` (:meth:`~hnnbook.experiments.skeleton.HeldOut.valid_true`). ``labels``,
    ``runs``, ``horizons``, ``t_fig``.
    """
    by = {}
    for band in cfg.bands:
        sub = {j: t for j, t in trained.items() if j.data == band.data}
        by[band.name] = {k: t.model for k, t in by_kind_seed(sub).items()}
    first = cfg.bands[0]
    out = {"labels": np.array(cfg.labels), "runs": np.array([r for r, _, _ in runs(first)]),
           "horizons": np.array(first.horizons)}
    for label, band in zip(cfg.labels, cfg.bands, strict=True):
        ts = HeldOut.of(band)
        p = f"{label}__"
        out |= {f"{p}h0": ts.energy(ts.ref[0]), f"{p}ref_drift": metrics.max_energy_drift(ts.energy(ts.ref), ts.idx),
                f"{p}valid_true": ts.valid_true(band.data.seed)}
        out["t_fig"] = ts.t_fig
        for name, kind, method in runs(band):
            _, scored = ts.score_seeds([by[band.name][kind, s] for s in band.seeds], method)
            out |= {f"{p}drift_{name}": np.stack([s.drift for s in scored]),
                    f"{p}mse_{name}": np.stack([s.mse for s in scored]),
                    f"{p}diverged_{name}": np.stack([s.diverged for s in scored]),
                    f"{p}valid_{name}": np.stack([ts.valid(s) for s in scored]),
                    f"{p}evals_{name}": np.array(scored[0].evals_per_step),
                    f"{p}curve_{name}": metrics.nanmean(metrics.running_drift(scored[0].energy), 1)[::STRIDE]}
    return out


EXPERIMENT = register(Experiment("double_pendulum", C.double_pendulum_bands, compute, jobs, doc=__doc__, priority=3))
run, preset = EXPERIMENT.run, EXPERIMENT.preset
