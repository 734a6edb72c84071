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

The store owns only files named like its artifacts (:func:`owned`): ``--prune`` removes nothing
else. Each write of an artifact holds a per-artifact lock (:func:`locked`), so concurrent runs
never compute the same artifact twice, and a temporary file whose lock is free is a leftover of a
killed writer, which the next run removes (:func:`leftovers`).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import io
import json
import os
import re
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


#: The names the store gives its files, relative to its root (anything else is not the store's).
_MODEL = re.compile(r"models/[a-z_]+/[a-z_]+-seed\d+-n\d+-[0-9a-f]{12}\.(pt|json)")
_RESULT = re.compile(r"results/[a-z_]+-[0-9a-f]{12}\.(npz|json)")
_TEMP = re.compile(r"(models/[a-z_]+|results)/\.(?P<target>[^/]+)\.[^./]+\.tmp")
_LOCK = re.compile(r"(models/[a-z_]+|results)/\.(?P<target>[^/]+)\.lock")


def owned(path: Path, base: Path | None = None) -> str | None:
    """What the store's name for ``path`` says it is (``"artifact"``, ``"temporary"``,
    ``"lock"``), or None for a file that is not the store's."""
    try:
        rel = Path(path).relative_to(base or root()).as_posix()
    except ValueError:
        return None
    for kind, pattern in (("artifact", _MODEL), ("artifact", _RESULT), ("temporary", _TEMP), ("lock", _LOCK)):
        if pattern.fullmatch(rel):
            return kind
    return None


def _lock_path(path: Path) -> Path:
    path = Path(path)
    return path.with_name(f".{path.name}.lock")


@contextlib.contextmanager
def locked(path: Path):
    """Hold the lock of the artifact at ``path`` (blocking) for the duration."""
    lock = _lock_path(path)
    lock.parent.mkdir(parents=True, exist_ok=True)
    with open(lock, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def _lock_free(target: Path) -> bool:
    lock = _lock_path(target)
    if not lock.exists():
        return True
    with open(lock, "a") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False
        fcntl.flock(f, fcntl.LOCK_UN)
        return True


def leftovers(base: Path | None = None, *, locks: bool = False) -> list[Path]:
    """Temporary files of killed writers: the store's temp names whose artifact nobody is writing;
    with ``locks``, also the lock files nobody holds (removed only by an explicit ``--prune``:
    a run that deleted a lock file could race a run about to take it)."""
    base = base or root()
    out = []
    for p in sorted(base.glob("**/.*.tmp")) + (sorted(base.glob("**/.*.lock")) if locks else []):
        m = (_TEMP if p.suffix == ".tmp" else _LOCK).fullmatch(p.relative_to(base).as_posix())
        if m and _lock_free(p.with_name(m.group("target"))):
            out.append(p)
    return out


def clean_leftovers(base: Path | None = None) -> list[Path]:
    """Remove :func:`leftovers`; returns what was removed."""
    gone = leftovers(base)
    for p in gone:
        p.unlink(missing_ok=True)
    return gone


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


def write_json(path: Path, obj) -> None:
    atomic_write_bytes(path, (json.dumps(obj, indent=1, sort_keys=True) + "\n").encode())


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


def lookup(path: Path, key: str) -> dict | None:
    """The sidecar of ``path`` if it exists with this key and an intact payload, else None
    (:func:`problem` says why)."""
    return None if problem(path, key) else read_json(sidecar_path(path))


def fetch(path: Path, key: str, load, make, *, again: str, stacklevel: int = 2):
    """What every cached computation does: ``load(p)`` the artifact when it is current and intact
    at ``path`` or at its :func:`write_target`, else ``make(p)`` (which computes and writes it at
    ``p``, the write target) holding the artifact's lock.

    The store is probed for writability before ``make`` runs; a run that waited for the lock loads
    what the other one wrote; an artifact that exists but is bad is reported (a warning naming the
    file, the reason and ``again``, what happens now) before it is made anew. ``stacklevel`` is
    that of the warning as seen from the caller of ``fetch``.
    """
    import warnings

    path = Path(path)
    if problem(path, key) is None:
        return load(path)
    target = write_target(path)
    if target != path and problem(target, key) is None:
        return load(target)
    probe_writable(target.parent)
    with locked(target):
        why = problem(target, key)
        if why is None:  # another run wrote it while this one waited
            return load(target)
        for p, reason in ((path, problem(path, key)), (target, why))[: 1 if target == path else 2]:
            if reason not in ("missing", "key is not current"):
                warnings.warn(f"{p}: {reason}; {again}", stacklevel=stacklevel + 1)
        return make(target)


def problem(path: Path, key: str) -> str | None:
    """Why the artifact at ``path`` cannot be served for ``key`` (None: it can): missing, an
    unreadable sidecar, another key, or a payload whose checksum differs."""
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
    return None
