"""Does this machine reproduce the committed models? The check behind ``verify --retrain``.

Contract: :func:`retrain_check` retrains the committed seed-42 pendulum models (MLP and HNN, the
paper's full protocol) and holds each against the promise that applies on this machine
(:func:`hnnbook.host.bit_promise`, comparing the platform in the committed sidecar with this one):

- **bits**: every weight and every loss of the history equal the committed ones exactly;
- **round-off** (another BLAS kernel, NumPy dispatch, architecture or library build): the losses of
  the first :data:`ROUNDOFF_EPOCHS` epochs agree to :data:`ROUNDOFF_RTOL`, and the retrained model's
  best validation MSE and test derivative MSE lie inside the 99 % prediction interval of the
  committed five seeds (:func:`prediction_band`). A round-off difference grows over 300 epochs until
  the retraining is a new draw from the seed distribution (a different BLAS kernel moves the losses
  by ~1e-15 in epoch 1 and ~1e-14 by epoch 8; after 300 epochs the weights differ like two seeds'),
  so the honest promise for the end result is that of a new seed.

:func:`fingerprint` is the short form (data, two epochs of each model, a rollout and its energy,
the exact pendulum solution) that catches the same differences in seconds; the tests run it under
emulated CPU paths.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import hashlib
import multiprocessing as mp
from dataclasses import dataclass

import numpy as np

from hnnbook import config as C
from hnnbook import host, models, store, training
from hnnbook.data import generate
from hnnbook.experiments import trained
from hnnbook.experiments.trained import experiment_jobs
from hnnbook.models import inference

#: Epochs whose losses the round-off promise compares, and the relative tolerance. Measured on one
#: AMD EPYC between OpenBLAS's SkylakeX and Haswell kernels and between NumPy's AVX-512 and AVX2
#: dispatch (``tools/host_dependence.py``): at most 3e-15 over the first 5 epochs, so 1e-12
#: leaves a 300x margin for round-off, while a change of arithmetic beyond round-off (a 1e-7
#: relative change of Adam's step) moved the first epochs' losses by ~1e-6 (tests/test_numerics.py).
ROUNDOFF_EPOCHS, ROUNDOFF_RTOL = 5, 1e-12
#: Coverage of the prediction interval for a new seed's metric (two-sided).
BAND_COVERAGE = 0.99


@dataclass(frozen=True)
class ModelCheck:
    """What the check found for one model.

    Attributes:
        label: the training (``system/kind/seed/n``).
        promise: ``"bits"`` or ``"round-off"``.
        why: for round-off, each platform field that differs from the committed sidecar's.
        ok: whether the promise held.
        findings: one line per comparison made.
    """

    label: str
    promise: str
    why: tuple[str, ...]
    ok: bool
    findings: tuple[str, ...]


def prediction_band(values, coverage: float = BAND_COVERAGE) -> tuple[float, float]:
    """The ``coverage`` prediction interval for one new draw, from ``values`` of other seeds.

    On log10 (the MSEs of different seeds are spread over factors, not differences):
    mean ± t_{(1+coverage)/2, n-1} · s · sqrt(1 + 1/n), mapped back.
    """
    from scipy import stats

    v = np.log10(np.asarray(values, dtype=float))
    n = v.size
    half = stats.t.ppf((1 + coverage) / 2, n - 1) * v.std(ddof=1) * np.sqrt(1 + 1 / n)
    return float(10 ** (v.mean() - half)), float(10 ** (v.mean() + half))


def _retrain(job, revision: int | None = None) -> tuple[dict, list, float]:
    """Retrain one job in a fresh process (the same path as ``reproduce``), at the kernel
    ``revision`` that trained the committed model where it can still run (:func:`hnnbook.models.replayable`)."""
    data = generate(job.data)
    runnable = models.model_class(job.model.kind).kernel_revisions if revision is not None else None
    with runnable.at(revision) if runnable is not None else contextlib.nullcontext():
        t = training.train(data, job.model, job.train)
    return ({k: v.clone() for k, v in t.model.state_dict().items()}, t.history.tolist(),
            held_out_mse(t.model, job.data))


def held_out_mse(model, data_cfg: C.DataConfig) -> float:
    """The model's derivative MSE on the held-out test pairs (the paper's fit metric)."""
    import torch

    x, y = generate(data_cfg).pairs("test")
    with torch.no_grad():
        return training.mse(model.vector_field(x), y)


def _committed(job, root):
    path, key = job.location(root)
    if store.lookup(path, key) is None:
        raise store.StoreError(path, f"no committed artifact for {job.label}; "
                                     "regenerate with `python -m hnnbook reproduce pendulum`")
    return trained.load(path)


def retrain_check(root=None, n_jobs: int = 2) -> list[ModelCheck]:
    """Retrain the committed seed-42 pendulum models and check them (see module docstring)."""
    cfg = C.ExperimentConfig()  # the paper's protocol, whatever the profile
    jobs = experiment_jobs(cfg)
    committed = {j: _committed(j, root) for j in jobs}
    targets = [j for j in jobs if j.train.seed == 42]
    revisions = [models.replayable(committed[j].meta, committed[j].model) for j in targets]
    with cf.ProcessPoolExecutor(min(n_jobs, len(targets)), mp_context=mp.get_context("spawn")) as pool:
        fresh = list(pool.map(_retrain, targets, revisions))
    here = host.describe()
    out = []
    for job, (state, history, fresh_test) in zip(targets, fresh, strict=False):
        c = committed[job]
        peers = [committed[j] for j in jobs if j.model == job.model]
        out.append(judge(job.label, c, state, np.asarray(history), fresh_test,
                         peer_best=[p.best_val for p in peers],
                         peer_test=[held_out_mse(p.model, job.data) for p in peers], here=here))
    return out


def judge(label: str, committed, state: dict, history: np.ndarray, fresh_test: float, *,
          peer_best, peer_test, here: dict) -> ModelCheck:
    """Hold one retraining against the promise that applies (see module docstring).

    Args:
        committed: the committed :class:`~hnnbook.training.TrainedModel` (its sidecar's platform
            decides the promise).
        state, history, fresh_test: the retrained weights, loss history ``(epochs, 2)`` and test MSE.
        peer_best, peer_test: the committed seeds' best validation and test MSEs (the band).
        here: this platform (:func:`hnnbook.host.describe`).
    """
    promised, why = host.bit_promise(committed.meta.get("platform"), here)
    changed = models.revision_change(committed.meta, committed.model)
    if changed:
        promised, why = False, [*why, f"kernel_revision: {changed[0]} -> {changed[1]}"]
    if promised:
        bad = [k for k, v in committed.model.state_dict().items() if not bool((v == state[k]).all())]
        same_hist = history.tolist() == committed.history.tolist()
        findings = (f"weights: {'all equal' if not bad else 'differ in ' + ', '.join(bad)}",
                    f"loss history: {'equal' if same_hist else 'differs'} over {len(history)} epochs")
        return ModelCheck(label, "bits", (), not bad and same_hist, findings)
    ch, k = committed.history, ROUNDOFF_EPOCHS
    rel = float(np.max(np.abs(history[:k] - ch[:k]) / np.abs(ch[:k])))
    findings = [f"first {k} epochs' losses: max relative difference {rel:.1e} (tolerance {ROUNDOFF_RTOL:.0e})"]
    ok = rel <= ROUNDOFF_RTOL
    for name, value, seeds in (("best validation MSE", float(history[:, 1].min()), peer_best),
                               ("test derivative MSE", fresh_test, peer_test)):
        lo, hi = prediction_band(seeds)
        inside = lo <= value <= hi
        ok &= inside
        findings.append(f"{name}: {value:.3e}, committed seeds {min(seeds):.3e}..{max(seeds):.3e}, "
                        f"{BAND_COVERAGE:.0%} band for a new seed [{lo:.3e}, {hi:.3e}]: "
                        f"{'inside' if inside else 'OUTSIDE'}")
    return ModelCheck(label, "round-off", tuple(why), bool(ok), tuple(findings))


def report(checks: list[ModelCheck]) -> str:
    """The check as lines of text: promise, reasons, findings, verdict."""
    lines = []
    for c in checks:
        lines.append(f"{c.label}: promise '{c.promise}' -> {'HELD' if c.ok else 'BROKEN'}")
        lines += [f"  platform differs: {w}" for w in c.why]
        lines += [f"  {f}" for f in c.findings]
    return "\n".join(lines)


def fingerprint(epochs: int = 2) -> dict:
    """Digests of everything whose bits the book depends on, in seconds rather than minutes.

    The pendulum data (RK4 on the true field: MKL's sin), ``epochs`` of the MLP and HNN on the
    NumPy engine (OpenBLAS products, the compiled tanh, Numba passes), a 200-step RK4 rollout of the HNN
    through the NumPy inference field (the compiled tanh, small products) with its true energy (MKL's
    cos), and the exact pendulum solution (SciPy's elliptic functions). Returns the digests and
    the raw loss histories (for round-off comparisons).
    """
    from hnnbook import exact, integrators, models

    def digest(*arrays) -> str:
        return hashlib.sha256(b"".join(np.ascontiguousarray(a).tobytes() for a in arrays)).hexdigest()[:16]

    data = generate(C.DataConfig())
    out = {"data": digest(data.trajectories), "histories": {}}
    x0 = data.initial_conditions("test")
    for kind in ("mlp", "hnn"):
        t = training.train(data, C.ModelConfig(kind=kind), C.TrainConfig(epochs=epochs, seed=42))
        out[f"weights_{kind}"] = digest(*(v.numpy() for v in t.model.state_dict().values()))
        out["histories"][kind] = t.history.tolist()
    traj = integrators.integrate(models.fast(t.model), x0, dt=0.01, n_steps=200, method=integrators.RK4_METHOD).states
    out["rollout_hnn"] = digest(traj.numpy(), data.system.hamiltonian(traj).numpy())
    out["exact"] = digest(exact.pendulum(x0.numpy(), np.linspace(0.0, 50.0, 501)))
    out["platform"] = host.describe()
    return out


def _largest_difference(old: dict, new: dict, names: list[str]) -> tuple[float, str]:
    """The largest relative difference over the arrays ``names`` of ``old`` and ``new`` and the
    array it is in (inf where an array is missing, changed shape, is not real floats or has its
    infinities or NaNs elsewhere)."""
    worst = (0.0, names[0])
    for k in names:
        a, b = old.get(k), new.get(k)
        if a is None or b is None or a.shape != b.shape or a.dtype.kind != "f" or b.dtype.kind != "f":
            return float("inf"), k
        fin = np.isfinite(a)
        if not np.array_equal(fin, np.isfinite(b)) or not np.array_equal(a[~fin], b[~fin], equal_nan=True):
            return float("inf"), k
        rel = np.abs(a[fin] - b[fin]) / np.maximum(np.abs(a[fin]), np.finfo(a.dtype).tiny)
        worst = max(worst, (float(np.max(rel, initial=0.0)), k))
    return worst


def differing(old: dict, new: dict) -> list[str]:
    """The names of the arrays (name -> array) that differ between ``old`` and ``new``, sorted: on
    one side alone, of another shape, or of other bits (NaN equal to NaN in float arrays)."""
    return [k for k in sorted(set(old) | set(new))
            if k not in old or k not in new or old[k].shape != new[k].shape
            or not np.array_equal(old[k], new[k], equal_nan=old[k].dtype.kind in "fc")]


def _reevaluate(name: str, scratch, fresh_seeds: int | None = None) -> str:
    """One experiment evaluated again into ``scratch`` and compared, array by array, with the
    stored result: the line :func:`hnnbook.runner.reevaluate` reports. Where the platform that computed the
    stored result is not one that promises this machine its bits (:func:`hnnbook.host.bit_promise`),
    a difference is reported with its size and the platform field that explains it, as
    :data:`NOT_PROMISED`, not as a failure. Where the bits are promised, the experiment is
    evaluated at the inference revision that computed the stored result (its sidecar's
    ``inference_revision``, 1 where it has none; :mod:`hnnbook.models.inference`), so a result of
    an older revision keeps its bit check; so is it where they are not promised but may still agree
    (:func:`hnnbook.host.may_agree`: an Intel Xeon's result on an AMD EPYC, both with AVX-512), so
    that bits which do agree are seen. Elsewhere the comparison can only be at round-off, and it
    is made at the current revision (:data:`hnnbook.models.inference.REVISION`, whose compiled
    ``tanh`` costs a third of revision 1's ``np.tanh`` on a CPU without AVX-512).

    ``fresh_seeds``: an experiment that scores fresh sets (``Experiment.fresh_axis``) scores them
    by the first that many seeds' models alone, and its fresh-set arrays are compared on those
    seeds (:func:`hnnbook.experiments.skeleton.fresh_seeds`); the line says so. Every other array is
    compared whole."""
    import contextlib
    import time

    from hnnbook.experiments import registry, skeleton

    exp = registry.get(name)
    old = exp.run(exp.preset(), progress=False).arrays
    path, _ = exp.location(exp.preset())
    meta = store.read_json(store.stored_sidecar(path))
    here = host.describe()
    promised, why = host.bit_promise(meta.get("platform"), here)
    stored_revision = inference.stored_revision(meta)
    replay = promised or host.may_agree(meta.get("platform"), here)
    revision = stored_revision if replay else inference.REVISION
    sampled = skeleton.fresh_arrays(old) if fresh_seeds is not None and exp.fresh_axis is not None else []
    t0 = time.perf_counter()
    with inference.at_revision(revision), (skeleton.fresh_seeds(fresh_seeds) if sampled else contextlib.nullcontext()):
        new = exp.run(exp.preset(), root=scratch, progress=False).arrays
    took = f"; evaluated again in {time.perf_counter() - t0:.0f} s"
    if revision != inference.REVISION:
        took += f" at inference revision {revision}, which computed it"
    elif revision != stored_revision:
        took += (f" at inference revision {revision}; revision {stored_revision} computed it, on a platform "
                 "that does not promise this one its bits")
    if sampled:
        n = old[sampled[0]].shape[exp.fresh_axis]
        k = min(fresh_seeds, n)
        took += f"; its fresh sets scored by the first {k} of {n} seeds alone (--fresh-seeds {fresh_seeds})"
        first = range(k)
        old = {a: v.take(first, exp.fresh_axis) if a in sampled else v for a, v in old.items()}
        new = {a: v.take(first, exp.fresh_axis) if a in sampled and v.ndim > exp.fresh_axis else v
               for a, v in new.items()}
    diffs = differing(old, new)
    if not diffs:
        return f"{name}: {len(old)} arrays {IDENTICAL}{took}"
    head = f"{name}: {len(diffs)} of {len(old)} arrays differ ({', '.join(diffs[:5])})"
    if promised:
        return head + took
    rel, where = _largest_difference(old, new, diffs)
    return f"{head}, at most {rel:.1e} relative ({where}); {NOT_PROMISED}: {why[0]}{took}"


#: What a line of :func:`hnnbook.runner.reevaluate` says of an experiment whose arrays all came back the same.
IDENTICAL = "bit-identical"
#: What it says where arrays differ but the stored result was computed on a platform that does not
#: promise this machine its bits: the check a refactor needs can only be made on one like it.
NOT_PROMISED = "bits not promised on this platform"


def identical(line: str) -> bool:
    """Whether a line of :func:`hnnbook.runner.reevaluate` found every array of its experiment bit-identical."""
    return f" arrays {IDENTICAL}; " in line


def not_promised(line: str) -> bool:
    """Whether a line of :func:`hnnbook.runner.reevaluate` found differences where bits are not promised
    (the stored result's platform differs from this one in a field that decides them)."""
    return f"; {NOT_PROMISED}: " in line


def scratch_store():
    """A scratch store holding a copy of the store's models and no results (a context manager
    yielding its folder): where :func:`hnnbook.runner.reevaluate` evaluates again."""
    import contextlib
    import shutil
    import tempfile
    from pathlib import Path

    @contextlib.contextmanager
    def scratch():
        with tempfile.TemporaryDirectory() as d:
            shutil.copytree(store.root() / "models", Path(d) / "models")
            yield Path(d)
    return scratch()
