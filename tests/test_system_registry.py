"""A physical system is its module: a toy system registered in a test is a valid config, generates
data, keys its own store entries, trains through the store into a registered experiment that
``verify`` checks, and gives a chapter its setup facts, with no list edited anywhere."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
import torch

from hnnbook import config as C
from hnnbook import data, systems, upkeep
from hnnbook import validate as v
from hnnbook.analyses.tables import setup_values
from hnnbook.experiments import declare
from hnnbook.experiments.declare import Experiment
from hnnbook.systems.base import SeparableSystem


@dataclass(frozen=True, kw_only=True)
class ToyIC:
    """Energies from U[e_min, e_max] (the oscillator has no escape: any e_min > 0)."""

    e_min: float = 0.1
    e_max: float = 0.5

    def __post_init__(self):
        if not (v.finite(self.e_min) and self.e_min > 0):
            v.fail("ToyIC", "e_min", self.e_min, "a finite energy > 0")
        if not (v.finite(self.e_max) and self.e_max >= self.e_min):
            v.fail("ToyIC", "e_max", self.e_max, f"a finite energy >= e_min={self.e_min}")


@dataclass(frozen=True)
class Oscillator(SeparableSystem):
    """The harmonic oscillator H = p²/2 + q²/2: every piece a system module declares, and no more."""

    name: str = "toy_oscillator"
    dim: int = 1
    IC = ToyIC

    @staticmethod
    def potential(q: torch.Tensor) -> torch.Tensor:
        return 0.5 * (q * q).sum(-1)

    @staticmethod
    def grad_potential(q: torch.Tensor) -> torch.Tensor:
        return q

    def sample_initial_conditions(self, n: int, rng: np.random.Generator, ic: ToyIC | None = None) -> np.ndarray:
        ic = ic or ToyIC()
        e, angle = rng.uniform(ic.e_min, ic.e_max, size=n), rng.uniform(0, 2 * np.pi, size=n)
        return np.sqrt(2 * e)[:, None] * np.stack([np.cos(angle), np.sin(angle)], 1)


@pytest.fixture
def toy():
    systems.register(Oscillator)
    yield Oscillator
    del systems.SYSTEMS["toy_oscillator"]


def _cfg() -> C.ExperimentConfig:
    return C.ExperimentConfig(data=C.DataConfig(system="toy_oscillator", n_trajectories=10, t_end=2.0,
                                                ic={"e_max": 0.3}),
                              models=(C.ModelConfig(kind="mlp", hidden=(8,)),),
                              train=C.TrainConfig(epochs=2), seeds=(0,), horizons=(1.0,))


def test_a_registered_system_is_a_config_with_its_own_settings_and_stored_form(toy):
    cfg = C.DataConfig(system="toy_oscillator", ic={"e_max": 0.3})
    assert "toy_oscillator" in C.SYSTEMS and cfg.ic == ToyIC(e_max=0.3) and systems.get("toy_oscillator") == Oscillator()
    assert C.from_dict(C.to_dict(cfg)) == cfg and '"e_max":0.3' in C.to_json(cfg)
    with pytest.raises(ValueError, match=r"ToyIC.e_max=0.01 is invalid: allowed a finite energy >= e_min=0.1"):
        C.DataConfig(system="toy_oscillator", ic={"e_max": 0.01})
    with pytest.raises(ValueError, match=r"DataConfig.ic=\{'box': 1.0\} is invalid: allowed settings of ToyIC"):
        C.DataConfig(system="toy_oscillator", ic={"box": 1.0})
    setup = setup_values(_cfg())
    assert (setup["e_min"], setup["e_max"], setup["params_mlp"]) == (0.1, 0.3, "42")  # 2·8 + 8 + 8·2 + 2


def test_a_registered_system_generates_its_data_and_trains_into_an_experiment_verify_checks(toy, tmp_path):
    ds = data.generate(_cfg().data)
    h = 0.5 * (ds.trajectories ** 2).sum(-1)
    assert h.shape[0] == 10 and np.ptp(h, axis=1).max() < 1e-8 and 0.1 <= h.min() and h.max() <= 0.3

    exp = declare.register(Experiment("toy_system", _cfg, lambda cfg, trained: {
        "best_val": np.array([t.best_val for t in trained.values()])}))
    try:
        def problems():
            return [p for p in upkeep.verify(tmp_path) if "toy_system" in p]
        assert len(problems()) == 2  # its model and its result, before it runs
        res = exp.run(root=tmp_path, progress=False)
        assert np.isfinite(res["best_val"]).all() and any((tmp_path / "models" / "toy_oscillator").glob("mlp-*.pt"))
        assert problems() == []
    finally:
        del declare.REGISTERED["toy_system"]


def test_a_system_declaration_is_checked_when_it_registers(toy):
    with pytest.raises(ValueError, match="Oscillator.name='toy_oscillator' is invalid: already registered"):
        systems.register(type("Oscillator", (Oscillator,), {}))
    with pytest.raises(ValueError, match="NoSettings.IC=None is invalid: allowed a frozen dataclass"):
        systems.register(type("NoSettings", (SeparableSystem,), {"name": "x", "dim": 1, "IC": None}))
    with pytest.raises(ValueError, match=r"Renamed.ic_names=\{'box': 'ic_box'\} is invalid: allowed names of ToyIC"):
        systems.register(type("Renamed", (Oscillator,), {"name": "y", "ic_names": {"box": "ic_box"}}))
    with pytest.raises(ValueError, match=r"DataConfig.system='triple' is invalid: allowed one of \(.*'toy_oscillator'"):
        C.DataConfig(system="triple")
