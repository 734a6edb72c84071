"""The on-disk result store: atomic writes, safe loads, keys that name what changed.

Contract:
- A *key* is the SHA-256 of (what is stored, the store's schema version :data:`SCHEMA`, the
  numerics version :data:`NUMERICS`, the canonical config JSON). A stored result is used only
  when its sidecar key equals the key computed now; otherwise it is a miss and is recomputed.
  The source text is not part of the key, so a refactor keeps every artifact; what guards the
  key instead is ``tests/test_numerics.py``, golden values of a short training of every model
  kind and a short rollout of every integrator, which fails when a change moves the arithmetic
  beyond round-off until :data:`NUMERICS` is bumped (and the artifacts are regenerated). Hits
  are bit-identical to a fresh computation on the platform and by the kernel revision that made
  them (see :mod:`hnnbook.host` for what a platform is, :func:`hnnbook.models.kernel_revision` for
  a kernel rewritten within round-off); elsewhere they agree with it to round-off.
- Every write goes to a temporary file in the same folder, is flushed and fsync'ed, then
  renamed over the target (``os.replace``), so a killed writer never leaves a half-file.
- Loads never unpickle: weights with ``torch.load(weights_only=True)``, arrays with
  ``np.load(allow_pickle=False)``, metadata as JSON.

The committed store is ``data/`` at the repository root, used by the ``full`` profile;
``HNNBOOK_STORE`` points elsewhere (a relative path is taken from the repository root, so a
notebook kernel, which runs in ``chapters/``, means the same folder as the shell). Any other
profile writes its own store, ``_store/<profile>/``, and may never use ``data/``.

The committed store is read-only except inside :func:`writing_committed` (what ``python -m
hnnbook reproduce`` runs under): anywhere else, a chapter or a script that meets a miss in
``data/`` (a changed setting, say) writes the new artifact at the same relative path under the
overlay ``_store/full/`` (ignored by git), and reads it from there next time
(:func:`write_target`). Editing a chapter never changes what is committed.

The store owns only files named like its artifacts (:func:`hnnbook.upkeep.owned`): ``--prune``
removes nothing else. Each write of an artifact holds a per-artifact lock (:func:`locked`), so concurrent runs
never compute the same artifact twice, and a temporary file whose lock is free is a leftover of a
killed writer, which the next run removes (:func:`hnnbook.upkeep.leftovers`). A bad artifact that is made anew
is first moved to ``set-aside/`` under the store's root (:func:`set_aside`): a repair never
deletes, and ``verify`` names what was set aside.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import io
import json
import os
import tempfile
from pathlib import Path

import numpy as np
import torch

#: Layout of keys, names and sidecars.
SCHEMA = 2
#: The arithmetic every stored result depends on: bump it with any change that moves a result
#: beyond round-off (``tests/test_numerics.py`` fails until then), and regenerate the store.
NUMERICS = 1
PACKAGE_DIR = Path(__file__).resolve().parent


REPO = PACKAGE_DIR.parent
COMMITTED = REPO / "data"
#: Where misses of the committed store are written outside :func:`writing_committed`.
OVERLAY = REPO / "_store" / "full"
#: Set (to "1") while misses may be written into the committed store; an environment variable,
#: so the worker processes ``reproduce --jobs`` spawns inherit it.
WRITE_COMMITTED = "HNNBOOK_WRITE_COMMITTED"


class StoreError(RuntimeError):
    """A store that cannot be used, or an artifact that is not what its sidecar says.

    Attributes:
        path: the file or folder concerned; reason: what is wrong with it. The message is
            ``"<path>: <reason>"``.
    """

    def __init__(self, path, reason: str):
        super().__init__(f"{path}: {reason}")
        self.path, self.reason = Path(path), reason


def root() -> Path:
    """The store folder: ``$HNNBOOK_STORE`` (relative: from the repository root), else ``data/``
    under the ``full`` profile and ``_store/<profile>/`` under any other.

    Raises:
        ValueError: a non-full profile pointed at the committed store.
    """
    from hnnbook.config import profile

    prof = profile()
    env = os.environ.get("HNNBOOK_STORE")
    if env:
        path = Path(env).expanduser()
        path = path if path.is_absolute() else REPO / path
    else:
        path = COMMITTED if prof == "full" else REPO / "_store" / prof
    if prof != "full" and path.resolve() == COMMITTED.resolve():
        raise ValueError(f"HNNBOOK_STORE={env!r} is invalid under HNNBOOK_PROFILE={prof!r}: the committed store "
                         f"data/ holds the full protocol only; allowed any other folder (default _store/{prof})")
    return path


@contextlib.contextmanager
def writing_committed():
    """Within: a miss of the committed store ``data/`` is written into it (``reproduce`` only)."""
    old = os.environ.get(WRITE_COMMITTED)
    os.environ[WRITE_COMMITTED] = "1"
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(WRITE_COMMITTED, None)
        else:
            os.environ[WRITE_COMMITTED] = old


def write_target(path: Path) -> Path:
    """Where a miss of the artifact ``path`` is written: ``path`` itself, except for an artifact of
    the committed store outside :func:`writing_committed`, which goes to the same relative path
    under :data:`OVERLAY`."""
    path = Path(path)
    try:
        rel = path.resolve().relative_to(COMMITTED.resolve())
    except ValueError:
        return path
    return path if os.environ.get(WRITE_COMMITTED) == "1" else OVERLAY / rel


def lock_path(path: Path) -> Path:
    path = Path(path)
    return path.with_name(f".{path.name}.lock")


@contextlib.contextmanager
def locked(path: Path):
    """Hold the lock of the artifact at ``path`` (blocking) for the duration."""
    lock = lock_path(path)
    lock.parent.mkdir(parents=True, exist_ok=True)
    with open(lock, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def probe_writable(base: Path | None = None) -> Path:
    """Check that the store can be written (before any work starts).

    Raises:
        StoreError: naming the folder and why (read-only, not a folder, no space).
    """
    base = base or root()
    try:
        base.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=base, prefix=".probe.", suffix=".tmp")
        os.close(fd)
        os.unlink(tmp)
    except OSError as e:
        raise StoreError(base, f"the store is not writable ({e.strerror or e})") from None
    return base


def make_key(what: str, config_json: str) -> str:
    """The key of a result (see module docstring)."""
    h = hashlib.sha256()
    for part in (what, str(SCHEMA), str(NUMERICS), config_json):
        h.update(part.encode() + b"\0")
    return h.hexdigest()


def sha256_file(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temp file + fsync + rename).

    Raises:
        StoreError: the write failed (full disk, read-only folder), naming the file; the previous
            content of ``path``, if any, is left intact.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as e:
        raise StoreError(path, f"cannot write ({e.strerror or e})") from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as e:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise StoreError(path, f"cannot write ({e.strerror or e}); the previous file, if any, is intact") from None
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def json_bytes(obj) -> bytes:
    """A sidecar's bytes, as the store writes every sidecar."""
    return (json.dumps(obj, indent=1, sort_keys=True) + "\n").encode()


def write_json(path: Path, obj) -> None:
    atomic_write_bytes(path, json_bytes(obj))


def read_json(path: Path) -> dict:
    """A sidecar: a JSON object.

    Raises:
        StoreError: unreadable, empty, truncated or not an object, naming the file.
    """
    try:
        obj = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise StoreError(path, f"sidecar is not readable JSON ({e})") from None
    if not isinstance(obj, dict):
        raise StoreError(path, f"sidecar is not a JSON object (got {type(obj).__name__})")
    return obj


def write_state_dict(path: Path, state: dict) -> None:
    buf = io.BytesIO()
    torch.save({k: v.detach().clone().contiguous() for k, v in state.items()}, buf)
    atomic_write_bytes(path, buf.getvalue())


def read_state_dict(path: Path) -> dict:
    return torch.load(path, map_location="cpu", weights_only=True)


def write_arrays(path: Path, arrays: dict) -> None:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def read_arrays(path: Path) -> dict:
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def sidecar_path(path: Path) -> Path:
    return Path(path).with_suffix(".json")


def stored_sidecar(path: Path) -> Path:
    """The sidecar of the stored artifact ``path``: beside it, or beside its :func:`write_target`
    (the overlay) where the committed store does not hold it."""
    side = sidecar_path(path)
    return side if side.exists() else sidecar_path(write_target(path))


def lookup(path: Path, key: str) -> dict | None:
    """The sidecar of ``path`` if it exists with this key and an intact payload, else None
    (:func:`problem` says why)."""
    return None if problem(path, key) else read_json(sidecar_path(path))


def fetch(path: Path, key: str, load, make, *, again: str, stacklevel: int = 2):
    """What every cached computation does: ``load(p)`` the artifact when it is current and intact
    at ``path`` or at its :func:`write_target`, else ``make(p)`` (which computes and writes it at
    ``p``, the write target) holding the artifact's lock.

    ``load`` checks the artifact as a whole and raises :class:`StoreError` for a bad one: that is a
    bad artifact like a wrong checksum, made anew, not an error. The store is probed for
    writability before ``make`` runs; a run that waited for the lock loads what the other one
    wrote; an artifact that exists but is bad is reported (a warning naming the file, the reason
    and ``again``, what happens now), and the bad files at the write target are moved aside
    (:func:`set_aside`, never deleted) before it is made anew. ``stacklevel`` is that of the
    warning as seen from the caller of ``fetch``.
    """
    import warnings

    path = Path(path)
    value, why = _served(path, key, load)
    if why is None:
        return value
    target = write_target(path)
    if target != path:
        value, why_target = _served(target, key, load)
        if why_target is None:
            return value
    probe_writable(target.parent)
    with locked(target):
        value, why_target = _served(target, key, load)
        if why_target is None:  # another run wrote it while this one waited
            return value
        for p, reason in ((path, why), (target, why_target))[: 1 if target == path else 2]:
            if reason not in ("missing", "key is not current"):
                warnings.warn(f"{p}: {reason}; {again}", stacklevel=stacklevel + 1)
        set_aside(target, why_target)
        return make(target)


def _served(path: Path, key: str, load):
    """``(load(path), None)`` for a current, intact artifact, else ``(None, why)``."""
    why = problem(path, key)
    if why is not None:
        return None, why
    try:
        return load(path), None
    except StoreError as e:
        return None, e.reason


#: Where a bad artifact is moved before it is made anew, relative to the store's root.
SET_ASIDE = "set-aside"


def _root_of(path: Path) -> Path:
    """The store folder an artifact's path lies in (``models/<system>/`` or ``results/``)."""
    path = Path(path)
    return path.parents[2] if path.parent.parent.name == "models" else path.parents[1]


def set_aside(path: Path, reason: str) -> list[Path]:
    """Move what exists of the artifact at ``path`` (payload and sidecar) to
    ``<store>/set-aside/<UTC time>/<its relative path>``, with a ``.why`` file holding ``reason``,
    so a repair never deletes what it replaces; returns the new paths. Nothing to move: ``[]``."""
    import datetime

    pair = [p for p in (Path(path), sidecar_path(path)) if p.exists()]
    if not pair:
        return []
    base = _root_of(path)
    stamp = datetime.datetime.now(datetime.UTC).strftime("%Y%m%dT%H%M%S.%fZ")
    out = []
    try:
        for p in pair:
            dest = base / SET_ASIDE / stamp / p.relative_to(base)
            dest.parent.mkdir(parents=True, exist_ok=True)
            os.replace(p, dest)
            out.append(dest)
    except OSError as e:
        raise StoreError(path, f"cannot move the bad artifact aside to {base / SET_ASIDE} ({e.strerror or e}); "
                               "nothing was deleted") from None
    atomic_write_bytes(out[0].with_name(Path(path).name + ".why"), f"{reason}\n".encode())
    return out


def problem(path: Path, key: str, check=None) -> str | None:
    """Why the artifact at ``path`` cannot be served for ``key`` (None: it can): missing, an
    unreadable sidecar, another key, a payload whose checksum differs, or (with ``check``, a
    callable ``check(path, sidecar)`` that raises :class:`StoreError`) a sidecar that fails it."""
    side = sidecar_path(path)
    if not Path(path).exists() or not side.exists():
        return "missing"
    try:
        meta = read_json(side)
    except StoreError as e:
        return e.reason
    if meta.get("key") != key:
        return "key is not current"
    if meta.get("sha256") != sha256_file(path):
        return "checksum differs from its sidecar"
    if check is not None:
        try:
            check(Path(path), meta)
        except StoreError as e:
            return e.reason
    return None
