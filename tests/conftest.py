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


#: The test files that take minutes (the book build, the retraining, the clusters, the CLIs in
#: subprocesses), collected first: ``tests/run.sh`` runs the files on two or more workers
#: (pytest-xdist, ``--dist loadfile``), which take files in collection order, so the longest start
#: at once and the rest fill in around them (the book build collected late made the suite 10 min on
#: 2 cores instead of 8).
LONGEST_FIRST = ("test_book.py", "test_reproduction.py", "test_cluster.py", "test_cli.py", "test_analyses.py")


def pytest_collection_modifyitems(config, items):
    """The chapters' nbval cells are slow (they execute the book's notebooks, 1-20 s a chapter):
    left out of the fast subset (``-m "not slow"``), run by the full suite. Files of
    :data:`LONGEST_FIRST` are collected first, each file's tests in their own order."""
    for item in items:
        if item.path.suffix == ".ipynb":
            item.add_marker(pytest.mark.slow)
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: the rest keep their order
