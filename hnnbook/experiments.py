"""Experiments: train (through the store) and evaluate the matched-integrator comparison.

Contract: an experiment is a function of its config that returns a frozen result object of
named numpy arrays, cached in the store under a key of (config, trained-model keys, numerics version).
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
from threadpoolctl import threadpool_limits

from hnnbook import config as C
from hnnbook import host, integrators, metrics, models, store, training
from hnnbook.data import generate
from hnnbook.integrators.tao import Tao, integrate_lifted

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

    def location(self, root: Path | None = None) -> tuple[Path, str]:
        """Path and key of this training's stored model."""
        key = training.model_key(self.data, self.model, self.train)
        return training.model_path(self.data, self.model, self.train, key, root), key

    def done(self, root: Path | None = None) -> bool:
        return store.problem(*self.location(root)) is None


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


def result_location(what: str, cfg_json: str, model_keys: list[str], root: Path | None = None) -> tuple[Path, str]:
    """Path and key of an experiment's evaluated result."""
    key = store.make_key(what, json.dumps({"config": cfg_json, "models": model_keys}))
    return (root or store.root()) / "results" / f"{what}-{key[:12]}.npz", key


def check_result(path: Path, meta: dict) -> dict:
    """Check an evaluated result's sidecar as a whole and load its arrays.

    Checked: ``key``, ``sha256``, ``what``, ``config`` (an object) and ``models`` (a list of keys)
    present with their types; the key recomputed from the stored config and model keys; the
    checksum; the arrays load without pickles.

    Raises:
        store.StoreError: naming the file and the first thing that is wrong.
    """
    for name, kind in (("key", str), ("sha256", str), ("what", str), ("config", dict), ("models", list)):
        if not isinstance(meta.get(name), kind):
            raise store.StoreError(path, f"sidecar lacks {name!r} or it is not a {kind.__name__}")
    cfg_json = json.dumps(meta["config"], sort_keys=True, separators=(",", ":"))
    if result_location(meta["what"], cfg_json, meta["models"], path.parent.parent)[1] != meta["key"]:
        raise store.StoreError(path, "sidecar key is not the key of its own config and models")
    if meta["sha256"] != store.sha256_file(path):
        raise store.StoreError(path, "checksum differs from its sidecar")
    try:
        return store.read_arrays(path)
    except Exception as e:  # any failure to load is a bad artifact, reported by file
        raise store.StoreError(path, f"arrays do not load safely ({type(e).__name__}: {e})") from None


def _cached(what: str, cfg_json: str, model_keys: list[str], compute, root: Path | None):
    """A stored result through the store (:func:`hnnbook.store.fetch`), else ``compute()`` on one
    torch and one BLAS thread (so the arrays do not depend on the machine's core count), written
    under the result's lock."""
    path, key = result_location(what, cfg_json, model_keys, root)

    def make() -> dict:
        with training.torch_threads(1), threadpool_limits(1, user_api="blas"):
            arrays = compute()
        store.write_arrays(path, arrays)
        store.write_json(store.sidecar_path(path), {"key": key, "sha256": store.sha256_file(path), "what": what,
                                                    "config": json.loads(cfg_json), "models": model_keys,
                                                    "platform": host.describe()})
        return arrays

    return store.fetch(path, key, lambda: check_result(path, store.read_json(store.sidecar_path(path))), make,
                       again="evaluating it again", stacklevel=3)


def rollout(dynamics, x0: torch.Tensor, t_max: float, dt: float, method=integrators.RK4_METHOD) -> np.ndarray:
    """States of ``dynamics`` from ``x0`` to ``t_max``, shape ``(n_points, n_traj, 2*dim)``.

    A learned model is rolled out through its NumPy inference field (:func:`hnnbook.models.fast`),
    the same closed-form field to round-off, several times faster at rollout batch sizes.
    """
    if isinstance(dynamics, torch.nn.Module):
        dynamics = models.fast(dynamics)
    return integrate_lifted(dynamics, x0, dt=dt, n_steps=int(round(t_max / dt)), method=method).numpy()


@dataclass(frozen=True, eq=False)
class Scored:
    """A rollout with its metrics; every metric is NaN from the horizon at which it had diverged.

    Attributes:
        traj: states ``(n_points, N, 2*dim)``; energy: true H along them ``(n_points, N)``.
        drift, mse: ``(N, H)``, masked by :func:`hnnbook.metrics.mask_diverged`.
        first: step index of divergence (``n_points``: never); diverged: its time (inf: never).
    """

    traj: np.ndarray
    energy: np.ndarray
    first: np.ndarray
    drift: np.ndarray
    mse: np.ndarray
    diverged: np.ndarray


@dataclass(frozen=True, eq=False)
class HeldOut:
    """What every evaluation starts from: the test initial conditions and their RK4 reference."""

    data: object
    system: object
    dt: float
    x0: torch.Tensor
    idx: np.ndarray
    ref: np.ndarray

    @classmethod
    def of(cls, cfg: C.ExperimentConfig) -> "HeldOut":
        data = generate(cfg.data)
        x0 = data.initial_conditions("test")
        return cls(data=data, system=data.system, dt=cfg.data.dt, x0=x0,
                   idx=metrics.horizon_indices(cfg.horizons, cfg.data.dt), ref=rollout(data.system, x0, cfg.t_max,
                                                                                       cfg.data.dt))

    def energy(self, states: np.ndarray) -> np.ndarray:
        """True H along ``states`` (``(..., 2*dim)`` -> ``(...)``)."""
        return self.system.hamiltonian(torch.from_numpy(states)).numpy()

    @property
    def t_fig(self) -> np.ndarray:
        return np.arange(len(self.ref))[::STRIDE] * self.dt

    def score(self, dynamics, method=integrators.RK4_METHOD, *, r_min: float | None = None) -> Scored:
        """Roll ``dynamics`` out over the reference's span and score it, divergence detected
        (:func:`hnnbook.metrics.divergence_index`) and masked, never a silent NaN or inf."""
        with np.errstate(all="ignore"):
            traj = rollout(dynamics, self.x0, (len(self.ref) - 1) * self.dt, self.dt, method)
            first = metrics.divergence_index(traj, r_min=r_min)
            e = self.energy(traj)
            drift = metrics.mask_diverged(metrics.max_energy_drift(e, self.idx), first, self.idx)
            mse = metrics.mask_diverged(metrics.trajectory_mse(traj, self.ref, self.idx), first, self.idx)
        return Scored(traj=traj, energy=e, first=first, drift=drift, mse=mse,
                      diverged=np.where(first < len(traj), first * self.dt, np.inf))


def pendulum(cfg: C.ExperimentConfig | None = None, *, root: Path | None = None, progress=None) -> Result:
    """The paper's main pendulum experiment: 5 seeds x {MLP, HNN}, RK4 rollouts, HNN + Verlet diagnostic.

    Returns arrays (S seeds, M models, N test trajectories, H horizons):
        ``horizons (H,)``, ``h0 (N,)``, ``ref_drift (N, H)``, ``drift_<r> (S, N, H)`` and
        ``mse_<r> (S, N, H)`` for each rollout ``r`` in ``mlp``, ``hnn``, ``hnn_verlet``;
        ``diverged_<r> (S, N)`` the time each rollout diverged (inf: never; its metrics are NaN
        from then on); ``val_mse (M, S)``, ``test_mse (M, S)``, ``history (M, S, epochs, 2)``;
        ``t_fig (K,)``, ``states_ref (K, N, 2)`` and ``states_<r> (K, N, 2)`` (first seed) every STRIDE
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
    ts = HeldOut.of(cfg)
    data, system, idx, ref, energy = ts.data, ts.system, ts.idx, ts.ref, ts.energy
    out = {"horizons": np.array(cfg.horizons), "h0": energy(ref[0]),
           "ref_drift": metrics.max_energy_drift(energy(ref), idx), "t_fig": ts.t_fig, "states_ref": ref[::STRIDE]}
    kinds = [m.kind for m in cfg.models]
    by = {(t.meta["kind"], t.meta["seed"]): t for t in trained}
    runs = [(k, k, integrators.RK4_METHOD) for k in kinds]
    if "hnn" in kinds:
        runs.append(("hnn_verlet", "hnn", integrators.VERLET_DIAGNOSTIC))
    for label, kind, method in runs:
        scored = [ts.score(by[kind, s].model, method) for s in cfg.seeds]
        out |= {f"drift_{label}": np.stack([r.drift for r in scored]), f"mse_{label}": np.stack([r.mse for r in scored]),
                f"diverged_{label}": np.stack([r.diverged for r in scored]), f"states_{label}": scored[0].traj[::STRIDE],
                f"energy_{label}": np.stack([r.energy[::STRIDE] for r in scored])}
    x_val, y_val = data.pairs("val")
    x_te, y_te = data.pairs("test")
    with torch.no_grad():
        out["val_mse"] = np.array([[by[k, s].best_val for s in cfg.seeds] for k in kinds])
        out["test_mse"] = np.array([[training.mse(by[k, s].model.vector_field(x_te), y_te) for s in cfg.seeds]
                                    for k in kinds])
    out["history"] = np.array([[by[k, s].history for s in cfg.seeds] for k in kinds])
    # the fit against the *true* field, and the error of the central-difference targets themselves
    f_true = system.vector_field(x_te)
    with torch.no_grad():
        out["test_mse_true"] = np.array([[training.mse(by[k, s].model.vector_field(x_te), f_true)
                                          for s in cfg.seeds] for k in kinds])
    out["cd_target_mse"] = np.array(training.mse(y_te, f_true))
    if "hnn" in kinds:
        out |= _hamiltonian_grid(system, [by["hnn", s].model for s in cfg.seeds], cfg.data.ic_box)
    return out


GRID = 200


def _hamiltonian_grid(system, hnns, box: float) -> dict:
    """Learned vs true Hamiltonian on a GRID x GRID grid over [-box, box]² (paper §4.4), and the
    mixed derivative ∂²Ĥ/∂q∂p, exactly 0 for the separable true H (the cause in §5).

    Returns: ``grid (G,)``; per seed ``h_rmse, h_linf, grad_err_mean, mixed_abs_mean, mixed_abs_max,
    hqq_abs_mean, hpp_abs_mean`` (S,); ``h_range``, ``grad_norm_mean`` (scalars);
    ``hhat_grid (G, G)`` (first seed, mean-centred, [i, j] = (q_i, p_j)); ``mixed_grid (G, G)``.
    """
    g = np.linspace(-box, box, GRID)
    qq, pp = np.meshgrid(g, g, indexing="ij")
    x = torch.from_numpy(np.stack([qq.ravel(), pp.ravel()], 1))
    h = system.hamiltonian(x).numpy()
    hc = h - h.mean()
    f = system.vector_field(x)
    grad_true = torch.stack([-f[:, 1], f[:, 0]], 1)  # ∇H = (∂H/∂q, ∂H/∂p) = (-ṗ, q̇)
    keys = ("h_rmse", "h_linf", "grad_err_mean", "mixed_abs_mean", "mixed_abs_max", "hqq_abs_mean", "hpp_abs_mean")
    out = {k: [] for k in keys} | {"hhat_grid": [], "mixed_grid": []}
    for m in hnns:
        with torch.no_grad():
            hh = m.hamiltonian(x).numpy()
            gh = m.grad_hamiltonian(x)
        hhc = hh - hh.mean()
        out["h_rmse"].append(np.sqrt(np.mean((hhc - hc) ** 2)))
        out["h_linf"].append(np.abs(hhc - hc).max())
        out["grad_err_mean"].append(float((gh - grad_true).norm(dim=1).mean()))
        with torch.enable_grad():
            xg = x.clone().requires_grad_(True)
            (gr,) = torch.autograd.grad(m.hamiltonian(xg).sum(), xg, create_graph=True)
            hq_row = torch.autograd.grad(gr[:, 0].sum(), xg, retain_graph=True)[0]  # (Ĥ_qq, Ĥ_qp)
            hpp = torch.autograd.grad(gr[:, 1].sum(), xg)[0][:, 1]
        mixed = hq_row[:, 1].detach().numpy()
        out["mixed_abs_mean"].append(np.abs(mixed).mean())
        out["mixed_abs_max"].append(np.abs(mixed).max())
        out["hqq_abs_mean"].append(float(hq_row[:, 0].abs().mean()))
        out["hpp_abs_mean"].append(float(hpp.abs().mean()))
        if not out["hhat_grid"]:  # the first seed's fields, for figures
            out["hhat_grid"].append(hhc.reshape(GRID, GRID))
            out["mixed_grid"].append(mixed.reshape(GRID, GRID))
    res = {k: np.array(v) for k, v in out.items()}
    res["hhat_grid"], res["mixed_grid"] = res["hhat_grid"][0], res["mixed_grid"][0]
    res |= {"grid": g, "h_range": np.array(h.max() - h.min()),
            "grad_norm_mean": np.array(float(grad_true.norm(dim=1).mean()))}
    return res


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




def compute_cost(cfg: C.ExperimentConfig | None = None, *, calls: int = 10_000, warmup: int = 1_000,
                 batched_calls: int = 1_000, root: Path | None = None) -> Result:
    """Per-step wall-clock cost of each inference path (paper §4.7), measured now (never cached).

    One trajectory (batch 1) for ``calls`` steps after ``warmup``, the paper's protocol, and all
    test trajectories in one batch for ``batched_calls`` steps. Uses the seed-42 models.

    Returns arrays: ``names``, ``evals (P,)``, ``paper_us (P,)`` (NaN: not in the paper),
    ``single_s (P, calls)``, ``batched_s (P, batched_calls)``, ``batch (1,)``.
    """
    from hnnbook import timing

    cfg = cfg or C.pendulum()
    seed = cfg.seeds[0]
    mlp, hnn = (Job(cfg.data, m, dataclasses.replace(cfg.train, seed=seed)).run(root).model for m in cfg.models)
    data = generate(cfg.data)
    x0 = data.initial_conditions("test")
    ps = list(timing.paths(data.system, mlp, hnn).values())
    single = [timing.per_step(p, x0[:1], dt=cfg.data.dt, calls=calls, warmup=warmup) for p in ps]
    batched = [timing.per_step(p, x0, dt=cfg.data.dt, calls=batched_calls, warmup=warmup // 10) for p in ps]
    return Result(config=cfg, arrays={
        "keys": np.array(timing.PATHS), "names": np.array([p.name for p in ps]),
        "evals": np.array([p.evals_per_step for p in ps]),
        "paper_us": np.array([np.nan if p.paper_us is None else p.paper_us for p in ps]),
        "single_s": np.stack(single), "batched_s": np.stack(batched), "batch": np.array([len(x0)])})


#: A Kepler rollout closer than this to the origin, or with a coordinate beyond 1e3, has diverged.
KEPLER_R_MIN = 0.05


def kepler(cfg: C.ExperimentConfig | None = None, *, root: Path | None = None, progress=None) -> Result:
    """The paper's §6 Kepler experiment: 5 seeds x {MLP, HNN}, RK4 rollouts to T = 10.

    Returns arrays (S seeds, N test trajectories, H horizons): ``horizons``; ``ref_drift``,
    ``ref_dL`` (N, H) for RK4 on the true field; per model ``k``: ``mse_k``, ``drift_k``,
    ``dL_k`` (S, N, H), NaN where that rollout had diverged by then, ``diverged_k`` (S, N), the
    time of divergence (inf: never); ``test_mse`` (M, S); ``t_fig``, ``states_ref`` (K, N, 6),
    ``states_k`` (K, N, 6) for the first seed, and ``energy_k``, ``L_k`` along them.

    Paper: §6, Table 7, Figure 9.
    """
    cfg = cfg or C.kepler()
    jobs = experiment_jobs(cfg)
    trained = [j.run(root, progress) for j in jobs]

    def compute():
        ts = HeldOut.of(cfg)
        data, system, idx, ref, energy = ts.data, ts.system, ts.idx, ts.ref, ts.energy
        ang = lambda s: system.angular_momentum(torch.from_numpy(s)).numpy()  # noqa: E731
        out = {"horizons": np.array(cfg.horizons), "ref_drift": metrics.max_energy_drift(energy(ref), idx),
               "ref_dL": metrics.max_vector_drift(ang(ref), idx), "t_fig": ts.t_fig,
               "states_ref": ref[::STRIDE], "energy_ref": energy(ref)[::STRIDE], "L_ref": ang(ref)[::STRIDE]}
        by = {(t.meta["kind"], t.meta["seed"]): t for t in trained}
        x_te, y_te = data.pairs("test")
        test_mse = []
        for m in cfg.models:
            k = m.kind
            acc = {n: [] for n in ("mse", "drift", "dL", "diverged")}
            for si, s in enumerate(cfg.seeds):
                r = ts.score(by[k, s].model, r_min=KEPLER_R_MIN)
                with np.errstate(all="ignore"):
                    L = ang(r.traj)
                    acc["dL"].append(metrics.mask_diverged(metrics.max_vector_drift(L, idx), r.first, idx))
                acc["mse"].append(r.mse)
                acc["drift"].append(r.drift)
                acc["diverged"].append(r.diverged)
                if si == 0:
                    out |= {f"states_{k}": r.traj[::STRIDE], f"energy_{k}": r.energy[::STRIDE], f"L_{k}": L[::STRIDE]}
            out |= {f"{n}_{k}": np.stack(v) for n, v in acc.items()}
            with torch.no_grad():
                test_mse.append([training.mse(by[k, s].model.vector_field(x_te), y_te) for s in cfg.seeds])
        out["test_mse"] = np.array(test_mse)
        return out

    return Result(config=cfg, arrays=_cached("kepler", C.to_json(cfg), [t.meta["key"] for t in trained],
                                             compute, root))


def separable(cfg: C.ExperimentConfig | None = None, *, root: Path | None = None, progress=None) -> Result:
    """Train the separable HNN on the pendulum protocol (future work (a)); its rollouts are
    evaluated in :func:`integrator_grid`. Returns ``val_mse``, ``test_mse`` (1, S), ``history``."""
    cfg = cfg or C.separable()
    trained = [j.run(root, progress) for j in experiment_jobs(cfg)]

    def compute():
        data = generate(cfg.data)
        x_te, y_te = data.pairs("test")
        with torch.no_grad():
            test = [[training.mse(t.model.vector_field(x_te), y_te) for t in trained]]
        return {"val_mse": np.array([[t.best_val for t in trained]]), "test_mse": np.array(test),
                "history": np.array([[t.history for t in trained]])}

    return Result(config=cfg, arrays=_cached("separable", C.to_json(cfg), [t.meta["key"] for t in trained],
                                             compute, root))


#: The model x integrator grid (rows x columns); Verlet runs as the diagnostic on non-separable
#: fields; Tao's method runs on the doubled phase space (:mod:`hnnbook.integrators.tao`).
GRID_METHODS = {"rk4": integrators.RK4_METHOD, "verlet": integrators.VERLET,
                "implicit_midpoint": integrators.ImplicitMidpoint(), "tao": Tao()}


def grid_jobs(cfg: C.GridConfig) -> list[Job]:
    return experiment_jobs(cfg.main) + experiment_jobs(cfg.separable)


def _grid_method(name: str, model):
    """The integrator of grid column ``name`` for ``model``, and whether it is the Verlet diagnostic."""
    if name == "verlet" and not model.separable:
        return integrators.VERLET_DIAGNOSTIC, True
    if name == "implicit_midpoint":
        return integrators.ImplicitMidpoint(), False  # a fresh one: its iteration counts are per rollout
    return GRID_METHODS[name], False


def integrator_grid(cfg: C.GridConfig | None = None, *, root: Path | None = None, progress=None) -> Result:
    """Every model {MLP, HNN, separable HNN} under every integrator {RK4, velocity Verlet, implicit
    midpoint, Tao} on the pendulum test set (future work (a)-(b), the grid of issue 5).

    Returns arrays: ``rows``, ``cols``, ``horizons``; ``drift`` and ``mse`` (R, C, S, N, H), NaN
    from the horizon a rollout had diverged at; ``diverged`` (R, C, S, N) its time (inf: never);
    ``symplectic (R, C)`` (the rollout is a symplectic map of the model's Hamiltonian);
    ``extended (R, C)`` (symplectic for the augmented Hamiltonian on the doubled phase space: Tao);
    ``diagnostic (R, C)`` (Verlet on a non-separable field); ``evals (R, C)`` field
    evaluations per step; ``curve (R, C, K)`` seed-0 mean running drift for figures.
    """
    cfg = cfg or C.integrator_grid()
    main, sep = cfg.main, cfg.separable
    trained = [j.run(root, progress) for j in grid_jobs(cfg)]
    by = {(t.meta["kind"], t.meta["seed"]): t.model for t in trained}
    rows = [m.kind for m in main.models] + [m.kind for m in sep.models]

    def compute():
        ts = HeldOut.of(main)
        R, K = len(rows), len(GRID_METHODS)
        drift = np.empty((R, K, len(main.seeds), len(ts.x0), len(ts.idx)))
        mse = np.empty_like(drift)
        diverged = np.empty(drift.shape[:4])
        curve = np.empty((R, K, (len(ts.ref) - 1) // STRIDE + 1))
        symp, ext, diag, evals = (np.zeros((R, K), bool), np.zeros((R, K), bool), np.zeros((R, K), bool),
                                  np.zeros((R, K)))
        for r, kind in enumerate(rows):
            for c, name in enumerate(GRID_METHODS):
                for si, s in enumerate(main.seeds):
                    m, diag[r, c] = _grid_method(name, by[kind, s])
                    sc = ts.score(by[kind, s], m)
                    drift[r, c, si], mse[r, c, si], diverged[r, c, si] = sc.drift, sc.mse, sc.diverged
                    if si == 0:
                        curve[r, c] = metrics.nanmean(metrics.running_drift(sc.energy), 1)[::STRIDE]
                        evals[r, c] = m.evals_per_step
                hamiltonian = kind != "mlp"
                symp[r, c] = hamiltonian and (name == "implicit_midpoint" or (name == "verlet" and not diag[r, c]))
                ext[r, c] = hamiltonian and name == "tao"
        return {"rows": np.array(rows), "cols": np.array(list(GRID_METHODS)), "horizons": np.array(main.horizons),
                "drift": drift, "mse": mse, "diverged": diverged, "symplectic": symp, "extended": ext,
                "diagnostic": diag, "evals": evals, "curve": curve, "t_fig": ts.t_fig}

    return Result(config=cfg, arrays=_cached("integrator_grid", C.to_json(cfg), [t.meta["key"] for t in trained],
                                             compute, root))


def henon_heiles(cfg: C.ExperimentConfig | None = None, *, root: Path | None = None, progress=None,
                 threshold: float = 0.1, perturbation: float = 1e-8) -> Result:
    """Hénon-Heiles: MLP vs HNN vs separable HNN under RK4 (and the separable one under Verlet).

    Besides drift and trajectory MSE: the valid-prediction time (first time ``||x̂ - x|| >
    threshold``) of each rollout, against the same time for the *true* system started
    ``perturbation`` away (its own sensitivity); and seed-0 Poincaré sections x = 0, px > 0.

    Returns arrays: ``horizons``, ``h0 (N,)``, per rollout ``r``: ``drift_r``, ``mse_r`` (S, N, H),
    ``valid_r`` (S, N); ``valid_true (N,)``; ``section_ref`` and ``section_r`` as (y, py)
    points of the first test trajectory (``(n, 2)``, seed 0).
    """
    cfg = cfg or C.henon_heiles()
    trained = [j.run(root, progress) for j in experiment_jobs(cfg)]
    by = {(t.meta["kind"], t.meta["seed"]): t.model for t in trained}

    def compute():
        ts = HeldOut.of(cfg)
        system, dt, x0, idx, ref, energy = ts.system, ts.dt, ts.x0, ts.idx, ts.ref, ts.energy
        rng = np.random.default_rng(cfg.data.seed)
        d = rng.normal(size=x0.shape)
        x0p = x0 + torch.from_numpy(perturbation * d / np.linalg.norm(d, axis=1, keepdims=True))
        out = {"horizons": np.array(cfg.horizons), "h0": energy(ref[0]), "t_fig": ts.t_fig,
               "valid_true": metrics.valid_time(rollout(system, x0p, cfg.t_max, dt), ref, threshold, dt),
               "section_ref": metrics.poincare_section(ref[:, 0]), "ref_drift": metrics.max_energy_drift(energy(ref), idx)}
        runs = [(m.kind, m.kind, integrators.RK4_METHOD) for m in cfg.models]
        runs += [(f"{m.kind}_verlet", m.kind, integrators.VERLET) for m in cfg.models if m.kind == "separable_hnn"]
        for label, kind, method in runs:
            acc = {"drift": [], "mse": [], "valid": [], "diverged": []}
            for si, s in enumerate(cfg.seeds):
                r = ts.score(by[kind, s], method)
                acc["drift"].append(r.drift)
                acc["mse"].append(r.mse)
                acc["diverged"].append(r.diverged)
                acc["valid"].append(metrics.valid_time(r.traj, ref, threshold, dt))
                if si == 0:
                    out[f"section_{label}"] = metrics.poincare_section(r.traj[:, 0])
                    out[f"energy_{label}"] = metrics.running_drift(r.energy)[::STRIDE]
            out |= {f"{n}_{label}": np.stack(v) for n, v in acc.items()}
        return out

    return Result(config=cfg, arrays=_cached("henon_heiles", C.to_json(cfg), [t.meta["key"] for t in trained],
                                             compute, root))




def exact_reference(pend: C.ExperimentConfig | None = None, kep: C.ExperimentConfig | None = None) -> Result:
    """Error of the RK4 reference trajectories against the exact solutions (issue 5 §4): for the
    pendulum test set to T = 100 and the Kepler test set to T = 10. Cheap, so not stored.

    Returns arrays: ``<sys>_horizons``, ``<sys>_state_err`` (H,) max over trajectories of
    ``max_{t<=T} ||x_RK4 - x_exact||``, ``<sys>_drift`` (H,) max RK4 energy drift, and
    ``<sys>_exact_drift`` (H,) the exact solution's own (round-off) drift, for sys in pendulum, kepler.
    """
    from hnnbook import exact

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


EXPERIMENTS = {"pendulum": (C.pendulum, experiment_jobs, pendulum),
               "sample_efficiency": (C.sample_efficiency, sample_efficiency_jobs, sample_efficiency),
               "kepler": (C.kepler, experiment_jobs, kepler),
               "separable": (C.separable, experiment_jobs, separable),
               "henon_heiles": (C.henon_heiles, experiment_jobs, henon_heiles),
               "integrator_grid": (C.integrator_grid, grid_jobs, integrator_grid)}


def expected_artifacts(names=None, root: Path | None = None) -> list[tuple[str, str, Path, str]]:
    """Every artifact the named experiments (default: all) need now: ``(experiment, label, path, key)``.

    Keys are computed from configs alone, so this trains nothing.
    """
    out, seen = [], set()
    for name in names or EXPERIMENTS:
        preset, jobs, _ = EXPERIMENTS[name]
        cfg = preset()
        js = jobs(cfg)
        keys = []
        for j in js:
            path, key = j.location(root)
            if path not in seen:
                seen.add(path)
                out.append((name, j.label, path, key))
            keys.append(key)
        path, key = result_location(name, C.to_json(cfg), keys, root)
        out.append((name, f"{name} results", path, key))
    return out
