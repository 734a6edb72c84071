"""The committed artifacts come from the code: retrain one and compare (the CI reproduction check)."""

import concurrent.futures as cf
import multiprocessing as mp

import pytest
import torch

from hnnbook import config as C
from hnnbook import store, training
from hnnbook.experiments import experiment_jobs


def _retrain(job):
    data = training.generate(job.data)
    t = training.train(data, job.model, job.train)
    return {k: v.clone() for k, v in t.model.state_dict().items()}, t.history.tolist()


@pytest.mark.slow
def test_committed_seed42_models_are_reproduced_bit_for_bit():
    """Retraining pendulum seed 42 (MLP and HNN, full protocol) gives the committed weights exactly."""
    cfg = C.ExperimentConfig()  # the paper's protocol, whatever the profile
    jobs = [j for j in experiment_jobs(cfg) if j.train.seed == 42]
    committed = []
    for j in jobs:
        key = training.model_key(j.data, j.model, j.train)
        path = training.model_path(j.data, j.model, j.train, key, store.PACKAGE_DIR.parent / "data")
        assert store.lookup(path, key) is not None, f"{j.label}: no committed artifact for the current code " \
                                                    "(run `python -m hnnbook reproduce`)"
        committed.append(training.load(path))
    with cf.ProcessPoolExecutor(2, mp_context=mp.get_context("spawn")) as pool:
        fresh = list(pool.map(_retrain, jobs))
    for j, c, (state, history) in zip(jobs, committed, fresh):
        for k, v in c.model.state_dict().items():
            assert torch.equal(v, state[k]), f"{j.label}: {k} differs from the committed weights"
        assert history == c.history.tolist()
