"""Trained models through the store: the store wraps training from outside.

:mod:`hnnbook.training` trains and knows nothing of files. Here a training is a :class:`Job`
(data, model and train configs), its stored artifact is keyed by those configs and the
numerics version (:func:`model_key`), checked as a whole when it is loaded
(:func:`check_sidecar`), and trained under its lock and written atomically when it is missing
or bad (:func:`train_cached`).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from hnnbook import config as C
from hnnbook import host, kinds, models, store, systems
from hnnbook.data import generate
from hnnbook.training import TrainedModel, train


def model_key(data_cfg: C.DataConfig, model_cfg: C.ModelConfig, train_cfg: C.TrainConfig) -> str:
    """The store key of one training: its three configs, the schema and the numerics version."""
    cfg = {"data": C.to_dict(data_cfg), "model": C.to_dict(model_cfg), "train": C.to_dict(train_cfg)}
    return store.make_key("trained-model", json.dumps(cfg, sort_keys=True))


def model_path(data_cfg, model_cfg, train_cfg, key: str, root: Path | None = None) -> Path:
    """Where the training's weights live: ``models/<system>/<kind>-seed<s>-n<N>-<key>.pt``."""
    n = train_cfg.n_train_trajectories or data_cfg.split_counts[0]
    name = f"{model_cfg.kind}-seed{train_cfg.seed}-n{n}-{key[:12]}.pt"
    return (root or store.root()) / "models" / data_cfg.system / name


#: Sidecar fields of a stored model and their JSON types.
SIDECAR_FIELDS = {"system": str, "dim": int, "kind": str, "widths": (list, dict), "activation": str, "seed": int,
                  "n_parameters": int, "best_epoch": int, "best_val": float, "history": dict, "config": dict,
                  "key": str, "weights": str, "sha256": str, "platform": dict, "device": str, "engine": str,
                  "torch": str, "numpy": str, "n_train_pairs": int, "n_train_trajectories": int,
                  "train_seconds": (int, float)}
#: Fields a sidecar may have: the kernel revision (NumPy engine; absent means revision 1) and, for a
#: model a Dask worker trained, the worker's address and source digest (:mod:`hnnbook.cluster`).
OPTIONAL_FIELDS = {"kernel_revision": int, "worker": dict, "platform_note": str}


def _typed(meta: dict, name: str, kind, bad) -> None:
    if not isinstance(meta[name], kind) or isinstance(meta[name], bool):
        want = " or ".join(k.__name__ for k in (kind if isinstance(kind, tuple) else (kind,)))
        bad(f"sidecar field {name!r} is a {type(meta[name]).__name__}, not a {want}")


def _check_provenance(meta: dict, cfg: dict, bad) -> None:
    """The fields that say where and how a model was trained: the platform (which decides the
    retrain promise), device, engine, kernel revision, worker, training set and time."""
    platform = meta["platform"]
    lacking = [k for k in (*host.DECIDES_BITS, "cpu") if k not in platform]
    if lacking or not isinstance(platform.get("versions"), dict) or not all(
            isinstance(x, str) for x in platform["versions"].values()):
        bad(f"sidecar platform lacks {lacking[0]!r}" if lacking else "sidecar platform versions are not strings")
    train = cfg["train"]
    n_traj = train.n_train_trajectories or cfg["data"].split_counts[0]
    for name, want in (("device", train.device), ("engine", train.engine), ("n_train_trajectories", n_traj)):
        if meta[name] != want:
            bad(f"sidecar {name}={meta[name]!r} contradicts its config ({want!r})")
    if meta["n_train_pairs"] < 1 or meta["train_seconds"] < 0:
        bad("sidecar n_train_pairs is not >= 1 or train_seconds is negative")
    for name, kind in OPTIONAL_FIELDS.items():
        if name in meta:
            _typed(meta, name, kind, bad)
    if "kernel_revision" in meta and (meta["kernel_revision"] < 1 or train.engine != "numpy"):
        bad(f"sidecar kernel_revision={meta['kernel_revision']!r} is invalid: allowed an integer >= 1, "
            "for the numpy engine only")
    worker = meta.get("worker", {"address": "", "source": ""})
    if set(worker) != {"address", "source"} or not all(isinstance(x, str) for x in worker.values()):
        bad("sidecar worker is not {'address': str, 'source': str}")


def check_sidecar(path: Path, meta: dict) -> tuple[torch.nn.Module, np.ndarray]:
    """Check a stored model's sidecar as a whole and load its weights into the model it names.

    Checked: every field of :data:`SIDECAR_FIELDS` present with its type; the config rebuilds and
    its key is the sidecar's; kind, seed, dim, widths and history agree with the config and with
    each other; the payload's checksum; the weights load (``weights_only``) into the rebuilt model.

    Returns:
        The model (eval mode) and the history ``(epochs, 2)``.

    Raises:
        store.StoreError: naming the file and the first thing that is wrong.
    """
    def bad(reason: str):
        raise store.StoreError(path, reason)

    if not isinstance(meta, dict):
        bad(f"sidecar is not a JSON object (got {type(meta).__name__})")
    for name, kind in SIDECAR_FIELDS.items():
        if name not in meta:
            bad(f"sidecar lacks {name!r}")
        _typed(meta, name, kind, bad)
    try:
        cfg = {k: C.from_dict(meta["config"].get(k)) for k in ("data", "model", "train")}
    except (ValueError, TypeError, AttributeError) as e:
        bad(f"sidecar config does not rebuild ({e})")
    if model_key(cfg["data"], cfg["model"], cfg["train"]) != meta["key"]:
        bad("sidecar key is not the key of its own config")
    hist = meta["history"]
    if not (isinstance(hist.get("train"), list) and isinstance(hist.get("val"), list)
            and len(hist["train"]) == len(hist["val"]) == cfg["train"].epochs):
        bad(f"sidecar history is not {cfg['train'].epochs} epochs of train and validation losses")
    if not all(isinstance(x, float) for x in hist["train"] + hist["val"]):
        bad("sidecar history holds a loss that is not a number")
    history = np.array([hist["train"], hist["val"]], dtype=float).T
    _check_provenance(meta, cfg, bad)
    checks = {"system": cfg["data"].system, "kind": cfg["model"].kind, "seed": cfg["train"].seed,
              "dim": systems.get(cfg["data"].system).dim, "weights": Path(path).name}
    for name, want in checks.items():
        if meta[name] != want:
            bad(f"sidecar {name}={meta[name]!r} contradicts its config ({want!r})")
    if not 1 <= meta["best_epoch"] <= len(history) or meta["best_val"] != history[meta["best_epoch"] - 1, 1]:
        bad("sidecar best_epoch/best_val do not match its history")
    if meta["sha256"] != store.sha256_file(path):
        bad("checksum differs from its sidecar")
    model = models.build(cfg["model"], meta["dim"], dt=cfg["data"].dt)
    if recorded_widths(meta["widths"], meta["kind"]) != model.widths() or \
            meta["n_parameters"] != models.count_parameters(model):
        bad("sidecar widths/n_parameters do not match the model its config builds")
    try:
        model.load_state_dict(store.read_state_dict(path))
    except Exception as e:  # any failure to load is a bad artifact, reported by file
        bad(f"weights do not load into the model ({type(e).__name__}: {str(e).splitlines()[0]})")
    model.eval()
    return model, history


def recorded_widths(widths, kind: str):
    """A sidecar's ``widths`` in the form ``model.widths()`` has now (``dict[str, list[int]]``).
    Sidecars written before it had one type hold a layered net's as a list and a SympNet's as
    ``{"dim": d, "hidden": sizes}``: read as ``{"net": list}`` and ``{<its size field>: sizes}``."""
    if isinstance(widths, list):
        return {"net": widths}
    if isinstance(widths, dict) and set(widths) == {"dim", "hidden"} and kind in kinds.KINDS:
        return {kinds.KINDS[kind].sizes: widths["hidden"]}
    return widths


def _sidecars(paths: list[Path]):
    """``(path, sidecar)`` of each readable model sidecar among ``paths`` (one that cannot be read
    is :func:`hnnbook.upkeep.verify`'s problem, not a note's)."""
    for side in paths:
        try:
            yield side, store.read_json(side)
        except store.StoreError:
            continue


def older_kernels(sidecars: list[Path]) -> list[str]:
    """One line per model kind with models among ``sidecars`` (the store's model sidecars) trained
    by an earlier revision of its NumPy kernel than the current one
    (:func:`hnnbook.models.kernel_revision`): still current, but a retraining agrees with them to
    round-off, not bits."""
    counts: dict[tuple[str, int, int], int] = {}
    for _, meta in _sidecars(sidecars):
        cls = models.model_class(meta["kind"]) if meta.get("kind") in kinds.KINDS else None
        then = meta.get("kernel_revision", 1)
        if cls is None or isinstance(then, bool) or not isinstance(then, int):
            continue
        changed = models.revision_change(meta, cls)
        if changed:
            counts[(meta["kind"], *changed)] = counts.get((meta["kind"], *changed), 0) + 1
    folders = sorted({str(p.parent.parent) for p in sidecars})
    return [f"{', '.join(folders)}: {n} {kind} model(s) trained by kernel revision {then} (now {now}); a retraining "
            "agrees with them to round-off, not bits (benchmarks/speed/README.md, 'Kernel revisions')"
            for (kind, then, now), n in sorted(counts.items())]


def other_sources(sidecars: list[Path]) -> list[str]:
    """One line per model among ``sidecars`` that a Dask worker trained with source code other than
    this code's (its sidecar's ``worker.source`` is not :func:`hnnbook.host.source_digest`): the
    client proved the worker's arithmetic when it trained, but this code has changed since, or the
    artifact came from elsewhere."""
    here = host.source_digest()
    out = []
    for side, meta in _sidecars(sidecars):
        worker = meta.get("worker")
        if isinstance(worker, dict) and worker.get("source") != here:
            out.append(f"{side}: trained on worker {worker.get('address')} by source {str(worker.get('source'))[:12]}, "
                       f"not this code's {here[:12]}; it is current by key (move it away and run `reproduce` to train it here)")
    return out


def load(path: Path) -> TrainedModel:
    """A stored model from its weights file and sidecar, both checked (:func:`check_sidecar`).

    Raises:
        store.StoreError: the artifact is missing or not what its sidecar says, naming the file.
    """
    side = store.sidecar_path(path)
    if not Path(path).exists() or not side.exists():
        raise store.StoreError(path, "missing (weights or sidecar)")
    meta = store.read_json(side)
    model, history = check_sidecar(path, meta)
    return TrainedModel(model=model, history=history, best_epoch=meta["best_epoch"], meta=meta)


def epoch_bar(label: str, epochs: int):
    """A progress callback for :func:`~hnnbook.training.train` drawing a ``tqdm.auto`` bar (a
    widget in a notebook, text on a terminal) of epochs done, with the losses; call ``.close()``
    when done."""
    from tqdm.auto import tqdm

    bar = tqdm(total=epochs, desc=f"training {label}", unit="epoch", leave=False)

    def progress(epoch, total, train_loss, val_loss):
        bar.update(epoch - bar.n)
        bar.set_postfix_str(f"train {train_loss:.2e} val {val_loss:.2e}", refresh=False)

    progress.close = bar.close
    return progress


def train_cached(data_cfg: C.DataConfig, model_cfg: C.ModelConfig, train_cfg: C.TrainConfig, *,
                 root: Path | None = None, progress=None) -> TrainedModel:
    """:func:`~hnnbook.training.train` through the store (:func:`hnnbook.store.fetch`): a hit
    loads, a miss trains under the artifact's lock and writes atomically; a bad artifact is
    reported before it is retrained. ``progress``: a ``train`` callback; None draws an
    :func:`epoch_bar`; False shows nothing.

    Raises:
        store.StoreError: the store is not writable (checked before training), naming the folder.
    """
    key = model_key(data_cfg, model_cfg, train_cfg)
    path = model_path(data_cfg, model_cfg, train_cfg, key, root)

    def make(path: Path) -> TrainedModel:
        label = f"{data_cfg.system}/{model_cfg.kind}/seed{train_cfg.seed}"
        bar = epoch_bar(label, train_cfg.epochs) if progress is None else None
        callback = bar if bar is not None else (progress or None)  # False: no callback at all
        try:
            result = train(generate(data_cfg), model_cfg, train_cfg, progress=callback)
        finally:
            if bar is not None:
                bar.close()
        store.write_state_dict(path, result.model.state_dict())
        meta = dict(result.meta, key=key, weights=path.name, sha256=store.sha256_file(path),
                    config={"data": C.to_dict(data_cfg), "model": C.to_dict(model_cfg),
                            "train": C.to_dict(train_cfg)})
        store.write_json(store.sidecar_path(path), meta)
        return TrainedModel(model=result.model, history=result.history, best_epoch=result.best_epoch, meta=meta)

    return store.fetch(path, key, load, make, again="retraining it")


@dataclass(frozen=True)
class Job:
    """One training: what ``reproduce`` schedules and an experiment trains through the store."""

    data: C.DataConfig
    model: C.ModelConfig
    train: C.TrainConfig

    @property
    def label(self) -> str:
        n = self.train.n_train_trajectories or self.data.split_counts[0]
        return f"{self.data.system}/{self.model.kind}/seed{self.train.seed}/n{n}"

    def run(self, root: Path | None = None, progress=None) -> TrainedModel:
        return train_cached(self.data, self.model, self.train, root=root, progress=progress)

    def location(self, root: Path | None = None) -> tuple[Path, str]:
        """Path and key of this training's stored model."""
        key = model_key(self.data, self.model, self.train)
        return model_path(self.data, self.model, self.train, key, root), key

    def done(self, root: Path | None = None) -> bool:
        """Stored, at its path or at its write target (:func:`hnnbook.store.write_target`)."""
        path, key = self.location(root)
        return any(store.problem(p, key, check_sidecar) is None for p in dict.fromkeys((path, store.write_target(path))))


def experiment_jobs(cfg: C.ExperimentConfig, n_train: int | None = None) -> list[Job]:
    """Every (model, seed) training of ``cfg``, optionally at a training budget, seed-major."""
    return [Job(cfg.data, m, dataclasses.replace(cfg.train, seed=s, n_train_trajectories=n_train))
            for s in cfg.seeds for m in cfg.models]
