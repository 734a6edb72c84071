"""hnnbook.store: keys, atomic writes, safe loads, cache hits equal fresh runs."""

import os
import signal
import subprocess
import sys
import textwrap

import pytest
import torch

from hnnbook import config as C
from hnnbook import store, training

DATA = C.DataConfig(n_trajectories=20, t_end=2.0)
TRAIN = C.TrainConfig(epochs=2, batch_size=256)


def test_cache_hit_identical_to_fresh_run(store_dir):
    """A store hit returns weights and history bit-identical to a fresh training."""
    first = training.train_cached(DATA, C.ModelConfig(kind="hnn"), TRAIN)
    hit = training.train_cached(DATA, C.ModelConfig(kind="hnn"), TRAIN)
    fresh = training.train(training.generate(DATA), C.ModelConfig(kind="hnn"), TRAIN)
    for a, b, c in zip(first.model.parameters(), hit.model.parameters(), fresh.model.parameters()):
        assert torch.equal(a, b) and torch.equal(b, c)
    assert (hit.history == fresh.history).all()
    assert len(list((store_dir / "models" / "pendulum").glob("*.pt"))) == 1


def test_key_changes_with_config_and_not_with_other_systems_fields():
    """The key changes with any field that changes the answer and ignores fields of other systems."""
    base = training.model_key(DATA, C.ModelConfig(kind="mlp"), TRAIN)
    assert base != training.model_key(DATA, C.ModelConfig(kind="mlp"), C.TrainConfig(epochs=3, batch_size=256))
    assert base != training.model_key(C.DataConfig(n_trajectories=21, t_end=2.0), C.ModelConfig(kind="mlp"), TRAIN)
    assert base != training.model_key(DATA, C.ModelConfig(kind="hnn"), TRAIN)
    assert base == training.model_key(C.DataConfig(n_trajectories=20, t_end=2.0), C.ModelConfig(kind="mlp"), TRAIN)
    # Kepler's and Henon-Heiles' initial-condition fields do not change pendulum data
    other = C.DataConfig(n_trajectories=20, t_end=2.0, r_min=0.5, r_max=2.0, e_min=0.01, e_max=0.1)
    assert base == training.model_key(other, C.ModelConfig(kind="mlp"), TRAIN)
    assert base != training.model_key(C.DataConfig(n_trajectories=20, t_end=2.0, ic_box=0.9),
                                      C.ModelConfig(kind="mlp"), TRAIN)


def test_key_follows_the_numerics_version_not_the_source_text(monkeypatch):
    """Keys hash (what, schema, numerics version, config) only: the same for the same config
    whatever the source says, and different once NUMERICS is bumped (tests/test_numerics.py guards
    when it must be)."""
    base = training.model_key(DATA, C.ModelConfig(kind="mlp"), TRAIN)
    cfg = {"data": C.to_dict(DATA), "model": C.to_dict(C.ModelConfig(kind="mlp")), "train": C.to_dict(TRAIN)}
    import hashlib
    import json
    h = hashlib.sha256()
    for part in ("trained-model", str(store.SCHEMA), str(store.NUMERICS), json.dumps(cfg, sort_keys=True)):
        h.update(part.encode() + b"\0")
    assert base == h.hexdigest()
    monkeypatch.setattr(store, "NUMERICS", store.NUMERICS + 1)
    assert training.model_key(DATA, C.ModelConfig(kind="mlp"), TRAIN) != base


def test_sidecar_is_self_describing(store_dir):
    """The JSON sidecar names system, kind, widths, activation, seed, weights file and config."""
    t = training.train_cached(DATA, C.ModelConfig(kind="mlp"), TRAIN)
    meta = t.meta
    assert meta["widths"] == [2, 64, 64, 64, 2] and meta["kind"] == "mlp" and meta["activation"] == "tanh"
    assert meta["seed"] == 42 and meta["n_train_trajectories"] == 14 and meta["weights"].endswith(".pt")
    assert meta["config"]["train"]["epochs"] == 2
    sd = torch.load(store_dir / "models" / "pendulum" / meta["weights"], weights_only=True)
    assert list(sd) == [f"net.{i}.{w}" for i in (0, 2, 4, 6) for w in ("weight", "bias")]


def test_corrupted_payload_is_a_miss(store_dir):
    """A payload whose checksum no longer matches its sidecar is not served."""
    t = training.train_cached(DATA, C.ModelConfig(kind="mlp"), TRAIN)
    path = store_dir / "models" / "pendulum" / t.meta["weights"]
    path.write_bytes(path.read_bytes()[:-10])
    assert store.lookup(path, t.meta["key"]) is None


def test_weights_load_refuses_pickled_code(tmp_path):
    """Loading goes through weights_only: a pickle that would run code is refused."""
    class Evil:
        def __reduce__(self):
            return (os.system, ("echo pwned",))
    path = tmp_path / "evil.pt"
    torch.save({"x": Evil()}, path)
    with pytest.raises(Exception):
        store.read_state_dict(path)


def test_killed_writer_leaves_previous_file_intact(tmp_path):
    """SIGKILL during an atomic write leaves the previous content and no partial target."""
    target = tmp_path / "a.bin"
    store.atomic_write_bytes(target, b"old")
    code = textwrap.dedent(f"""
        import os, sys, hnnbook.store as s
        real = os.fsync
        def slow(fd):
            sys.stdout.write("ready\\n"); sys.stdout.flush()
            import time; time.sleep(60)
        os.fsync = slow
        s.atomic_write_bytes({str(target)!r}, b"new" * 1_000_000)
    """)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ready"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert target.read_bytes() == b"old"
