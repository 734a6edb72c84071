"""The baselines the paper names (§7, limitation (ii)) beside its own models, on the pendulum and on
Kepler: MLP, HNN and separable HNN rolled out by RK4 (the matched integrator), the Lagrangian
network by the same RK4, and the two SympNets by iterating their learned maps at the same step (the
one place where no integrator can be shared: what is compared is the rollout from the same test
initial conditions at the same Δt, for the same horizons).

Four stored experiments share this evaluation (:func:`compute`), each an
:class:`~hnnbook.experiments.declare.Experiment` of its own config: :data:`EXPERIMENT`
(``baselines_pendulum``), :data:`KEPLER` (``baselines_kepler``) and the two bands of
:data:`DOUBLE_PENDULUM`. The ladder between the MLP and the HNN (:data:`LADDER`, issue 31) adds to
it Verlet rollouts of the separable rungs and, on Kepler, the angular-momentum drift
(:func:`ladder_compute`)."""

from __future__ import annotations

from functools import partial

import numpy as np
import torch

from hnnbook import config as C
from hnnbook import integrators, metrics
from hnnbook.experiments.declare import Experiment, register
from hnnbook.experiments.ensemble import fresh_set
from hnnbook.experiments.skeleton import STRIDE, HeldOut, by_kind_seed, rollout
from hnnbook.models import lnn

#: The model kinds that are maps, rolled out by :data:`hnnbook.integrators.LEARNED_MAP`.
MAPS = ("g_sympnet", "la_sympnet")
#: The LNN's rollout states checked for its singular-Hessian guard: every GUARD_STRIDE-th step.
GUARD_STRIDE = 10


def method_of(kind: str):
    """How a model of ``kind`` is rolled out: its own map (SympNets) or the matched RK4."""
    return integrators.LEARNED_MAP if kind in MAPS else integrators.RK4_METHOD


def symplectic_defect(model, x: torch.Tensor) -> float:
    """max over the states ``x`` of ``|JᵀΩJ − Ω|`` for the Jacobian J of the model's map."""
    d = model.dim
    om = torch.zeros(2 * d, 2 * d, dtype=torch.float64)
    om[:d, d:], om[d:, :d] = torch.eye(d), -torch.eye(d)
    worst = 0.0
    for xi in x:
        J = torch.autograd.functional.jacobian(lambda z: model.flow_map(z.unsqueeze(0)).squeeze(0), xi)
        worst = max(worst, float((J.T @ om @ J - om).abs().max()))
    return worst


def _before_divergence(s) -> np.ndarray:
    """Every :data:`GUARD_STRIDE`-th state of a scored rollout ``(K, 2d)``, each orbit's only before
    it diverged (a diverged state is no state of the model's dynamics, and may be NaN)."""
    steps = np.arange(0, s.traj.shape[0], GUARD_STRIDE)
    keep = steps[:, None] < s.first[None, :]
    return np.ascontiguousarray(s.traj[steps][keep])


def compute(cfg: C.ExperimentConfig, trained: dict) -> dict:
    """Per model kind ``k``: ``drift_k``, ``mse_k`` (S, N, H), ``diverged_k`` (S, N), ``valid_k``
    (S, N) the valid-prediction time (:meth:`~hnnbook.experiments.skeleton.HeldOut.valid`), ``curve_k`` (S, K) each
    seed's mean running drift over the test orbits every :data:`STRIDE` steps, ``evals_k`` field
    evaluations (or map applications) per step, ``train_seconds_k``, ``cpu_k`` (the CPUs its
    trainings ran on, from the sidecars), ``best_val_k`` (S,),
    ``n_parameters_k``, and for a SympNet ``symplectic_k`` (S,) its map's largest symplecticity
    defect at the test initial conditions. Also ``kinds``, ``horizons``, ``h0``, ``ref_drift``,
    ``t_fig`` and ``lnn_guard`` (the LNN's singular-Hessian guard); ``guarded_lnn`` (S,) the
    fraction of each LNN's rollout states (every :data:`GUARD_STRIDE` steps, before any divergence) where that guard set
    the field, and ``hessian_lnn`` (S,) the median there of the smallest |eigenvalue| of
    ∂²L̂/∂q̇². A rollout has diverged by the system's own ``divergence_radius`` too (Kepler's)."""
    return _scored(cfg, trained, HeldOut.of(cfg))[0]


def _scored(cfg: C.ExperimentConfig, trained: dict, ts: HeldOut, keep: bool = False) -> tuple[dict, dict]:
    """:func:`compute`'s arrays on the held-out set ``ts``, and (``keep``) each kind's scored
    rollouts by kind, for what :func:`ladder_compute` measures along them (else ``{}``)."""
    by = by_kind_seed(trained)
    runs = {}
    out = {"kinds": np.array([m.kind for m in cfg.models]), "horizons": np.array(cfg.horizons),
           "h0": ts.energy(ts.ref[0]), "ref_drift": metrics.max_energy_drift(ts.energy(ts.ref), ts.idx),
           "t_fig": ts.t_fig, "lnn_guard": np.array(next((m.guard for m in cfg.models if m.kind == "lnn"), np.nan))}
    for m in cfg.models:
        k = m.kind
        tms = [by[k, s] for s in cfg.seeds]
        stacked, scored = ts.score_seeds([t.model for t in tms], method_of(k))
        if keep:
            runs[k] = scored
        out |= {f"{n}_{k}": v for n, v in stacked.items()}
        out |= {f"valid_{k}": np.stack([ts.valid(s) for s in scored]),
                f"curve_{k}": np.stack([metrics.nanmean(metrics.running_drift(s.energy), 1)[::STRIDE]
                                        for s in scored]),
                f"evals_{k}": np.array(scored[0].evals_per_step),
                f"train_seconds_{k}": np.array([t.meta["train_seconds"] for t in tms]),
                f"cpu_{k}": np.array(sorted({str(t.meta.get("platform", {}).get("cpu", "unknown")) for t in tms})),
                f"best_val_{k}": np.array([t.best_val for t in tms]),
                f"n_parameters_{k}": np.array(tms[0].meta["n_parameters"])}
        if k in MAPS:
            out[f"symplectic_{k}"] = np.array([symplectic_defect(t.model, ts.x0) for t in tms])
        if k == "lnn":  # where along its own rollouts the guard, not the Euler–Lagrange solve, set the field
            states = [torch.from_numpy(_before_divergence(s)) for s in scored]
            checked = [lnn.guarded(t.model, x) for t, x in zip(tms, states, strict=True)]
            out["guarded_lnn"] = np.array([float(g.double().mean()) for g, _ in checked])
            out["hessian_lnn"] = np.array([float(low.median()) for _, low in checked])
    return out, runs


EXPERIMENT = register(Experiment("baselines_pendulum", C.baselines_pendulum, compute,
                                 doc="The baselines on the pendulum: MLP, HNN, separable HNN, SympNets and LNN.",
                                 priority=3))
run, jobs, preset = EXPERIMENT.run, EXPERIMENT.jobs, EXPERIMENT.preset
#: ``baselines_kepler``: the baselines on Kepler (:func:`hnnbook.config.baselines_kepler`).
KEPLER = register(Experiment("baselines_kepler", C.baselines_kepler, compute,
                             doc="The baselines on Kepler: MLP, HNN, separable HNN, SympNets and LNN at the Kepler widths."))
#: ``baselines_double_pendulum_<band>``: the SympNets on the double pendulum, one per energy band.
DOUBLE_PENDULUM = {band: register(Experiment(f"baselines_double_pendulum_{band}",
                                             partial(C.baselines_double_pendulum, band), compute,
                                             doc=f"The SympNets on the double pendulum ({band} band) beside chapter 14's models.",
                                             priority=1))
                   for band in C.DOUBLE_PENDULUM_BANDS}


#: The ladder systems scored on a fresh set too (our choice: the pendulum, where the book's other
#: fresh sets are), and its size and generator seed (the data draws' pool, chapter 13).
LADDER_FRESH = {"pendulum": 1000}
FRESH_SEED = 20261214


def ladder_compute(cfg: C.ExperimentConfig, trained: dict) -> dict:
    """:func:`compute`, and per separable rung ``k`` (its q-part of p alone, its p-part of q alone:
    the Newtonian net, the separable HNN) the same arrays of its velocity-Verlet rollout under
    ``<name>_<k>_verlet``; on a system with angular momentum, ``dL_<run>`` (S, N, H) its largest
    drift up to each horizon (NaN once diverged), and ``ref_dL`` (N, H) the RK4 reference's. On a
    system of :data:`LADDER_FRESH`, per kind ``fresh_drift_<k>`` and ``fresh_mse_<k>`` (S, H), each
    seed's mean over the fresh initial conditions (those whose H0 lies in the training range) that
    had not diverged, ``fresh_diverged_<k>`` (S,) how many had, and ``fresh_h0`` their H0 range."""
    ts = HeldOut.of(cfg)
    ang = getattr(ts.system, "angular_momentum", None)
    out, scored_rk = _scored(cfg, trained, ts, keep=ang is not None)  # dL needs the paths
    by = by_kind_seed(trained)
    if cfg.data.system in LADDER_FRESH:
        out |= _fresh(cfg, by, ts, LADDER_FRESH[cfg.data.system])
    if ang is not None:
        out["ref_dL"] = metrics.max_vector_drift(ang(torch.from_numpy(ts.ref)).numpy(), ts.idx)
    for m in cfg.models:
        k = m.kind
        models = [by[k, s].model for s in cfg.seeds]
        runs = {k: scored_rk.pop(k)} if ang is not None else {}
        if getattr(models[0], "separable", False) and k not in MAPS:
            stacked, scored = ts.score_seeds(models, integrators.VERLET)
            out |= {f"{n}_{k}_verlet": v for n, v in stacked.items()}
            out |= {f"valid_{k}_verlet": np.stack([ts.valid(s) for s in scored]),
                    f"curve_{k}_verlet": np.stack([metrics.nanmean(metrics.running_drift(s.energy), 1)[::STRIDE]
                                                   for s in scored])}
            runs[f"{k}_verlet"] = scored
        if ang is not None:  # the Verlet runs join ``runs`` on every system; dL only where L exists
            for run, scored in runs.items():
                out[f"dL_{run}"] = np.stack([ts.angular_drift(s) for s in scored])
    return out


def _fresh(cfg, by, ts, n: int) -> dict:
    """The fresh-set arrays of :func:`ladder_compute` (RK4 for every kind)."""
    h_train = ts.data.system.hamiltonian(ts.data.initial_conditions("train")).numpy()
    x_f = fresh_set(n, FRESH_SEED, cfg.data, (float(h_train.min()), float(h_train.max())))
    fresh = HeldOut(data=ts.data, system=ts.system, dt=ts.dt, x0=x_f, idx=ts.idx,
                    ref=rollout(ts.system, x_f, cfg.t_max, ts.dt))
    h0 = fresh.energy(fresh.ref[0])
    out = {"fresh_h0": np.array([h0.min(), h0.max()])}
    for m in cfg.models:
        f, _ = fresh.score_fresh([by[m.kind, s].model for s in cfg.seeds], method_of(m.kind))
        out |= {f"fresh_drift_{m.kind}": metrics.nanmean(f["drift"], 1), f"fresh_mse_{m.kind}": metrics.nanmean(f["mse"], 1),
                f"fresh_diverged_{m.kind}": np.isfinite(f["diverged"]).sum(1)}
    return out


#: The version of each ladder's compute step: 2 on the pendulum for its fresh set
#: (:data:`LADDER_FRESH`); one more everywhere since the second-order and Newtonian nets are rolled
#: out through their NumPy field (:class:`hnnbook.models.FastField`), which moved their arrays at
#: round-off (it had been their torch field): one field for every MLP-shaped kind. At its revision
#: 1 (``np.tanh``) it was behind the torch field on an AVX2 CPU; its revision 2 is ahead there
#: (:mod:`hnnbook.models.inference`, ``benchmarks/speed/fields.py``).
LADDER_VERSION = {"pendulum": 3, "henon_heiles": 2, "kepler": 2}
#: ``ladder_<system>``: MLP → second-order net → Newtonian net → separable HNN → HNN (chapter 16).
LADDER = {system: register(Experiment(f"ladder_{system}", partial(C.ladder, system), ladder_compute,
                                      doc=f"The ladder from the MLP to the HNN on {system.replace('_', '-')}: "
                                          "second-order and Newtonian nets between them.",
                                      version=LADDER_VERSION[system], fresh_axis=0, priority=4 if system == "pendulum" else 0))
          for system in C.LADDER_WIDTHS}
