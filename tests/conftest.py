"""Shared fixtures: a quick dataset and an isolated store per test."""

import pytest
import torch

from hnnbook import config as C
from hnnbook.data import generate


@pytest.fixture
def small_data():
    """20 pendulum trajectories of T = 2 (14 / 3 / 3 split)."""
    return generate(C.DataConfig(n_trajectories=20, t_end=2.0))


@pytest.fixture
def store_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("HNNBOOK_STORE", str(tmp_path / "store"))
    return tmp_path / "store"


@pytest.fixture(autouse=True)
def _one_thread():
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(old)
