"""hnnbook.store: keys, atomic writes, safe loads, cache hits equal fresh runs."""

import json
import os
import re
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


# --- issue 13: nothing lost, nothing silent ---------------------------------------------------

def test_prune_takes_only_the_stores_own_files(tmp_path, monkeypatch):
    """Defect 1: --prune's list holds stale artifacts (by the store's names) and leftovers, never a
    file the store did not name."""
    from hnnbook import cli

    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    monkeypatch.setenv("HNNBOOK_STORE", str(tmp_path))
    (tmp_path / "sub").mkdir()
    (tmp_path / "notes.txt").write_text("mine")
    (tmp_path / "sub" / "important.csv").write_text("1,2")
    stale = tmp_path / "models" / "pendulum" / "mlp-seed1-n1-000000000000.pt"
    stale.parent.mkdir(parents=True)
    stale.write_bytes(b"x")
    tmp = stale.with_name(".mlp-seed1-n1-000000000000.pt.abcd1234.tmp")
    tmp.write_bytes(b"half")
    odd = stale.with_name("my-model.pt")
    odd.write_bytes(b"y")
    assert cli.orphans(tmp_path) == sorted([stale, tmp])
    assert cli.main(["reproduce", "pendulum", "--jobs", "1", "--prune"]) == 0
    assert (tmp_path / "notes.txt").exists() and (tmp_path / "sub" / "important.csv").exists() and odd.exists()
    assert not stale.exists() and not tmp.exists()


def test_a_non_full_profile_never_uses_the_committed_store(monkeypatch):
    """Defect 1: without HNNBOOK_STORE the quick profile writes _store/quick; pointing it at data/
    is refused by name, so `HNNBOOK_PROFILE=quick ... --prune` cannot touch the committed files."""
    from hnnbook import cli

    monkeypatch.delenv("HNNBOOK_STORE", raising=False)
    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    assert store.root() == store.REPO / "_store" / "quick"
    for value in ("data", str(store.COMMITTED), str(store.COMMITTED) + "/"):
        monkeypatch.setenv("HNNBOOK_STORE", value)
        with pytest.raises(ValueError, match="HNNBOOK_STORE.*committed store"):
            store.root()
    assert cli.main(["verify"]) == 2
    monkeypatch.setenv("HNNBOOK_PROFILE", "full")
    monkeypatch.delenv("HNNBOOK_STORE")
    assert store.root() == store.COMMITTED


def test_a_relative_store_is_taken_from_the_repository_root(monkeypatch, tmp_path):
    """Defect 11: a kernel runs in chapters/, the shell elsewhere; both mean the same folder."""
    monkeypatch.setenv("HNNBOOK_STORE", "_store/mine")
    monkeypatch.chdir(store.REPO / "chapters")
    here = store.root()
    monkeypatch.chdir(tmp_path)
    assert store.root() == here == store.REPO / "_store" / "mine"


def test_leftover_temp_files_are_found_unless_their_writer_holds_the_lock(tmp_path):
    """Defect 9: a temp file whose artifact nobody is writing is a leftover; one being written is not."""
    target = tmp_path / "models" / "pendulum" / "hnn-seed42-n70-0123456789ab.pt"
    target.parent.mkdir(parents=True)
    tmp = target.with_name(f".{target.name}.zz9_ab12.tmp")
    tmp.write_bytes(b"half")
    assert store.leftovers(tmp_path) == [tmp]
    code = textwrap.dedent(f"""
        import sys, time, hnnbook.store as s
        with s.locked({str(target)!r}):
            print("held", flush=True); time.sleep(30)
    """)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "held"
        assert store.leftovers(tmp_path) == []
    finally:
        proc.kill()
        proc.wait()
    assert store.clean_leftovers(tmp_path) == [tmp] and not tmp.exists()


def test_concurrent_runs_train_a_model_once(tmp_path):
    """Defect 10: two processes asking for the same model: one trains, the other waits and loads."""
    code = textwrap.dedent("""
        import os, hnnbook
        from hnnbook import config as C, training
        calls = []
        t = training.train_cached(C.DataConfig(n_trajectories=20, t_end=2.0), C.ModelConfig(kind="hnn"),
                                  C.TrainConfig(epochs=4, batch_size=256), progress=lambda *a: calls.append(1))
        print("trained" if calls else "loaded", t.meta["key"])
    """)
    env = dict(os.environ, HNNBOOK_STORE=str(tmp_path))
    procs = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, env=env)
             for _ in range(2)]
    outs = sorted(p.communicate(timeout=300)[0].split() for p in procs)
    assert [o[0] for o in outs] == ["loaded", "trained"] and outs[0][1] == outs[1][1]


def test_an_unusable_store_fails_before_any_training_naming_the_path(tmp_path, monkeypatch):
    """Defect 7: a store that is a file, or a full disk, is one error naming the path."""
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    calls = []
    with pytest.raises(store.StoreError, match=str(blocker)):
        training.train_cached(DATA, C.ModelConfig(kind="mlp"), TRAIN, root=blocker, progress=lambda *a: calls.append(1))
    assert not calls, "trained before finding the store unusable"

    def full(fd):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(os, "fsync", full)
    target = tmp_path / "x.bin"
    with pytest.raises(store.StoreError, match=f"{target}.*No space left"):
        store.atomic_write_bytes(target, b"data")
    assert not list(tmp_path.glob(".x.bin.*"))


@pytest.mark.parametrize("damage, reason", [
    (lambda m, side: side.write_text(side.read_text()[:40]), "not readable JSON"),
    (lambda m, side: side.write_text(""), "not readable JSON"),
    (lambda m, side: side.write_text("[1, 2]"), "not a JSON object"),
    (lambda m, side: side.write_text(json.dumps({k: v for k, v in m.items() if k != "config"})), "lacks 'config'"),
    (lambda m, side: side.write_text(json.dumps({k: v for k, v in m.items() if k != "history"})), "lacks 'history'"),
    (lambda m, side: side.write_text(json.dumps(dict(m, kind="hnn"))), "kind='hnn' contradicts"),
    (lambda m, side: side.write_text(json.dumps(dict(m, dim=3))), "dim=3 contradicts"),
    (lambda m, side: side.write_text(json.dumps(dict(m, config=dict(m["config"], model=dict(
        m["config"]["model"], hidden=[32, 32, 32]))))), "key is not the key of its own config"),
    (lambda m, side: side.write_text(json.dumps(dict(m, history=dict(m["history"], val=[1e-12] * 2)))),
     "best_epoch/best_val"),
])
def test_a_damaged_sidecar_is_reported_by_file_and_reason(store_dir, damage, reason):
    """Defects 4-6: truncated, empty, non-object or edited sidecars fail the load with the file and
    the reason; verify reports them; a chapter's train_cached warns so before it retrains."""
    t = training.train_cached(DATA, C.ModelConfig(kind="mlp"), TRAIN, progress=False)
    path = store_dir / "models" / "pendulum" / t.meta["weights"]
    side = store.sidecar_path(path)
    damage(json.loads(side.read_text()), side)
    named = re.escape(str(path.with_suffix(""))) + r"\.(pt|json): .*" + re.escape(reason)
    with pytest.raises(store.StoreError, match=named):
        training.load(path)
    if "JSON" in reason:  # an unreadable sidecar is a miss: retrained, with a warning naming it
        with pytest.warns(UserWarning, match=named + ".*retraining"):
            training.train_cached(DATA, C.ModelConfig(kind="mlp"), TRAIN, progress=False)


def test_load_checks_the_checksum(store_dir):
    """Defect 5: training.load no longer serves weights whose checksum differs from the sidecar."""
    t = training.train_cached(DATA, C.ModelConfig(kind="mlp"), TRAIN, progress=False)
    path = store_dir / "models" / "pendulum" / t.meta["weights"]
    state = torch.load(path, weights_only=True)
    state["net.0.bias"] += 1.0
    torch.save(state, path)
    with pytest.raises(store.StoreError, match=f"{path}: checksum differs"):
        training.load(path)


def test_evaluations_run_on_one_thread(tmp_path):
    """Defect 13: an evaluated result is computed on one torch and one BLAS thread, like training,
    so a hit equals a fresh computation whatever the machine's core count."""
    from threadpoolctl import threadpool_info

    from hnnbook import experiments

    seen = []

    def compute():
        seen.append((torch.get_num_threads(), {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}))
        return {"x": torch.ones(3).numpy()}

    torch.set_num_threads(2)
    experiments._cached("pendulum", "{}", [], compute, tmp_path)
    assert seen == [(1, {1})]
