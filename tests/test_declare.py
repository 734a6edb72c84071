"""An experiment is one declared value: registering it is all the registry, ``verify`` and
``reproduce`` need, and its compute version keys its result, so a changed compute step is
evaluated again (that experiment alone) and never served stale."""

from __future__ import annotations

import numpy as np
import pytest

from hnnbook import config as C
from hnnbook.experiments import declare, registry
from hnnbook.experiments.declare import Experiment


def _cfg() -> C.ExperimentConfig:
    """A tiny pendulum experiment: 1 seed of the MLP, 2 epochs, 10 trajectories."""
    return C.ExperimentConfig(data=C.DataConfig(n_trajectories=10, t_end=2.0),
                              models=(C.ModelConfig(kind="mlp", hidden=(8,)),),
                              train=C.TrainConfig(epochs=2), seeds=(0,), horizons=(1.0,))


def _fit(cfg, trained):
    return {"best_val": np.array([t.best_val for t in trained.values()])}


def _fit_and_more(cfg, trained):
    return _fit(cfg, trained) | {"n_models": np.array(len(trained))}


def test_a_registered_toy_experiment_reaches_the_registry_and_verify(tmp_path):
    """One Experiment value and one register call: the registry lists it, its artifacts are expected
    (its training and its result), and it runs through the store."""
    toy = declare.register(Experiment("toy", _cfg, _fit, doc="A toy."))
    try:
        assert registry.get("toy") is toy and "toy" in registry.EXPERIMENTS
        arts = registry.expected_artifacts(["toy"], root=tmp_path)
        assert [a[1] for a in arts] == ["pendulum/mlp/seed0/n7", "toy results"]
        res = toy.run(root=tmp_path, progress=False)
        assert all(path.exists() for _, _, path, _ in arts) and res.source == "experiment 'toy' (version 1)"
    finally:
        del declare.REGISTERED["toy"]


def test_a_changed_compute_step_is_evaluated_again_and_no_other_result_moves(tmp_path):
    """An added array under a bumped version is computed, not served from the old result; the old
    version's result and the training are kept; without the bump, reading the new array names the fix."""
    v1 = Experiment("toy", _cfg, _fit)
    other = Experiment("other_toy", _cfg, _fit)
    old = v1.run(root=tmp_path, progress=False)
    other.run(root=tmp_path, progress=False)
    stamps = {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*") if p.is_file()}
    with pytest.raises(KeyError, match="version bumped"):
        Experiment("toy", _cfg, _fit_and_more).run(root=tmp_path, progress=False)["n_models"]
    new = Experiment("toy", _cfg, _fit_and_more, version=2).run(root=tmp_path, progress=False)
    assert int(new["n_models"]) == 1 and np.array_equal(new["best_val"], old["best_val"])
    assert v1.location(root=tmp_path)[0] != Experiment("toy", _cfg, _fit, version=2).location(root=tmp_path)[0]
    after = {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*") if p.is_file() and p in stamps}
    assert after == stamps  # every earlier file (both results, the model) untouched
    new_files = {p.name for p in tmp_path.rglob("[!.]*") if p.is_file()} - {p.name for p in stamps}
    assert sorted(n.rsplit("-", 1)[0] for n in new_files) == ["toy", "toy"]  # the one new result and its sidecar


@pytest.mark.parametrize(("kw", "field"), [(dict(name="Toy"), "name"), (dict(name="1toy"), "name"),
                                           (dict(version=0), "version"), (dict(version=True), "version"),
                                           (dict(compute=3), "compute"), (dict(jobs=None), "jobs"),
                                           (dict(fresh_axis=-1), "fresh_axis"), (dict(fresh_axis=1.0), "fresh_axis")])
def test_a_bad_declaration_is_refused_naming_the_field(kw, field):
    args = dict(name="toy", preset=_cfg, compute=_fit) | kw
    with pytest.raises(ValueError, match=f"Experiment.{field}="):
        Experiment(**args)


def test_a_second_experiment_of_one_name_is_refused():
    with pytest.raises(ValueError, match="Experiment.name='pendulum' is invalid: already registered"):
        declare.register(Experiment("pendulum", _cfg, _fit))


def test_the_summary_is_the_docs_first_sentence_whole():
    """``list`` prints each experiment's first sentence on one line, never cut at a line break."""
    doc = """The data-draw ensemble: the main experiment on several draws, each model
    scored on its draw's test orbits (paper §4.5). More detail here.

    And a paragraph."""
    assert Experiment("toy", _cfg, _fit, doc=doc).summary == ("The data-draw ensemble: the main experiment on several "
                                                             "draws, each model scored on its draw's test orbits "
                                                             "(paper §4.5).")
    assert Experiment("toy", _cfg, _fit).summary == ""
    assert all(e.summary.endswith(".") for e in registry.EXPERIMENTS.values())
