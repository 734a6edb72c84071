"""hnnbook.store: keys, atomic writes, safe loads, cache hits equal fresh runs."""

import os
import pickle
import signal
import subprocess
import sys
import textwrap

import pytest
import torch

from hnnbook import config as C
from hnnbook import store, upkeep

DATA = C.DataConfig(n_trajectories=20, t_end=2.0)
TRAIN = C.TrainConfig(epochs=2, batch_size=256)


def test_weights_load_refuses_pickled_code(tmp_path):
    """Loading goes through weights_only: a pickle that would run code is refused."""
    class Evil:
        def __reduce__(self):
            return (os.system, ("echo pwned",))
    path = tmp_path / "evil.pt"
    torch.save({"x": Evil()}, path)
    with pytest.raises(pickle.UnpicklingError, match="Weights only load failed"):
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
    assert upkeep.orphans(tmp_path) == sorted([stale, tmp])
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
    assert upkeep.leftovers(tmp_path) == [tmp]
    code = textwrap.dedent(f"""
        import sys, time, hnnbook.store as s
        with s.locked({str(target)!r}):
            print("held", flush=True); time.sleep(30)
    """)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "held"
        assert upkeep.leftovers(tmp_path) == []
    finally:
        proc.kill()
        proc.wait()
    assert upkeep.clean_leftovers(tmp_path) == [tmp] and not tmp.exists()




def test_a_miss_of_the_committed_store_is_written_to_the_overlay_except_under_reproduce(tmp_path, monkeypatch):
    """Editing a chapter never writes data/: outside ``writing_committed`` a miss there is made
    and served at the same relative path under the overlay; inside it (``reproduce``), in data/."""
    committed, overlay = tmp_path / "data", tmp_path / "_store" / "full"
    monkeypatch.setattr(store, "COMMITTED", committed)
    monkeypatch.setattr(store, "OVERLAY", overlay)
    monkeypatch.delenv(store.WRITE_COMMITTED, raising=False)
    path = committed / "results" / "x-0123456789ab.npz"
    made = []

    def make(p):
        store.atomic_write_bytes(p, b"payload")
        store.write_json(store.sidecar_path(p), {"key": "k", "sha256": store.sha256_file(p)})
        made.append(p)
        return p

    assert store.fetch(path, "k", lambda p: ("loaded", p), make, again="") == overlay / "results" / path.name
    assert not committed.exists()
    assert store.fetch(path, "k", lambda p: ("loaded", p), make, again="") == ("loaded", overlay / "results" / path.name)
    with store.writing_committed():
        assert os.environ[store.WRITE_COMMITTED] == "1"
        assert store.fetch(path, "k", lambda p: ("loaded", p), make, again="") == path
    assert store.WRITE_COMMITTED not in os.environ
    assert made == [overlay / "results" / path.name, path]
    # a committed hit is served from data/ even when the overlay holds an older one
    assert store.fetch(path, "k", lambda p: ("loaded", p), make, again="") == ("loaded", path)
    assert store.write_target(tmp_path / "elsewhere" / "y.npz") == tmp_path / "elsewhere" / "y.npz"
