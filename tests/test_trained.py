"""hnnbook.experiments.trained: training behind the store: keys, sidecars, cache hits equal fresh runs."""

import json
import os
import re
import subprocess
import sys
import textwrap

import pytest
import torch

from hnnbook import config as C
from hnnbook import store, training
from hnnbook.data import generate
from hnnbook.experiments import trained

DATA = C.DataConfig(n_trajectories=20, t_end=2.0)
TRAIN = C.TrainConfig(epochs=2, batch_size=256)


def test_cache_hit_identical_to_fresh_run(store_dir):
    """A store hit returns weights and history bit-identical to a fresh training."""
    first = trained.train_cached(DATA, C.ModelConfig(kind="hnn"), TRAIN)
    hit = trained.train_cached(DATA, C.ModelConfig(kind="hnn"), TRAIN)
    fresh = training.train(generate(DATA), C.ModelConfig(kind="hnn"), TRAIN)
    for a, b, c in zip(first.model.parameters(), hit.model.parameters(), fresh.model.parameters(), strict=False):
        assert torch.equal(a, b) and torch.equal(b, c)
    assert (hit.history == fresh.history).all()
    assert len(list((store_dir / "models" / "pendulum").glob("*.pt"))) == 1


def test_key_changes_with_config_and_not_with_other_systems_fields():
    """The key changes with any field that changes the answer and ignores fields of other systems."""
    base = trained.model_key(DATA, C.ModelConfig(kind="mlp"), TRAIN)
    assert base != trained.model_key(DATA, C.ModelConfig(kind="mlp"), C.TrainConfig(epochs=3, batch_size=256))
    assert base != trained.model_key(C.DataConfig(n_trajectories=21, t_end=2.0), C.ModelConfig(kind="mlp"), TRAIN)
    assert base != trained.model_key(DATA, C.ModelConfig(kind="hnn"), TRAIN)
    # a system's own initial-condition settings change its key; the defaults given by name are the defaults
    kep = C.DataConfig(system="kepler", n_trajectories=20, t_end=2.0)
    kep_key = trained.model_key(kep, C.ModelConfig(kind="mlp"), TRAIN)
    assert kep_key == trained.model_key(C.DataConfig(system="kepler", n_trajectories=20, t_end=2.0, ic={"r_min": 0.9}),
                                        C.ModelConfig(kind="mlp"), TRAIN)
    assert kep_key != trained.model_key(C.DataConfig(system="kepler", n_trajectories=20, t_end=2.0, ic={"r_min": 0.8}),
                                        C.ModelConfig(kind="mlp"), TRAIN)
    assert base != trained.model_key(C.DataConfig(n_trajectories=20, t_end=2.0, ic={"box": 0.9}),
                                      C.ModelConfig(kind="mlp"), TRAIN)


@pytest.mark.parametrize("system, text", [
    ("pendulum", '"ic_box":1.0,"max_energy":2.0'),
    ("kepler", '"r_max":1.4,"r_min":0.9,"seed":0,"speed_perturbation":0.25'),
    ("henon_heiles", '"dt":0.01,"e_max":0.16,"e_min":0.05'),
    ("double_pendulum", '"dp_e_max":-2.0,"dp_e_min":-2.5'),
])
def test_the_stored_form_keeps_the_flat_settings_names_the_keys_were_made_with(system, text):
    """The initial-condition settings left the flat DataConfig for one value per system; its stored
    form (what a key hashes) is the flat one it was, so no committed key moved, and it reads back."""
    data = C.DataConfig(system=system)
    assert text in C.to_json(data) and '"ic"' not in C.to_json(data)
    assert C.from_dict(C.to_dict(data)) == data
    foreign = "ic_box" if system == "kepler" else "r_min"  # another system's setting
    with pytest.raises(ValueError, match=rf"DataConfig: unknown field\(s\) \['{foreign}'\]"):
        C.from_dict(C.to_dict(data) | {foreign: 0.5})


def test_key_follows_the_numerics_version_not_the_source_text(monkeypatch):
    """Keys hash (what, schema, numerics version, config) only: the same for the same config
    whatever the source says, and different once NUMERICS is bumped (tests/test_numerics.py guards
    when it must be)."""
    base = trained.model_key(DATA, C.ModelConfig(kind="mlp"), TRAIN)
    cfg = {"data": C.to_dict(DATA), "model": C.to_dict(C.ModelConfig(kind="mlp")), "train": C.to_dict(TRAIN)}
    import hashlib
    import json
    h = hashlib.sha256()
    for part in ("trained-model", str(store.SCHEMA), str(store.NUMERICS), json.dumps(cfg, sort_keys=True)):
        h.update(part.encode() + b"\0")
    assert base == h.hexdigest()
    monkeypatch.setattr(store, "NUMERICS", store.NUMERICS + 1)
    assert trained.model_key(DATA, C.ModelConfig(kind="mlp"), TRAIN) != base


def test_sidecar_is_self_describing(store_dir):
    """The JSON sidecar names system, kind, widths, activation, seed, weights file and config."""
    t = trained.train_cached(DATA, C.ModelConfig(kind="mlp"), TRAIN)
    meta = t.meta
    assert meta["widths"] == {"net": [2, 64, 64, 64, 2]} and meta["kind"] == "mlp" and meta["activation"] == "tanh"
    assert meta["seed"] == 42 and meta["n_train_trajectories"] == 14 and meta["weights"].endswith(".pt")
    assert meta["config"]["train"]["epochs"] == 2
    sd = torch.load(store_dir / "models" / "pendulum" / meta["weights"], weights_only=True)
    assert list(sd) == [f"net.{i}.{w}" for i in (0, 2, 4, 6) for w in ("weight", "bias")]


def test_corrupted_payload_is_a_miss(store_dir):
    """A payload whose checksum no longer matches its sidecar is not served."""
    t = trained.train_cached(DATA, C.ModelConfig(kind="mlp"), TRAIN)
    path = store_dir / "models" / "pendulum" / t.meta["weights"]
    path.write_bytes(path.read_bytes()[:-10])
    assert store.lookup(path, t.meta["key"]) is None


def test_concurrent_runs_train_a_model_once(tmp_path):
    """Defect 10: two processes asking for the same model: one trains, the other waits and loads."""
    code = textwrap.dedent("""
        import os, hnnbook
        from hnnbook import config as C
        from hnnbook.experiments import trained
        calls = []
        t = trained.train_cached(C.DataConfig(n_trajectories=20, t_end=2.0), C.ModelConfig(kind="hnn"),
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
        trained.train_cached(DATA, C.ModelConfig(kind="mlp"), TRAIN, root=blocker, progress=lambda *a: calls.append(1))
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
    # issue 33, item 7: every field validated, the platform (which decides the retrain promise) too
    (lambda m, side: side.write_text(json.dumps(dict(m, platform={}))), "platform lacks 'machine'"),
    (lambda m, side: side.write_text(json.dumps(dict(m, platform=dict(m["platform"], versions=[1])))),
     "platform versions are not strings"),
    (lambda m, side: side.write_text(json.dumps(dict(m, platform="AMD"))), "'platform' is a str, not a dict"),
    (lambda m, side: side.write_text(json.dumps(dict(m, device="tpu"))), "device='tpu' contradicts"),
    (lambda m, side: side.write_text(json.dumps(dict(m, engine="torch"))), "engine='torch' contradicts"),
    (lambda m, side: side.write_text(json.dumps(dict(m, torch=2.13))), "'torch' is a float, not a str"),
    (lambda m, side: side.write_text(json.dumps({k: v for k, v in m.items() if k != "numpy"})), "lacks 'numpy'"),
    (lambda m, side: side.write_text(json.dumps(dict(m, n_train_pairs=0))), "n_train_pairs is not >= 1"),
    (lambda m, side: side.write_text(json.dumps(dict(m, n_train_trajectories=7))), "n_train_trajectories=7"),
    (lambda m, side: side.write_text(json.dumps(dict(m, kernel_revision={}))), "'kernel_revision' is a dict"),
    (lambda m, side: side.write_text(json.dumps(dict(m, kernel_revision=0))), "kernel_revision=0 is invalid"),
    (lambda m, side: side.write_text(json.dumps(dict(m, worker={"address": 1}))), "sidecar worker is not"),
    (lambda m, side: side.write_text(json.dumps(dict(m, history=dict(m["history"], val=["a", "b"])))),
     "a loss that is not a number"),
])
def test_a_damaged_sidecar_is_reported_by_file_and_reason(store_dir, damage, reason):
    """Defects 4-6 (and issue 33, items 3 and 7): truncated, empty, non-object or edited sidecars
    fail the load with the file and the reason; the store counts the artifact as not stored; a
    chapter's train_cached warns so, moves the bad pair aside and retrains the same bits."""
    t = trained.train_cached(DATA, C.ModelConfig(kind="mlp"), TRAIN, progress=False)
    path = store_dir / "models" / "pendulum" / t.meta["weights"]
    side = store.sidecar_path(path)
    damage(json.loads(side.read_text()), side)
    named = re.escape(str(path.with_suffix(""))) + r"\.(pt|json): .*" + re.escape(reason)
    with pytest.raises(store.StoreError, match=named):
        trained.load(path)
    job = trained.Job(DATA, C.ModelConfig(kind="mlp"), TRAIN)
    assert not job.done()
    with pytest.warns(UserWarning, match=named + ".*retraining"):
        again = trained.train_cached(DATA, C.ModelConfig(kind="mlp"), TRAIN, progress=False)
    assert job.done() and all(torch.equal(a, b) for a, b in zip(t.model.parameters(), again.model.parameters(),
                                                                 strict=True))
    kept = sorted((store_dir / store.SET_ASIDE).rglob("*"))
    assert {p.name for p in kept if p.is_file()} >= {side.name, path.name + ".why"}


def test_load_checks_the_checksum(store_dir):
    """Defect 5: training.load no longer serves weights whose checksum differs from the sidecar."""
    t = trained.train_cached(DATA, C.ModelConfig(kind="mlp"), TRAIN, progress=False)
    path = store_dir / "models" / "pendulum" / t.meta["weights"]
    state = torch.load(path, weights_only=True)
    state["net.0.bias"] += 1.0
    torch.save(state, path)
    with pytest.raises(store.StoreError, match=f"{path}: checksum differs"):
        trained.load(path)


def test_older_kernels_names_each_kind_trained_by_an_earlier_revision(tmp_path):
    """A NumPy-engine sidecar without a revision (written before revisions were recorded) is
    revision 1: a note for the SympNets (each now past 1), one per (kind, revision), none for the
    MLP (its kernel still runs revision 1), a torch-engine model or a SympNet of its current revision."""
    import json

    from hnnbook import models
    from hnnbook.experiments import trained

    g_now, la_now = models.GSympNet.kernel_revision, models.LASympNet.kernel_revision
    assert g_now > 2 and la_now > 2 and models.replayable({}, models.MLP) == 1  # the MLP's revision 1 still runs
    folder = tmp_path / "models" / "pendulum"
    folder.mkdir(parents=True)
    for i, meta in enumerate([{"kind": "g_sympnet"}, {"kind": "g_sympnet"}, {"kind": "g_sympnet", "kernel_revision": g_now},
                              {"kind": "mlp"}, {"kind": "la_sympnet", "engine": "torch"}, {"kind": "la_sympnet"},
                              {"kind": "la_sympnet", "kernel_revision": 2}, {"kind": "la_sympnet", "kernel_revision": 2},
                              {"kind": "la_sympnet", "kernel_revision": la_now}]):
        (folder / f"m{i}.json").write_text(json.dumps(meta))
    lines = trained.older_kernels(sorted(folder.glob("*.json")))
    assert len(lines) == 3
    assert f"2 g_sympnet model(s) trained by kernel revision 1 (now {g_now})" in lines[0]
    assert f"1 la_sympnet model(s) trained by kernel revision 1 (now {la_now})" in lines[1]
    assert f"2 la_sympnet model(s) trained by kernel revision 2 (now {la_now})" in lines[2]


def test_widths_have_one_type_and_older_sidecars_forms_read_as_it():
    """``widths()`` is ``dict[str, list[int]]`` for every kind; the two forms sidecars were written in
    before (a list, a SympNet's ``{"dim", "hidden"}``) read as today's, and nothing else is rewritten."""
    from hnnbook import models

    for m in (C.ModelConfig(kind="mlp"), C.ModelConfig(kind="separable_hnn", hidden=(4,)),
              C.ModelConfig(kind="g_sympnet", module_widths=(3, 3)), C.ModelConfig(kind="la_sympnet")):
        w = models.build(m, 1, dt=0.01).widths()
        assert isinstance(w, dict) and all(isinstance(v, list) and all(isinstance(n, int) for n in v)
                                           for v in w.values()), (m.kind, w)
    assert trained.recorded_widths([2, 64, 2], "mlp") == {"net": [2, 64, 2]}
    assert trained.recorded_widths({"dim": 1, "hidden": [3, 3]}, "g_sympnet") == {"module_widths": [3, 3]}
    assert trained.recorded_widths({"dim": 1, "hidden": [4]}, "la_sympnet") == {"sublayer_counts": [4]}
    assert trained.recorded_widths({"kinetic": [1, 4, 1]}, "separable_hnn") == {"kinetic": [1, 4, 1]}
