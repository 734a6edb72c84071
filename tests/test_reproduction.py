"""The committed artifacts come from the code, on this machine: retrain and compare under the
promise that applies here (identical bits, or round-off agreement), and the fingerprint of every
CPU-dependent path identical under emulated CPU paths."""

import concurrent.futures as cf
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from hnnbook import host, reproduction


def test_prediction_band_covers_a_new_seed_and_not_a_far_value():
    """The band is the log-scale t prediction interval: symmetric in log10 around the geometric
    mean, wider than the seeds' range, and excluding a value 10x above them."""
    seeds = [3.1e-7, 2.4e-7, 5.0e-7, 3.9e-7, 4.4e-7]
    lo, hi = reproduction.prediction_band(seeds)
    g = 10 ** np.mean(np.log10(seeds))
    assert lo < min(seeds) and hi > max(seeds)
    assert np.isclose(np.log10(g) - np.log10(lo), np.log10(hi) - np.log10(g))
    assert not lo <= 10 * max(seeds) <= hi
    assert reproduction.prediction_band(seeds, 0.5)[1] < hi


def _fingerprint(env_update: dict) -> dict:
    code = "import json, hnnbook; from hnnbook import reproduction; print(json.dumps(reproduction.fingerprint()))"
    env = dict(os.environ, **env_update)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


#: CPU paths a vendor library can be told to take on one machine. MKL's instruction sets and a
#: user's MKL_CBWR must change nothing (hnnbook pins MKL's branch); Numba's target and torch's
#: ATen capability must change nothing either. NumPy without its AVX-512 loops is outside the bit
#: promise on a machine that has them (its exp differs): the fingerprint then must say so through
#: the platform and still agree to round-off. OPENBLAS_CORETYPE is not varied: some machines need
#: the value they set (tools/host_dependence.py varies it where it is unset).
EMULATED = {
    "MKL SSE4.2": {"MKL_ENABLE_INSTRUCTIONS": "SSE4_2"},
    "MKL AVX2": {"MKL_ENABLE_INSTRUCTIONS": "AVX2"},
    "MKL AVX-512": {"MKL_ENABLE_INSTRUCTIONS": "AVX512"},
    "user MKL_CBWR=AVX2": {"MKL_CBWR": "AVX2"},
    "Numba generic target": {"NUMBA_CPU_NAME": "generic"},
    "ATen AVX2": {"ATEN_CPU_CAPABILITY": "avx2"},
    "NumPy without AVX-512": {"NPY_DISABLE_CPU_FEATURES": "X86_V4,AVX512_ICL,AVX512_SPR"},
}


@pytest.mark.slow
def test_fingerprint_identical_under_emulated_cpu_paths():
    """Data, two epochs of training, a rollout with its energy and the exact solution have the same
    bits under every emulated CPU path that the platform description calls equivalent, and agree to
    round-off (losses to 1e-12) under the others, which the description must tell apart."""
    with cf.ThreadPoolExecutor(2) as pool:
        base, *variants = pool.map(_fingerprint, [{}] + list(EMULATED.values()))
    assert base["platform"]["mkl_branch"] in ("COMPATIBLE", None)
    digests = [k for k in base if k not in ("histories", "platform")]
    outside = []
    for name, fp in zip(EMULATED, variants, strict=False):
        promised, why = host.bit_promise(base["platform"], fp["platform"])
        if promised:
            for k in digests:
                assert fp[k] == base[k], f"{name}: {k} differs although the platform is equivalent"
        else:
            outside.append(f"{name} ({'; '.join(why)})")
            for kind, hist in base["histories"].items():
                a, b = np.array(hist), np.array(fp["histories"][kind])
                assert np.allclose(a, b, rtol=reproduction.ROUNDOFF_RTOL, atol=0), f"{name}: {kind} losses"
    # the equivalent paths are the rule; a machine without AVX-512 sees the NumPy variant as equivalent
    assert len(outside) <= 2, outside


@pytest.mark.slow
def test_committed_seed42_models_reproduce_under_the_promise_that_applies(capsys):
    """Retraining pendulum seed 42 (MLP and HNN, full protocol) gives the committed weights exactly
    where the platform matches the committed one, and round-off agreement with a result inside the
    committed seeds' band elsewhere. The promise checked is printed, never skipped."""
    checks = reproduction.retrain_check()
    with capsys.disabled():
        print("\n" + reproduction.report(checks))
    assert {c.label for c in checks} == {"pendulum/mlp/seed42/n70", "pendulum/hnn/seed42/n70"}
    for c in checks:
        assert c.ok, reproduction.report([c])


def _committed_fake(platform):
    import torch

    from hnnbook import config as C
    from hnnbook import models, training

    model = models.build(C.ModelConfig(kind="mlp", hidden=(4,)), 1, generator=torch.Generator().manual_seed(0))
    history = np.column_stack([np.geomspace(1e-2, 1e-6, 20), np.geomspace(2e-2, 3e-7, 20)])
    return training.TrainedModel(model=model, history=history, best_epoch=20, meta={"platform": platform})


PEERS = dict(peer_best=[3e-7, 2.5e-7, 4e-7, 3.5e-7, 5e-7], peer_test=[1e-6, 8e-7, 1.2e-6, 9e-7, 1.5e-6])


def test_a_revised_kernel_is_promised_round_off_not_bits():
    """A model trained by an earlier revision of its kernel (same platform) is held to round-off,
    and the finding names the revision; the current revision on the same platform is held to bits."""
    here = host.describe()
    c = _committed_fake(here)
    state = {k: v.clone() for k, v in c.model.state_dict().items()}
    c.model.kernel_revisions = None  # a kernel that keeps no older revision runnable (the SympNets', the LNN's)
    c.model.kernel_revision = 2
    c.meta["kernel_revision"] = 2
    assert reproduction.judge("x", c, state, c.history.copy(), 1e-6, here=here, **PEERS).promise == "bits"
    c.meta["kernel_revision"] = 1
    r = reproduction.judge("x", c, state, c.history * (1 + 3e-15), 1e-6, here=here, **PEERS)
    assert r.promise == "round-off" and r.ok and r.why == ("kernel_revision: 1 -> 2",)
    del c.meta["kernel_revision"]  # sidecars written before revisions were recorded: revision 1
    assert reproduction.judge("x", c, state, c.history.copy(), 1e-6, here=here, **PEERS).promise == "round-off"


def test_a_replayable_kernel_revision_keeps_the_bit_promise():
    """The MLP-shaped kinds keep their kernel's older revisions runnable: a model of revision 1
    is retrained at revision 1 and held to bits (same platform); a recorded revision the kernel
    cannot run is held to round-off and named."""
    from hnnbook import models
    from hnnbook.models import npkernels

    here = host.describe()
    c = _committed_fake(here)
    state = {k: v.clone() for k, v in c.model.state_dict().items()}
    latest = npkernels.KERNEL.latest
    assert latest >= 2 and models.kernel_revision(c.model) == latest
    for meta, replay in (({}, 1), ({"kernel_revision": 1}, 1), ({"kernel_revision": latest}, latest),
                         ({"kernel_revision": 99}, None), ({"engine": "torch"}, None)):
        assert models.replayable(meta, c.model) == replay
    c.meta["kernel_revision"] = 1
    assert models.revision_change(c.meta, c.model) is None
    assert reproduction.judge("x", c, state, c.history.copy(), 1e-6, here=here, **PEERS).promise == "bits"
    c.meta["kernel_revision"] = 99
    r = reproduction.judge("x", c, state, c.history * (1 + 3e-15), 1e-6, here=here, **PEERS)
    assert r.promise == "round-off" and r.why == (f"kernel_revision: 99 -> {latest}",)


def test_retraining_runs_at_the_recorded_kernel_revision(small_data, monkeypatch):
    """``_retrain`` trains at the revision it is given (the committed model's): the sidecar says so,
    the workspace's ``tanh`` is that revision's, and the two revisions' weights agree to round-off
    without being the same bits."""
    from hnnbook import config as C
    from hnnbook import training
    from hnnbook.models import npkernels

    seen = []
    real = npkernels.Workspace.__init__
    monkeypatch.setattr(npkernels.Workspace, "__init__", lambda self, *a, **k: real(self, *a, **k) or seen.append(self.tanh))
    cfg, tc = C.ModelConfig(kind="hnn", hidden=(8, 8)), C.TrainConfig(epochs=2, seed=3)
    runs = {}
    for rev in (1, npkernels.KERNEL.latest):
        seen.clear()
        with npkernels.KERNEL.at(rev):
            t = training.train(small_data, cfg, tc)
        assert t.meta["kernel_revision"] == rev and set(seen) == {npkernels.KERNEL.ways[rev]}
        runs[rev] = t.model.state_dict()["net.0.weight"]
    one, now = runs.values()
    assert float((one - now).abs().max()) < 1e-12 and not bool((one == now).all())
    assert npkernels.KERNEL.current() == npkernels.KERNEL.latest


def test_sidecar_records_the_kernel_revision_of_the_numpy_engine(small_data):
    from hnnbook import config as C
    from hnnbook import models, training

    for kind, hidden, rev in (("mlp", (8,), models.npkernels.KERNEL.latest), ("la_sympnet", (2,), models.LASympNet.kernel_revision),
                              ("g_sympnet", (6, 5), models.GSympNet.kernel_revision), ("lnn", (6,), models.LNN.kernel_revision)):
        t = training.train(small_data, C.ModelConfig.of(kind, hidden), C.TrainConfig(epochs=1, seed=1))
        assert t.meta["kernel_revision"] == rev
    t = training.train(small_data, C.ModelConfig(kind="mlp", hidden=(8,)), C.TrainConfig(epochs=1, seed=1, engine="torch"))
    assert "kernel_revision" not in t.meta


def test_judge_gives_each_outcome_of_both_promises():
    """Same platform: equal bits hold, one changed weight breaks. Other platform: round-off-sized
    loss differences and in-band metrics hold; a 1e-9 loss difference or an out-of-band metric breaks."""
    here = host.describe()
    c = _committed_fake(here)
    state = {k: v.clone() for k, v in c.model.state_dict().items()}
    assert reproduction.judge("x", c, state, c.history.copy(), 1e-6, here=here, **PEERS).ok
    bumped = dict(state, **{"net.0.weight": state["net.0.weight"] + 1e-16})
    r = reproduction.judge("x", c, bumped, c.history.copy(), 1e-6, here=here, **PEERS)
    assert r.promise == "bits" and not r.ok and "net.0.weight" in r.findings[0]

    other = _committed_fake(dict(here, openblas=["openblas 0.3.31 (Haswell)"]))
    h = other.history * (1 + 3e-15)
    r = reproduction.judge("x", other, state, h, 1e-6, here=here, **PEERS)
    assert r.promise == "round-off" and r.ok and r.why and r.why[0].startswith("openblas")
    assert not reproduction.judge("x", other, state, other.history * (1 + 1e-9), 1e-6, here=here, **PEERS).ok
    far = other.history.copy()
    far[5:, 1] = 1e-5  # best validation MSE 30x the seeds'
    assert not reproduction.judge("x", other, state, far, 1e-6, here=here, **PEERS).ok
    assert not reproduction.judge("x", other, state, h, 1e-4, here=here, **PEERS).ok


def test_reevaluation_finds_identical_results_and_names_a_changed_array(store_dir, monkeypatch, capsys):
    """``verify --reevaluate``: a stored result evaluated again from its stored models is bit-identical;
    after a change of the evaluation's arithmetic (one ulp on the energy drift) it names the arrays."""
    import re

    from hnnbook import config as C
    from hnnbook.experiments import separable
    from hnnbook.reproduction import identical, not_promised
    from hnnbook.runner import reevaluate

    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    separable.run(C.separable(), progress=False)
    same = r"separable: 3 arrays bit-identical; evaluated again in \d+ s"
    (line,) = reevaluate(["separable"])
    assert re.fullmatch(same, line) and identical(line)
    # in a pool, as reproduce evaluates (issue 34): the same lines, in the order named
    capsys.readouterr()
    lines = reevaluate(["separable", "separable"], jobs=2)
    assert len(lines) == 2 and all(re.fullmatch(same, x) for x in lines)
    bar = capsys.readouterr().err  # the terminal's bar: the experiments done, the last one's name and seconds
    assert re.search(r"re-evaluating: 100%.*2/2 .*separable \d+s\]", bar), bar[-300:]
    import hnnbook.experiments.skeleton as sk
    real = sk.fit_mse
    monkeypatch.setattr(sk, "fit_mse", lambda *a: [v * (1 + 2 ** -50) for v in real(*a)])
    monkeypatch.setattr(separable, "fit_mse", sk.fit_mse)
    (line,) = reevaluate(["separable"])
    assert re.fullmatch(r"separable: 1 of 3 arrays differ \(test_mse\); evaluated again in \d+ s", line)
    assert not identical(line) and not not_promised(line)
    # the stored result computed on a platform that does not promise this one its bits: the same
    # difference is reported with its size and the field that explains it, not as a failure
    from hnnbook import host, reproduction
    monkeypatch.setattr(host, "bit_promise", lambda there, here: (False, ["numpy_simd: ['AVX512_SKX'] -> []"]))
    (line,) = reevaluate(["separable"])
    assert re.fullmatch(r"separable: 1 of 3 arrays differ \(test_mse\), at most (\S+) relative \(test_mse\); "
                        r"bits not promised on this platform: numpy_simd: \['AVX512_SKX'\] -> \[\]; "
                        r"evaluated again in \d+ s", line)
    assert 1e-16 < float(re.search(r"at most (\S+) relative", line)[1]) < 1e-15  # the ulp, measured
    assert not_promised(line) and not identical(line)
    assert reproduction._largest_difference({"a": np.ones(2)}, {"a": np.array([1.0, np.nan])}, ["a"]) == (np.inf, "a")


@pytest.mark.slow  # 30 s: six evaluations of the quick profile's data draws
def test_reevaluation_of_the_fresh_sets_by_their_first_seeds_compares_those_alone(store_dir, monkeypatch):
    """``verify --reevaluate --fresh-seeds 1`` (issue 34): the fresh sets are scored by the first
    seed's models alone (fewer rollouts), their arrays compared on that seed and every other array
    whole, and the line says so; a change of the first seed's fresh-set scores is found, one of the
    second seed's is found by the whole check alone (what the flag leaves out); nothing scored so
    is written into the store."""
    import dataclasses
    import re

    from hnnbook import config as C
    from hnnbook.experiments import data_draws
    from hnnbook.experiments import skeleton as sk
    from hnnbook.reproduction import identical
    from hnnbook.runner import reevaluate

    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")  # 2 draws x 2 kinds x 2 seeds, 3 test and 50 fresh orbits
    data_draws.run(progress=False)
    calls = []
    scored = sk.HeldOut._scored  # once per model's rollout, stacked with its seeds' or alone
    monkeypatch.setattr(sk.HeldOut, "_scored", lambda self, traj, *a: calls.append(traj.shape[1]) or scored(self, traj, *a))
    (line,) = reevaluate(["data_draws"], fresh_seeds=1)
    assert re.fullmatch(r"data_draws: 15 arrays bit-identical; evaluated again in \d+ s; its fresh sets scored by "
                        r"the first 1 of 2 seeds alone \(--fresh-seeds 1\)", line) and identical(line)
    assert sorted(calls) == [3] * 8 + [50] * 4  # every test-orbit rollout, half the fresh ones
    calls.clear()
    (line,) = reevaluate(["data_draws"])
    assert identical(line) and "fresh-seeds" not in line and sorted(calls) == [3] * 8 + [50] * 8
    real = sk.HeldOut.score_fresh
    for seed in (0, 1):
        def bumped(self, models, *a, seed=seed):
            stacked, scored = real(self, models, *a)
            drift = stacked["drift"].copy()
            drift[seed] *= 1 + 2 ** -50
            return {**stacked, "drift": drift}, scored
        monkeypatch.setattr(sk.HeldOut, "score_fresh", bumped)
        (one,) = reevaluate(["data_draws"], fresh_seeds=1)
        if seed == 0:
            assert re.match(r"data_draws: 1 of 15 arrays differ \(fresh_drift\)", one), one
        else:  # beyond the first seed: the whole check alone finds it
            (whole,) = reevaluate(["data_draws"])
            assert identical(one) and re.match(r"data_draws: 1 of 15 arrays differ \(fresh_drift\)", whole), whole
    monkeypatch.setattr(sk.HeldOut, "score_fresh", real)
    other = dataclasses.replace(C.data_draws(), fresh_seed=7)  # not in the store: it would be computed and written
    from hnnbook import store
    for root in (None, store.root()):  # the store, by default or named
        with sk.fresh_seeds(1), pytest.raises(RuntimeError, match="data_draws: not written into the store"):
            data_draws.run(other, root=root, progress=False)
    with pytest.raises(ValueError, match=r"fresh_seeds=0 is invalid: allowed an integer >= 1"):
        sk.fresh_seeds(0).__enter__()


def test_reevaluation_runs_at_the_inference_revision_that_computed_the_result(store_dir, monkeypatch):
    """A result's sidecar records the inference field's revision it was computed at; ``verify
    --reevaluate`` evaluates it again at that revision (1 for a sidecar without one) and says so,
    so an older result keeps its bit check, where this platform is promised its bits (at the
    current revision where it is not); a revision that does not exist is a bad artifact."""
    import json
    import re

    from hnnbook import config as C
    from hnnbook import store
    from hnnbook.experiments import separable
    from hnnbook.experiments import skeleton as sk
    from hnnbook.models import inference
    from hnnbook.reproduction import identical
    from hnnbook.runner import reevaluate

    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    separable.run(C.separable(), progress=False)
    from hnnbook.experiments import registry

    path, _ = registry.get("separable").location(C.separable())
    side = store.sidecar_path(path)
    meta = json.loads(side.read_text())
    assert meta["inference_revision"] == inference.REVISION
    seen = []
    real = sk.fit_mse
    monkeypatch.setattr(separable, "fit_mse", lambda *a: seen.append(inference.current_revision()) or real(*a))
    (line,) = reevaluate(["separable"])
    assert identical(line) and "inference revision" not in line and set(seen) == {inference.REVISION}
    del meta["inference_revision"]  # as written before the revision was recorded
    side.write_text(json.dumps(meta))
    seen.clear()
    (line,) = reevaluate(["separable"])
    assert re.fullmatch(r"separable: 3 arrays bit-identical; evaluated again in \d+ s at inference revision 1, "
                        r"which computed it", line) and identical(line)
    assert set(seen) == {1} and inference.current_revision() == inference.REVISION
    # computed on a platform that does not promise this one its bits but may agree with it (an
    # Intel Xeon's result on an AMD EPYC, both with AVX-512): replayed at its revision, so that
    # bits which do agree are seen
    from hnnbook import host
    monkeypatch.setattr(host, "bit_promise", lambda there, here: (False, ["numpy_simd: ['AVX512_SPR'] -> []"]))
    monkeypatch.setattr(host, "may_agree", lambda there, here: True)
    seen.clear()
    (line,) = reevaluate(["separable"])
    assert set(seen) == {1} and identical(line) and line.endswith("at inference revision 1, which computed it"), line
    # where they cannot agree, the comparison can only be at round-off, so it is made at the
    # current revision (a third of revision 1's cost without AVX-512), and the line says which
    # revision computed the result
    monkeypatch.setattr(host, "bit_promise", lambda there, here: (False, ["numpy_simd: ['AVX512_SKX'] -> []"]))
    monkeypatch.setattr(host, "may_agree", lambda there, here: False)
    seen.clear()
    (line,) = reevaluate(["separable"])
    assert set(seen) == {inference.REVISION}, seen
    assert re.search(rf"evaluated again in \d+ s at inference revision {inference.REVISION}; revision 1 computed it, "
                     r"on a platform that does not promise this one its bits$", line), line
    side.write_text(json.dumps({**meta, "inference_revision": 7}))
    with pytest.raises(store.StoreError, match=r"inference_revision=7 is invalid: allowed one of \[1, 2, 3, 4\]"):
        sk.check_result(path, json.loads(side.read_text()))
