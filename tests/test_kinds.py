"""A model kind is its class and one registered record: a toy kind registered in a test is valid in
a config, builds, is named and drawn, trains through the store and reaches an experiment, with no
list edited anywhere."""

from __future__ import annotations

import numpy as np
import pytest

from hnnbook import config as C
from hnnbook import kinds, models, names
from hnnbook.experiments import declare, registry
from hnnbook.experiments.declare import Experiment
from hnnbook.models.mlp import MLP


class ToyMLP(MLP):
    """An MLP under another name: a new kind with nothing new but its registration."""

    kind = "toy_mlp"


TOY = kinds.Kind("toy_mlp", "toy MLP", "toy MLP (Model A')", "#117733", (0, (2, 2)), "h", f"{__name__}:ToyMLP",
                 "hidden", lambda h, d: f"{2 * d}→{'→'.join(map(str, h))}→{2 * d}", numpy_field=True)


@pytest.fixture
def toy():
    kinds.register(TOY)
    yield TOY
    del kinds.KINDS["toy_mlp"]


def test_a_registered_kind_is_valid_named_drawn_and_built(toy):
    cfg = C.ModelConfig(kind="toy_mlp", hidden=(8, 8))
    assert "toy_mlp" in C.MODEL_KINDS and names.MODEL["toy_mlp"] == "toy MLP"
    assert names.STYLE["toy_mlp"].line() == {"color": "#117733", "ls": (0, (2, 2)), "label": "toy MLP (Model A')"}
    assert names.ROLLOUT["toy_mlp"] == "RK4" and "toy_mlp" in list(names.STYLE)
    model = models.build(cfg, 1)
    assert type(model) is ToyMLP and models.count_parameters(model) == 2 * 8 + 8 + 8 * 8 + 8 + 8 * 2 + 2
    assert isinstance(models.fast(model), models.FastField)


def test_a_registered_kind_trains_through_the_store_and_reaches_an_experiment(toy, tmp_path):
    exp_cfg = C.ExperimentConfig(data=C.DataConfig(n_trajectories=10, t_end=2.0),
                                 models=(C.ModelConfig(kind="toy_mlp", hidden=(8,)),),
                                 train=C.TrainConfig(epochs=2), seeds=(0,), horizons=(1.0,))
    exp = declare.register(Experiment("toy_kind", lambda: exp_cfg,
                                      lambda cfg, trained: {"best_val": np.array([t.best_val for t in trained.values()])}))
    try:
        assert [a[1] for a in registry.expected_artifacts(["toy_kind"], root=tmp_path)] == \
            ["pendulum/toy_mlp/seed0/n7", "toy_kind results"]
        res = exp.run(root=tmp_path, progress=False)
        assert np.isfinite(res["best_val"]).all() and any((tmp_path / "models" / "pendulum").glob("toy_mlp-*.pt"))
    finally:
        del declare.REGISTERED["toy_kind"]


def test_an_unregistered_kind_is_refused_naming_the_registered_ones():
    with pytest.raises(ValueError, match=r"ModelConfig.kind='toy_mlp' is invalid.*'mlp', 'hnn'"):
        C.ModelConfig(kind="toy_mlp")
    with pytest.raises(ValueError, match="Kind.sizes='widths' is invalid"):
        kinds.Kind("x", "x", "x", "k", "-", "o", "m:C", "widths", lambda h, d: "")
    with pytest.raises(ValueError, match="Kind.name='mlp' is invalid: already registered"):
        kinds.register(kinds.Kind("mlp", "x", "x", "k", "-", "o", "m:C", "hidden", lambda h, d: ""))
