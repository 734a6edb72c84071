"""hnnbook.data: the paper's split sizes, central differences, determinism."""

import numpy as np
import pytest

from hnnbook import config as C
from hnnbook.data import central_difference, generate


def test_paper_split_sizes():
    """100 trajectories of 1,001 points -> exactly 69,930 / 14,985 / 14,985 pairs (paper §3.1)."""
    d = generate(C.DataConfig())
    assert d.trajectories.shape == (100, 1001, 2)
    assert [d.pairs(s)[0].shape[0] for s in ("train", "val", "test")] == [69_930, 14_985, 14_985]
    idx = np.concatenate([d.split[s] for s in ("train", "val", "test")])
    assert sorted(idx.tolist()) == list(range(100))  # a partition, by trajectory


def test_initial_energies_are_librational():
    """Every initial condition has H0 < 2."""
    d = generate(C.DataConfig())
    x0 = d.trajectories[:, 0]
    h0 = 0.5 * x0[:, 1] ** 2 + 1 - np.cos(x0[:, 0])
    assert np.all(h0 < 2) and np.all(np.abs(x0) <= 1)


def test_central_difference_is_second_order():
    """CD error on sin(t) scales as dt² (halving dt quarters the error)."""
    errs = []
    for dt in (0.02, 0.01):
        t = np.arange(0, 2, dt)
        x = np.sin(t)[:, None]
        _, dxdt = central_difference(x, dt)
        errs.append(np.abs(dxdt[:, 0] - np.cos(t[1:-1])).max())
    assert 3.8 < errs[0] / errs[1] < 4.2


def test_same_config_same_data_seed_changes_it():
    """Data are a function of the config: same seed identical, other seed different."""
    a = generate(C.DataConfig(n_trajectories=10, t_end=1.0, seed=3))
    generate.cache_clear()
    b = generate(C.DataConfig(n_trajectories=10, t_end=1.0, seed=3))
    c = generate(C.DataConfig(n_trajectories=10, t_end=1.0, seed=4))
    np.testing.assert_array_equal(a.trajectories, b.trajectories)
    assert not np.array_equal(a.trajectories, c.trajectories)


def test_training_subsets_are_nested(small_data):
    """The first-N subsets of the training split are nested (sample-efficiency sweep)."""
    x4, _ = small_data.pairs("train", 4)
    x8, _ = small_data.pairs("train", 8)
    np.testing.assert_array_equal(x4.numpy(), x8.numpy()[: len(x4)])
    with pytest.raises(ValueError, match="n_trajectories"):
        small_data.pairs("train", 99)
