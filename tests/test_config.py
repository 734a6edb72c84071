"""hnnbook.config: every constrained field refuses bad input with a ValueError naming it.

The table below is the list of bad inputs tried; each must raise ``ValueError`` whose message
names the field (and so the allowed values), never a traceback from inside torch.
"""

import dataclasses

import pytest

from hnnbook import config as C
from hnnbook import systems

BAD = [
    # (config class, field, bad value, text the message must contain)
    (C.DataConfig, "system", "triple_pendulum", "DataConfig.system"),
    (C.DataConfig, "n_trajectories", 2, "DataConfig.n_trajectories"),
    (C.DataConfig, "n_trajectories", 10.5, "DataConfig.n_trajectories"),
    (C.DataConfig, "t_end", 0.0, "DataConfig.t_end"),
    (C.DataConfig, "t_end", float("nan"), "DataConfig.t_end"),
    (C.DataConfig, "dt", 0.0, "DataConfig.dt"),
    (C.DataConfig, "dt", -1e-2, "DataConfig.dt"),
    (C.DataConfig, "dt", 20.0, "DataConfig.dt"),
    (systems.PendulumIC, "max_energy", 2.5, "H = 2"),
    (C.DataConfig, "ic", {"r_min": 0.8}, "DataConfig.ic"),
    (C.DataConfig, "ic", systems.KeplerIC(), "a PendulumIC"),
    (C.DataConfig, "split", (0.5, 0.5, 0.5), "DataConfig.split"),
    (C.DataConfig, "split", (0.7, 0.3), "DataConfig.split"),
    (C.DataConfig, "seed", -1, "DataConfig.seed"),
    (C.DataConfig, "system", "pendulum2", "DataConfig.system"),
    (C.ModelConfig, "kind", "cnn", "ModelConfig.kind"),
    (C.ModelConfig, "hidden", (64, 0), "ModelConfig.hidden"),
    (C.ModelConfig, "hidden", [64, 64], "ModelConfig.hidden"),
    (C.ModelConfig, "activation", "relu", "ModelConfig.activation"),
    (C.TrainConfig, "epochs", 0, "TrainConfig.epochs"),
    (C.TrainConfig, "batch_size", 0, "TrainConfig.batch_size"),
    (C.TrainConfig, "lr", -1e-3, "TrainConfig.lr"),
    (C.TrainConfig, "beta1", 1.0, "TrainConfig.beta1"),
    (C.TrainConfig, "beta2", -0.1, "TrainConfig.beta2"),
    (C.TrainConfig, "eps", 0.0, "TrainConfig.eps"),
    (C.TrainConfig, "seed", -5, "TrainConfig.seed"),
    (C.TrainConfig, "seed", True, "TrainConfig.seed"),
    (C.TrainConfig, "n_train_trajectories", 0, "TrainConfig.n_train_trajectories"),
    (C.TrainConfig, "threads", 0, "TrainConfig.threads"),
    (C.TrainConfig, "device", "tpu", "TrainConfig.device"),
    (C.TrainConfig, "engine", "jax", "TrainConfig.engine"),
    (C.TrainConfig, "engine", True, "TrainConfig.engine"),
    (C.ExperimentConfig, "seeds", (), "ExperimentConfig.seeds"),
    (C.ExperimentConfig, "seeds", (42, 42), "ExperimentConfig.seeds"),
    (C.ExperimentConfig, "horizons", (5.0, 2.0), "ExperimentConfig.horizons"),
    (C.ExperimentConfig, "horizons", (2.005,), "ExperimentConfig.horizons"),
    (C.ExperimentConfig, "name", "a b", "ExperimentConfig.name"),
    # issue 13, item 12: the gaps a careful user found
    (C.DataConfig, "split", (0.7, 0.15, float("nan")), "DataConfig.split"),
    (C.DataConfig, "split", (0.7, float("inf"), 0.15), "DataConfig.split"),
    (C.DataConfig, "split", [0.7, 0.15, 0.15], "DataConfig.split"),
    (C.DataConfig, "seed", 2 ** 64, "DataConfig.seed"),
    (C.DataConfig, "dt", 0.03, "DataConfig.dt"),
    (C.TrainConfig, "seed", 2 ** 64, "TrainConfig.seed"),
    (C.ExperimentConfig, "horizons", (2.0, float("nan")), "ExperimentConfig.horizons"),
    (C.ExperimentConfig, "horizons", (2.0, float("inf")), "ExperimentConfig.horizons"),
    (C.ExperimentConfig, "horizons", [2.0, 5.0], "ExperimentConfig.horizons"),
    (C.ExperimentConfig, "seeds", [42, 43], "ExperimentConfig.seeds"),
    (C.ExperimentConfig, "seeds", (2 ** 64,), "ExperimentConfig.seeds"),
    (C.ExperimentConfig, "models", [C.ModelConfig(kind="mlp")], "ExperimentConfig.models"),
    (C.ExperimentConfig, "models", ("mlp",), "ExperimentConfig.models"),
    (C.ExperimentConfig, "data", "pendulum", "ExperimentConfig.data"),
    (C.ExperimentConfig, "train", {"epochs": 3}, "ExperimentConfig.train"),
    (C.SweepConfig, "budgets", [8, 16], "SweepConfig.budgets"),
    (C.SweepConfig, "experiment", "pendulum", "SweepConfig.experiment"),
    (C.GridConfig, "main", None, "GridConfig.main"),
]

KEPLER_BAD = [
    ("r_min", 0.0, "KeplerIC.r_min"), ("r_min", -1.0, "KeplerIC.r_min"),
    ("r_max", 0.5, "KeplerIC.r_max"), ("speed_perturbation", 0.5, "KeplerIC.speed_perturbation"),
    ("speed_perturbation", -0.1, "KeplerIC.speed_perturbation"),
    ("r_max", float("inf"), "KeplerIC.r_max"), ("r_min", float("inf"), "KeplerIC.r_min"),
    ("r_min", float("nan"), "KeplerIC.r_min"),
]


def _kwargs(cls):
    return {"kind": "mlp"} if cls is C.ModelConfig else {}


@pytest.mark.parametrize("cls, name, value, text", BAD, ids=lambda v: str(v) if not isinstance(v, type) else v.__name__)
def test_bad_field_raises_value_error_naming_it(cls, name, value, text):
    """Each bad value raises ValueError naming the field, the value and what is allowed."""
    with pytest.raises(ValueError, match="allowed") as err:
        cls(**{**_kwargs(cls), name: value})
    assert text in str(err.value) and repr(value) in str(err.value)


@pytest.mark.parametrize("name, value, text", KEPLER_BAD)
def test_bad_kepler_setting(name, value, text):
    """Kepler radii and perturbations that are singular or unbound are refused."""
    with pytest.raises(ValueError, match="allowed") as err:
        C.DataConfig(system="kepler", ic={name: value})
    assert text in str(err.value)


def test_budget_beyond_training_split_refused():
    """A training budget larger than the training split names the field and the limit."""
    with pytest.raises(ValueError, match="at most the 70"):
        C.ExperimentConfig(train=C.TrainConfig(n_train_trajectories=71))
    with pytest.raises(ValueError, match="SweepConfig.budgets"):
        C.SweepConfig(budgets=(8, 100))


def test_configs_are_frozen_values():
    """Configs are immutable and compare by value; replace() validates again."""
    cfg = C.pendulum()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.seeds = (1,)
    assert C.pendulum() == cfg
    with pytest.raises(ValueError, match="TrainConfig.epochs"):
        dataclasses.replace(cfg.train, epochs=-1)


def test_full_profile_is_the_paper_protocol(monkeypatch):
    """The default profile is the paper's: 100 trajectories, 300 epochs, batch 512, seeds 42-46."""
    monkeypatch.delenv("HNNBOOK_PROFILE", raising=False)
    cfg = C.pendulum()
    assert (cfg.data.n_trajectories, cfg.train.epochs, cfg.train.batch_size, cfg.seeds) == (100, 300, 512,
                                                                                          (42, 43, 44, 45, 46))
    assert cfg.horizons == (2.0, 5.0, 10.0, 20.0, 50.0, 100.0)
    monkeypatch.setenv("HNNBOOK_PROFILE", "huge")
    with pytest.raises(ValueError, match="HNNBOOK_PROFILE"):
        C.pendulum()


def test_henon_heiles_energies_validated():
    """Hénon-Heiles energies at or above the escape energy 1/6 are refused."""
    with pytest.raises(ValueError, match="HenonHeilesIC.e_max"):
        C.DataConfig(system="henon_heiles", ic={"e_max": 0.2})
    with pytest.raises(ValueError, match="HenonHeilesIC.e_max"):
        C.DataConfig(system="henon_heiles", ic={"e_min": 0.1, "e_max": 0.05})


@pytest.mark.parametrize("cls, kw, text", [
    (C.DrawsConfig, dict(fresh=0), "DrawsConfig.fresh=0"),
    (C.DrawsConfig, dict(data_seeds=(1, 1)), "DrawsConfig.data_seeds"),
    (C.DrawsConfig, dict(data_seeds=[0, 1]), "DrawsConfig.data_seeds"),
    (C.DrawsConfig, dict(fresh_seed=-1), "DrawsConfig.fresh_seed"),
    (C.RoundoffConfig, dict(engines=("nope",)), "RoundoffConfig.engines"),
    (C.RoundoffConfig, dict(engines=()), "RoundoffConfig.engines"),
])
def test_ensemble_configs_refuse_bad_input_by_field(cls, kw, text):
    with pytest.raises(ValueError, match=text):
        cls(**kw)


def test_quick_profile_shrinks_the_ensembles(monkeypatch):
    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    d, r = C.data_draws(), C.roundoff()
    assert d.data_seeds == (0, 1) and d.fresh == C.QUICK["fresh"] and d.experiment == C.pendulum()
    assert r.engines == ("numpy", "torch") and r.experiment == C.pendulum()


_BAND = C.ExperimentConfig(name="b")


@pytest.mark.parametrize("cls, kw, text", [
    (C.BandsConfig, dict(bands=(_BAND,), labels=("a", "b")), "BandsConfig.labels"),
    (C.BandsConfig, dict(bands=[_BAND], labels=("a",)), "BandsConfig.bands"),
    (C.BandsConfig, dict(bands=(_BAND, _BAND), labels=("a", "a")), "BandsConfig.labels"),
    (C.ChaosConfig, dict(bands=(C.DataConfig(),), labels=("a",), t_max=0.0), "ChaosConfig.t_max"),
    (C.ChaosConfig, dict(bands=(C.DataConfig(),), labels=("a",), t_max=1.0, renorm=1.0), "ChaosConfig.t_max"),
    (C.ChaosConfig, dict(bands=(), labels=()), "ChaosConfig.bands"),
])
def test_band_configs_refuse_bad_input_by_field(cls, kw, text):
    with pytest.raises(ValueError, match=text):
        cls(**kw)


def test_the_double_pendulum_bands_are_the_measured_ones_and_unknown_bands_are_refused():
    bands = C.double_pendulum_bands()
    assert bands.labels == ("regular", "chaotic")
    assert [(b.data.ic.e_min, b.data.ic.e_max) for b in bands.bands] == [(-2.5, -2.0), (-1.0, -0.5)]
    with pytest.raises(ValueError, match="band='wild'"):
        C.double_pendulum("wild")


def test_hidden_sizes_that_cannot_be_built_are_refused_by_name():
    """Issue 33, item 7: hidden=(2**40,) was accepted and failed when the model was built."""
    for hidden in ((2 ** 40,), (64,) * 65, (60000, 60000)):
        with pytest.raises(ValueError, match=r"ModelConfig\.hidden=.* is invalid: allowed a tuple of 1 to 64"):
            C.ModelConfig(kind="mlp", hidden=hidden)
    assert C.ModelConfig(kind="g_sympnet", module_widths=(867,) * 8).sizes == (867,) * 8


def test_each_size_meaning_has_its_own_field_and_the_key_keeps_them_under_hidden():
    """Layer widths, module widths and sublayer counts are three fields; a kind uses the one its
    record names, refuses the others by name, and its stored form (what a key hashes) keeps the
    sizes under ``hidden`` as the keys were made, reading back into the kind's own field."""
    g = C.ModelConfig(kind="g_sympnet", module_widths=(360,) * 8)
    assert g.sizes == (360,) * 8 and g.hidden is None and "module_widths=(360," in repr(g)
    assert C.to_dict(g)["hidden"] == [360] * 8 and "module_widths" not in C.to_dict(g)
    assert C.from_dict(C.to_dict(g)) == g == C.ModelConfig.of("g_sympnet", (360,) * 8)
    la = C.ModelConfig(kind="la_sympnet")
    assert la.sublayer_counts == (4,) * 16 and C.ModelConfig(kind="mlp").hidden == (64, 64, 64)
    with pytest.raises(ValueError, match=r"ModelConfig.hidden=\(4,\) is invalid: allowed None for kind 'g_sympnet': "
                                         r"its sizes are module_widths \(module widths\)"):
        C.ModelConfig(kind="g_sympnet", hidden=(4,))
    with pytest.raises(ValueError, match=r"ModelConfig.sublayer_counts=\(0,\) is invalid: allowed a tuple"):
        C.ModelConfig(kind="la_sympnet", sublayer_counts=(0,))
    with pytest.raises(ValueError, match=r"ModelConfig: unknown field\(s\) \['widths'\]"):
        C.from_dict(C.to_dict(g) | {"widths": [1]})
