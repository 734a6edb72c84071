"""The evaluation skeleton every experiment declares: train through the store, score every run
on the held-out set, keep what the figures need, cache the arrays.

An experiment is a function of its config that lists its trainings (:class:`~hnnbook.experiments.trained.Job`),
gets them through the store, and hands :func:`evaluate` a ``compute()`` that scores them: the
arrays are cached under a key of (what, config, trained-model keys, the compute step's version,
numerics version) and come back as a :class:`Result`. Scoring a run is :meth:`HeldOut.score`: a rollout from the test
initial conditions, divergence detected and masked, energy drift and trajectory MSE at the
config's horizons.

Stored arrays are named ``<metric>_<run>`` (the storage schema of the committed results); code
reads a run through :meth:`Result.rollout`, a typed :class:`Rollouts`.
"""

from __future__ import annotations

import contextlib
import contextvars
import json
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
import torch
from threadpoolctl import threadpool_limits

from hnnbook import config as C
from hnnbook import host, integrators, metrics, models, store
from hnnbook.data import generate
from hnnbook.experiments.trained import Job
from hnnbook.models import inference
from hnnbook.training import TrainedModel, mse, torch_threads

#: Figure rollouts are stored every STRIDE steps (dt = 0.05) to keep the committed store small.
STRIDE = 5
#: A prediction is valid while ``||x̂ - x|| <=`` VALID_THRESHOLD (:meth:`HeldOut.valid`); the
#: true system's own horizon is measured from starts PERTURBATION away (:meth:`HeldOut.valid_true`).
VALID_THRESHOLD, PERTURBATION = 0.1, 1e-8

#: How many seeds' models score a fresh set (:meth:`HeldOut.score_fresh`); None: every seed.
_FRESH_SEEDS: contextvars.ContextVar[int | None] = contextvars.ContextVar("fresh_seeds", default=None)


@contextlib.contextmanager
def fresh_seeds(k: int):
    """Within it, a fresh set is scored by the models of the first ``k`` seeds alone, the other
    seeds' entries NaN (:meth:`HeldOut.score_fresh`): ``verify --reevaluate --fresh-seeds K``,
    which compares those seeds' entries alone. Nothing computed within it is written into the
    store: :func:`evaluate` refuses the store's folder (:func:`hnnbook.store.root`, by default or
    named), so it reaches only another folder it is given, the scratch store.

    Raises:
        ValueError: ``k`` is not an integer >= 1.
    """
    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        raise ValueError(f"fresh_seeds={k!r} is invalid: allowed an integer >= 1")
    token = _FRESH_SEEDS.set(k)
    try:
        yield
    finally:
        _FRESH_SEEDS.reset(token)


def fresh_arrays(names) -> list[str]:
    """The names among ``names`` of a fresh set's per-seed arrays (``fresh_*``; ``fresh_h0``, the
    set's energy range, is the same for every seed): what :func:`fresh_seeds` leaves NaN beyond
    its first seeds, along the axis its experiment declares (``Experiment.fresh_axis``)."""
    return [n for n in names if n.startswith("fresh_") and n != "fresh_h0"]


def pad_seeds(rows, n: int) -> np.ndarray:
    """``rows`` (one per scored seed, the first seeds) stacked and padded with NaN to ``n`` seeds
    along the first axis: a fresh set's per-seed array under :func:`fresh_seeds`."""
    got = np.stack(rows).astype(float)
    return np.concatenate([got, np.full((n - len(got),) + got.shape[1:], np.nan)]) if len(got) < n else got


@dataclass(frozen=True, eq=False)
class Rollouts:
    """Every seed's rollouts of one model under one integrator, scored on the held-out set.

    Attributes:
        drift, mse: ``(S, N, H)`` maximum energy drift and trajectory MSE at each horizon, NaN
            from the horizon at which that rollout had diverged.
        diverged: ``(S, N)`` time of divergence (inf: never).
        states: ``(K, N, 2*dim)`` the first seed's states every :data:`STRIDE` steps.
        energy: ``(K, N)`` true H along the first seed's rollout; ``energy_seeds`` ``(S, K, N)``
            the same for every seed, where the experiment keeps it.
        running_drift: ``(K, N)`` ``|H(t) - H(0)|`` along the first seed's rollout.
        valid: ``(S, N)`` valid-prediction time; angular_momentum ``(K, N, 3)`` and
            ``dL`` ``(S, N, H)`` its drift (Kepler); section: Poincaré points (Hénon-Heiles).
    Fields an experiment does not keep are None.
    """

    drift: np.ndarray
    mse: np.ndarray
    diverged: np.ndarray
    states: np.ndarray | None = None
    energy: np.ndarray | None = None
    energy_seeds: np.ndarray | None = None
    running_drift: np.ndarray | None = None
    valid: np.ndarray | None = None
    angular_momentum: np.ndarray | None = None
    dL: np.ndarray | None = None
    section: np.ndarray | None = None


#: Stored-array prefix of each :class:`Rollouts` field, the same in every experiment unless its
#: layout says otherwise (``energy`` holds the true H in the pendulum and Kepler results and the
#: running drift in the Hénon-Heiles one).
DEFAULT_LAYOUT = {"drift": "drift", "mse": "mse", "diverged": "diverged", "states": "states"}


@dataclass(frozen=True, eq=False)
class Result:
    """Arrays of one experiment, with the config that produced them.

    ``layout`` maps :class:`Rollouts` fields to stored-array prefixes beyond
    :data:`DEFAULT_LAYOUT`; :meth:`rollout` reads one run through it. ``source`` names the stored
    experiment and its compute version (empty for a result computed on the spot).
    """

    config: object
    arrays: dict
    layout: dict = field(default_factory=dict)
    source: str = ""

    def __getitem__(self, name: str) -> np.ndarray:
        """The array ``name``.

        Raises:
            KeyError: naming the arrays there are and, for a stored result, what serves an old one.
        """
        if name not in self.arrays:
            stale = (f"; the stored result of {self.source} lacks it: a compute step that returns it now needs its "
                     "Experiment.version bumped, so that it is evaluated again" if self.source else "")
            raise KeyError(f"array {name!r} is not in this result (it has {len(self.arrays)}: "
                           f"{', '.join(sorted(self.arrays)[:8])}{', ...' if len(self.arrays) > 8 else ''}){stale}")
        return self.arrays[name]

    def __contains__(self, name: str) -> bool:
        return name in self.arrays

    @property
    def runs(self) -> list[str]:
        """The runs this result scored, in stored order."""
        return [k[len("diverged_"):] for k in self.arrays if k.startswith("diverged_")]

    def rollout(self, run: str) -> Rollouts:
        """The typed scores of one run (``"mlp"``, ``"hnn_verlet"``, ...).

        Raises:
            KeyError: the run is not in this result, naming the runs that are.
        """
        if run not in self.runs:
            raise KeyError(f"run={run!r} is not in this result: allowed {', '.join(map(repr, self.runs))}")
        layout = DEFAULT_LAYOUT | self.layout
        names = {f.name for f in fields(Rollouts)}
        got = {k: self.arrays.get(f"{prefix}_{run}") for k, prefix in layout.items() if k in names}
        return Rollouts(**got)


def result_location(what: str, cfg_json: str, model_keys: list[str], root: Path | None = None,
                    version: int = 1) -> tuple[Path, str]:
    """Path and key of an experiment's evaluated result, ``version`` that of its compute step."""
    key = store.make_key(what, json.dumps({"config": cfg_json, "models": model_keys, "version": version}))
    return (root or store.root()) / "results" / f"{what}-{key[:12]}.npz", key


def check_result(path: Path, meta: dict) -> dict:
    """Check an evaluated result's sidecar as a whole and load its arrays.

    Checked: ``key``, ``sha256``, ``what``, ``config`` (an object), ``models`` (a list of keys) and
    ``version`` (an integer) present with their types; ``inference_revision``, where present (a
    result computed before it was recorded was computed at revision 1), one of
    the revisions of :data:`hnnbook.models.inference.FIELD`; the key recomputed from them; the checksum;
    the arrays load without pickles.

    Raises:
        store.StoreError: naming the file and the first thing that is wrong.
    """
    for name, kind in (("key", str), ("sha256", str), ("what", str), ("config", dict), ("models", list),
                       ("version", int)):
        if not isinstance(meta.get(name), kind) or isinstance(meta.get(name), bool):
            raise store.StoreError(path, f"sidecar lacks {name!r} or it is not a {kind.__name__}")
    try:
        inference.check_revision(inference.stored_revision(meta))
    except ValueError as e:
        raise store.StoreError(path, f"sidecar {e}") from None
    cfg_json = json.dumps(meta["config"], sort_keys=True, separators=(",", ":"))
    if result_location(meta["what"], cfg_json, meta["models"], path.parent.parent, meta["version"])[1] != meta["key"]:
        raise store.StoreError(path, "sidecar key is not the key of its own config, models and version")
    if meta["sha256"] != store.sha256_file(path):
        raise store.StoreError(path, "checksum differs from its sidecar")
    try:
        return store.read_arrays(path)
    except Exception as e:  # any failure to load is a bad artifact, reported by file
        raise store.StoreError(path, f"arrays do not load safely ({type(e).__name__}: {e})") from None


def older_inference(sidecars: list[Path]) -> list[str]:
    """One line per earlier inference revision that computed some of ``sidecars`` (the store's
    result sidecars; none recorded means revision 1, :mod:`hnnbook.models.inference`): still
    current, checked at that revision by ``verify --reevaluate``, and agreeing with a fresh
    evaluation at the current revision to round-off, not bits."""
    counts: dict[int, list[str]] = {}
    for side in sidecars:
        try:
            meta = store.read_json(side)
        except store.StoreError:
            continue
        then = inference.stored_revision(meta)
        if then != inference.REVISION and isinstance(meta.get("what"), str):
            counts.setdefault(then, []).append(meta["what"])
    folders = ", ".join(sorted({str(p.parent) for p in sidecars}))
    return [f"{folders}: {len(names)} result(s) computed at inference revision {then} (now {inference.REVISION}): "
            f"{', '.join(sorted(names))}; `verify --reevaluate` checks their bits at revision {then} on a "
            "platform promised them (elsewhere, at round-off and the current revision), and one evaluated afresh "
            "agrees with them to round-off, not bits (hnnbook/models/inference.py)"
            for then, names in sorted(counts.items())]


def train_all(jobs: list[Job], root: Path | None, progress) -> dict[Job, TrainedModel]:
    """Every job's trained model through the store, by job (never by position).

    Where the store lacks some (a changed setting), a ``tqdm.auto`` bar counts them (a widget in
    a notebook, text on a terminal) above each training's own epoch bar; ``progress=False`` draws
    nothing, and a store that holds them all draws nothing either.
    """
    missing = [] if progress is False else [j for j in jobs if not j.done(root)]
    if not missing:
        return {j: j.run(root, progress) for j in jobs}
    from tqdm.auto import tqdm

    out = {}
    with tqdm(total=len(missing), desc=f"training {len(missing)} of {len(jobs)} models (not in the store)",
              unit="model") as bar:
        for j in jobs:
            out[j] = j.run(root, progress)
            if j in missing:
                bar.update()
    return out


def by_kind_seed(trained: dict[Job, TrainedModel]) -> dict[tuple[str, int], TrainedModel]:
    """The trained models of one budget by ``(kind, seed)``."""
    return {(j.model.kind, j.train.seed): t for j, t in trained.items()}


def evaluate(what: str, cfg, trained: dict[Job, TrainedModel], compute, root: Path | None, layout=None, *,
             version: int = 1) -> Result:
    """The cached result of ``compute()`` (a dict of arrays) for ``cfg``, its trained models and
    the ``version`` of ``compute`` (see :class:`hnnbook.experiments.declare.Experiment`).

    A stored result is checked and loaded (:func:`hnnbook.store.fetch`); otherwise ``compute``
    runs on one torch and one BLAS thread (so the arrays do not depend on the machine's core
    count) and is written under the result's lock.
    """
    cfg_json = C.to_json(cfg)
    model_keys = [t.meta["key"] for t in trained.values()]
    path, key = result_location(what, cfg_json, model_keys, root, version)

    def make(path: Path) -> dict:
        if _FRESH_SEEDS.get() is not None and (root is None or Path(root).resolve() == store.root().resolve()):
            raise RuntimeError(f"{what}: not written into the store: its fresh sets were scored by "
                               f"{_FRESH_SEEDS.get()} seed(s) alone (fresh_seeds); evaluate into a scratch store")
        with torch_threads(1), threadpool_limits(1, user_api="blas"):
            arrays = compute()
        store.write_arrays(path, arrays)
        store.write_json(store.sidecar_path(path), {"key": key, "sha256": store.sha256_file(path), "what": what,
                                                    "config": json.loads(cfg_json), "models": model_keys,
                                                    "version": version, "platform": host.describe(),
                                                    "inference_revision": inference.current_revision()})
        return arrays

    arrays = store.fetch(path, key, lambda p: check_result(p, store.read_json(store.sidecar_path(p))), make,
                         again="evaluating it again", stacklevel=3)
    return Result(config=cfg, arrays=arrays, layout=layout or {}, source=f"experiment {what!r} (version {version})")


def rollout(dynamics, x0: torch.Tensor, t_max: float, dt: float, method=integrators.RK4_METHOD) -> np.ndarray:
    """States of ``dynamics`` from ``x0`` to ``t_max``, shape ``(n_points, n_traj, 2*dim)``; a learned
    model is rolled out through its NumPy inference field (:func:`hnnbook.models.fast`)."""
    if isinstance(dynamics, torch.nn.Module):
        dynamics = models.fast(dynamics)
    return integrators.integrate(dynamics, x0, dt=dt, n_steps=int(round(t_max / dt)), method=method).states.numpy()


@dataclass(frozen=True, eq=False)
class Scored:
    """A rollout with its metrics; every metric is NaN from the horizon at which it had diverged.

    Attributes:
        traj: states ``(n_points, N, 2*dim)``; energy: true H along them ``(n_points, N)``.
        drift, mse: ``(N, H)``, masked by :func:`hnnbook.metrics.mask_diverged`.
        first: step index of divergence (``n_points``: never); diverged: its time (inf: never).
        evals_per_step: field evaluations per step of this rollout (the solver's statistics).
    """

    traj: np.ndarray
    energy: np.ndarray
    first: np.ndarray
    drift: np.ndarray
    mse: np.ndarray
    diverged: np.ndarray
    evals_per_step: float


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
        return cls(data=data, system=data.system, dt=cfg.data.dt, x0=x0, idx=metrics.horizon_indices(cfg.horizons,
                   cfg.data.dt), ref=rollout(data.system, x0, cfg.t_max, cfg.data.dt))

    def energy(self, states: np.ndarray) -> np.ndarray:
        """True H along ``states`` (``(..., 2*dim)`` -> ``(...)``)."""
        return self.system.hamiltonian(torch.from_numpy(states)).numpy()

    @property
    def t_fig(self) -> np.ndarray:
        return np.arange(len(self.ref))[::STRIDE] * self.dt

    def score(self, dynamics, method=integrators.RK4_METHOD) -> Scored:
        """Roll ``dynamics`` out over the reference's span and score it, divergence detected
        (:func:`hnnbook.metrics.divergence_index`, with the system's ``divergence_radius``) and
        masked, never a silent NaN or inf."""
        if isinstance(dynamics, torch.nn.Module):
            dynamics = models.fast(dynamics)
        with np.errstate(all="ignore"):
            sol = integrators.integrate(dynamics, self.x0, dt=self.dt, n_steps=len(self.ref) - 1, method=method)
            return self._scored(sol.states.numpy(), sol.evals_per_step)

    def _scored(self, traj: np.ndarray, evals_per_step: float) -> Scored:
        """:meth:`score`'s metrics of one rollout ``traj`` from :attr:`x0` (inside ``np.errstate(all="ignore")``)."""
        first = metrics.divergence_index(traj, r_min=self.system.divergence_radius)
        e = self.energy(traj)
        drift = metrics.mask_diverged(metrics.max_energy_drift(e, self.idx), first, self.idx)
        err = metrics.mask_diverged(metrics.trajectory_mse(traj, self.ref, self.idx), first, self.idx)
        return Scored(traj=traj, energy=e, first=first, drift=drift, mse=err,
                      diverged=np.where(first < len(traj), first * self.dt, np.inf), evals_per_step=evals_per_step)

    def angular_drift(self, scored: Scored) -> np.ndarray | None:
        """``max_{t <= T} ||L(t) - L(0)||`` of a scored rollout ``(N, H)``, NaN once it had diverged;
        None on a system without angular momentum."""
        ang = getattr(self.system, "angular_momentum", None)
        if ang is None:
            return None
        with np.errstate(all="ignore"):
            L = ang(torch.from_numpy(scored.traj)).numpy()
            return metrics.mask_diverged(metrics.max_vector_drift(L, self.idx), scored.first, self.idx)

    def valid(self, scored: Scored) -> np.ndarray:
        """Valid-prediction time of a scored rollout: its first time ``||x̂ - x|| >`` :data:`VALID_THRESHOLD`."""
        return metrics.valid_time(scored.traj, self.ref, VALID_THRESHOLD, self.dt)

    def valid_true(self, seed: int) -> np.ndarray:
        """The same time for the *true* system started :data:`PERTURBATION` away from each test
        initial condition (a direction drawn from ``seed``): the system's own sensitivity."""
        d = np.random.default_rng(seed).normal(size=self.x0.shape)
        x0p = self.x0 + torch.from_numpy(PERTURBATION * d / np.linalg.norm(d, axis=1, keepdims=True))
        traj = rollout(self.system, x0p, (len(self.ref) - 1) * self.dt, self.dt)
        return metrics.valid_time(traj, self.ref, VALID_THRESHOLD, self.dt)

    def score_seeds(self, models_by_seed, method=integrators.RK4_METHOD):
        """:meth:`score` of one run over its seeds (in order): the stacked ``drift``, ``mse``,
        ``diverged`` and the list of :class:`Scored` (for what a run keeps beyond them); rolled out
        as one batch where they can be (:func:`hnnbook.models.inference.together`: the same bits)."""
        with np.errstate(all="ignore"):
            got = inference.together(models_by_seed, self.x0, dt=self.dt, n_steps=len(self.ref) - 1, method=method)
            scored = ([self.score(m, method) for m in models_by_seed] if got is None
                      else [self._scored(traj, got[1]) for traj in got[0]])
        stacked = {k: np.stack([getattr(s, k) for s in scored]) for k in ("drift", "mse", "diverged")}
        return stacked, scored

    def score_fresh(self, models_by_seed, method=integrators.RK4_METHOD):
        """:meth:`score_seeds` of a fresh set: every seed, or within :func:`fresh_seeds` the first
        ``k`` alone, the stacked arrays NaN for the others (the list of :class:`Scored` holds the
        scored seeds only)."""
        n = len(models_by_seed)
        k = min(_FRESH_SEEDS.get() or n, n)
        stacked, scored = self.score_seeds(models_by_seed[:k], method)
        return ({name: pad_seeds(v, n) for name, v in stacked.items()} if k < n else stacked), scored


def fit_mse(model_list, x: torch.Tensor, y: torch.Tensor) -> list[float]:
    """Derivative MSE of each model's field at ``x`` against ``y`` (paper §3.2 loss)."""
    with torch.no_grad():
        return [mse(m.vector_field(x), y) for m in model_list]
