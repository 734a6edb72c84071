"""Experiments: train (through the store) and evaluate the matched-integrator comparison.

Contract: an experiment is a function of its config that returns a frozen result object of
named numpy arrays, cached in the store under a key of (config, trained-model keys, code).
:func:`jobs` lists the trainings an experiment needs, so ``reproduce`` can run them in
parallel before the (cheap) evaluation.

Paper: §4.1-§4.5 and §5 (pendulum main experiment), §4.6 (sample efficiency).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from hnnbook import config as C
from hnnbook import integrators, metrics, store, training
from hnnbook.data import generate

CODE = ("experiments.py", "metrics.py", "integrators/integrate.py", "integrators/rk4.py", "integrators/verlet.py",
        "systems/pendulum.py")
#: Figure rollouts are stored every STRIDE steps (dt = 0.05) to keep the committed store small.
STRIDE = 5


@dataclass(frozen=True)
class Job:
    """One training: what ``reproduce`` schedules."""

    data: C.DataConfig
    model: C.ModelConfig
    train: C.TrainConfig

    @property
    def label(self) -> str:
        n = self.train.n_train_trajectories or self.data.split_counts[0]
        return f"{self.data.system}/{self.model.kind}/seed{self.train.seed}/n{n}"

    def run(self, root: Path | None = None, progress=None) -> training.TrainedModel:
        return training.train_cached(self.data, self.model, self.train, root=root, progress=progress)

    def done(self, root: Path | None = None) -> bool:
        key = training.model_key(self.data, self.model, self.train)
        return store.lookup(training.model_path(self.data, self.model, self.train, key, root), key) is not None


@dataclass(frozen=True, eq=False)
class Result:
    """Arrays of one experiment, with the config that produced them."""

    config: object
    arrays: dict

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]


def experiment_jobs(cfg: C.ExperimentConfig, n_train: int | None = None) -> list[Job]:
    """Every (model, seed) training of ``cfg``, optionally at a training budget."""
    return [Job(cfg.data, m, dataclasses.replace(cfg.train, seed=s, n_train_trajectories=n_train))
            for s in cfg.seeds for m in cfg.models]


def _cached(what: str, cfg_json: str, model_keys: list[str], compute, root: Path | None):
    key = store.make_key(what, json.dumps({"config": cfg_json, "models": model_keys}), CODE + training.CODE)
    path = (root or store.root()) / "results" / f"{what}-{key[:12]}.npz"
    if store.lookup(path, key) is not None:
        return store.read_arrays(path)
    arrays = compute()
    store.write_arrays(path, arrays)
    store.write_json(store.sidecar_path(path), {"key": key, "sha256": store.sha256_file(path), "what": what,
                                                "config": json.loads(cfg_json), "models": model_keys})
    return arrays


def rollout(dynamics, x0: torch.Tensor, t_max: float, dt: float, method=integrators.RK4_METHOD) -> np.ndarray:
    """States of ``dynamics`` from ``x0`` to ``t_max``, shape ``(n_points, n_traj, 2*dim)``."""
    return integrators.integrate(dynamics, x0, dt=dt, n_steps=int(round(t_max / dt)), method=method).numpy()


def pendulum(cfg: C.ExperimentConfig | None = None, *, root: Path | None = None, progress=None) -> Result:
    """The paper's main pendulum experiment: 5 seeds x {MLP, HNN}, RK4 rollouts, HNN + Verlet diagnostic.

    Returns arrays (S seeds, M models, N test trajectories, H horizons):
        ``horizons (H,)``, ``h0 (N,)``, ``ref_drift (N, H)``, ``drift_<r> (S, N, H)`` and
        ``mse_<r> (S, N, H)`` for each rollout ``r`` in ``mlp``, ``hnn``, ``hnn_verlet``;
        ``val_mse (M, S)``, ``test_mse (M, S)``, ``history (M, S, epochs, 2)``;
        ``t_fig (K,)``, ``states_ref (K, N, 2)`` and ``states_<r> (S, K, N, 2)`` every STRIDE
        steps for figures; ``energy_<r> (S, K, N)`` the true H along each rollout.

    Paper: §4.1 (fit), §4.3 (Tables 2-3), §4.5 (Table 4), §5 (Verlet column).
    """
    cfg = cfg or C.pendulum()
    jobs = experiment_jobs(cfg)
    trained = [j.run(root, progress) for j in jobs]
    keys = [t.meta["key"] for t in trained]

    def compute():
        return _evaluate(cfg, trained)

    return Result(config=cfg, arrays=_cached("pendulum", C.to_json(cfg), keys, compute, root))


def _evaluate(cfg: C.ExperimentConfig, trained: list[training.TrainedModel]) -> dict:
    data = generate(cfg.data)
    system = data.system
    dt = cfg.data.dt
    x0 = data.initial_conditions("test")
    idx = metrics.horizon_indices(cfg.horizons, dt)
    ref = rollout(system, x0, cfg.t_max, dt)
    energy = lambda s: system.hamiltonian(torch.from_numpy(s)).numpy()  # noqa: E731
    out = {"horizons": np.array(cfg.horizons), "h0": energy(ref[0]),
           "ref_drift": metrics.max_energy_drift(energy(ref), idx), "t_fig": np.arange(len(ref))[::STRIDE] * dt,
           "states_ref": ref[::STRIDE]}
    kinds = [m.kind for m in cfg.models]
    by = {(t.meta["kind"], t.meta["seed"]): t for t in trained}
    runs = [(k, k, integrators.RK4_METHOD) for k in kinds]
    if "hnn" in kinds:
        runs.append(("hnn_verlet", "hnn", integrators.VERLET_DIAGNOSTIC))
    for label, kind, method in runs:
        drift, mse, states, en = [], [], [], []
        for s in cfg.seeds:
            traj = rollout(by[kind, s].model, x0, cfg.t_max, dt, method)
            e = energy(traj)
            drift.append(metrics.max_energy_drift(e, idx))
            mse.append(metrics.trajectory_mse(traj, ref, idx))
            states.append(traj[::STRIDE])
            en.append(e[::STRIDE])
        out |= {f"drift_{label}": np.stack(drift), f"mse_{label}": np.stack(mse),
                f"states_{label}": np.stack(states), f"energy_{label}": np.stack(en)}
    x_val, y_val = data.pairs("val")
    x_te, y_te = data.pairs("test")
    with torch.no_grad():
        out["val_mse"] = np.array([[by[k, s].best_val for s in cfg.seeds] for k in kinds])
        out["test_mse"] = np.array([[training.mse(by[k, s].model.vector_field(x_te), y_te) for s in cfg.seeds]
                                    for k in kinds])
    out["history"] = np.array([[by[k, s].history for s in cfg.seeds] for k in kinds])
    return out


def sample_efficiency_jobs(cfg: C.SweepConfig) -> list[Job]:
    return [j for n in cfg.budgets for j in experiment_jobs(cfg.experiment, n)]


def sample_efficiency(cfg: C.SweepConfig | None = None, *, root: Path | None = None, progress=None) -> Result:
    """Test derivative MSE of both models at each training budget (paper §4.6, Table 5).

    Returns arrays: ``budgets (B,)``, ``test_mse (B, M, S)``, ``val_mse (B, M, S)``.
    """
    cfg = cfg or C.sample_efficiency()
    exp = cfg.experiment
    jobs = sample_efficiency_jobs(cfg)
    trained = [j.run(root, progress) for j in jobs]

    def compute():
        data = generate(exp.data)
        x_te, y_te = data.pairs("test")
        test = np.empty((len(cfg.budgets), len(exp.models), len(exp.seeds)))
        val = np.empty_like(test)
        it = iter(trained)
        for b in range(len(cfg.budgets)):
            for s in range(len(exp.seeds)):
                for m in range(len(exp.models)):
                    t = next(it)
                    with torch.no_grad():
                        test[b, m, s] = training.mse(t.model.vector_field(x_te), y_te)
                    val[b, m, s] = t.best_val
        return {"budgets": np.array(cfg.budgets), "test_mse": test, "val_mse": val}

    return Result(config=cfg, arrays=_cached("sample_efficiency", C.to_json(cfg),
                                             [t.meta["key"] for t in trained], compute, root))


EXPERIMENTS = {"pendulum": (C.pendulum, lambda c: experiment_jobs(c), pendulum),
               "sample_efficiency": (C.sample_efficiency, sample_efficiency_jobs, sample_efficiency)}
