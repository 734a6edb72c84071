"""The on-disk result store: atomic writes, safe loads, keys that name what changed.

Contract:
- A *key* is the SHA-256 of (what is stored, the store's schema version :data:`SCHEMA`, the
  numerics version :data:`NUMERICS`, the canonical config JSON). A stored result is used only
  when its sidecar key equals the key computed now; otherwise it is a miss and is recomputed.
  The source text is not part of the key, so a refactor keeps every artifact; what guards the
  key instead is ``tests/test_numerics.py``, golden values of a short training of every model
  kind and a short rollout of every integrator, which fails when a change moves the arithmetic
  beyond round-off until :data:`NUMERICS` is bumped (and the artifacts are regenerated). Hits
  are bit-identical to a fresh computation on the platform that made them (see
  :mod:`hnnbook.host` for what a platform is).
- Every write goes to a temporary file in the same folder, is flushed and fsync'ed, then
  renamed over the target (``os.replace``), so a killed writer never leaves a half-file.
- Loads never unpickle: weights with ``torch.load(weights_only=True)``, arrays with
  ``np.load(allow_pickle=False)``, metadata as JSON.

The committed store is ``data/`` at the repository root; ``HNNBOOK_STORE`` points elsewhere.
"""

from __future__ import annotations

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


def root() -> Path:
    """The store folder: ``$HNNBOOK_STORE`` or ``<repo>/data``."""
    env = os.environ.get("HNNBOOK_STORE")
    return Path(env) if env else PACKAGE_DIR.parent / "data"


def make_key(what: str, config_json: str) -> str:
    """The key of a result (see module docstring)."""
    h = hashlib.sha256()
    for part in (what, str(SCHEMA), str(NUMERICS), config_json):
        h.update(part.encode() + b"\0")
    return h.hexdigest()


def sha256_file(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temp file + fsync + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_json(path: Path, obj) -> None:
    atomic_write_bytes(path, (json.dumps(obj, indent=1, sort_keys=True) + "\n").encode())


def read_json(path: Path):
    return json.loads(Path(path).read_text())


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
    """The sidecar of ``path`` if it exists with this key and an intact payload, else None."""
    side = sidecar_path(path)
    if not (Path(path).exists() and side.exists()):
        return None
    meta = read_json(side)
    if meta.get("key") != key or meta.get("sha256") != sha256_file(path):
        return None
    return meta
