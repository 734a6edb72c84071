"""hnnbook.training: determinism, equivalence to the plain loop, best checkpoint, divergence."""

import dataclasses

import numpy as np
import pytest
import torch

from hnnbook import config as C
from hnnbook import reference, training
from hnnbook.data import Dataset
from hnnbook.experiments import trained

QUICK = C.TrainConfig(epochs=3, batch_size=256)


def _weights(t):
    return torch.cat([p.detach().reshape(-1) for p in t.model.parameters()])


@pytest.mark.parametrize("kind", ["mlp", "hnn"])
def test_same_seed_identical_weights(small_data, kind):
    """The same seed gives bit-identical weights and history; another seed does not."""
    a = training.train(small_data, C.ModelConfig(kind=kind), QUICK)
    b = training.train(small_data, C.ModelConfig(kind=kind), QUICK)
    c = training.train(small_data, C.ModelConfig(kind=kind), dataclasses.replace(QUICK, seed=7))
    assert torch.equal(_weights(a), _weights(b))
    np.testing.assert_array_equal(a.history, b.history)
    assert not torch.equal(_weights(a), _weights(c))


@pytest.mark.parametrize("kind", ["mlp", "hnn"])
def test_fast_loop_equals_plain_loop(small_data, kind):
    """The fast path reproduces nn.Sequential + autograd + torch.optim.Adam to 1e-13."""
    cfg = dataclasses.replace(QUICK, epochs=2)
    fast = training.train(small_data, C.ModelConfig(kind=kind), cfg)
    assert fast.best_epoch == 2  # so the returned weights are the final ones
    x, y = small_data.pairs("train")
    sizes = (2, 64, 64, 64, 2 if kind == "mlp" else 1)
    plain = reference.plain_train(kind, sizes, x, y, epochs=2, batch_size=cfg.batch_size, seed=cfg.seed)
    diff = max(float((a - b).detach().abs().max()) for a, b in zip(fast.model.net.parameters(), plain.parameters(), strict=False))
    assert diff < 1e-13


def test_best_validation_checkpoint_is_kept(small_data):
    """The returned model's validation MSE is the minimum of the recorded history."""
    t = training.train(small_data, C.ModelConfig(kind="hnn"), dataclasses.replace(QUICK, epochs=6, lr=3e-2))
    x, y = small_data.pairs("val")
    with torch.no_grad():
        val = training.mse(t.model.vector_field(x), y)
    assert t.best_epoch == int(np.argmin(t.history[:, 1])) + 1
    assert val == pytest.approx(t.history[:, 1].min(), rel=1e-12)


def test_best_checkpoint_equals_the_plain_protocol(small_data):
    """With a learning rate that makes validation non-monotone, the fast path keeps the same
    best-validation checkpoint as the plain loop with validation (the benchmarks' reference)."""
    cfg = dataclasses.replace(QUICK, epochs=8, lr=5e-2)
    fast = training.train(small_data, C.ModelConfig(kind="hnn"), cfg)
    assert fast.best_epoch < cfg.epochs  # the checkpoint is not simply the last epoch
    x, y = small_data.pairs("train")
    plain = reference.plain_train("hnn", (2, 64, 64, 64, 1), x, y, epochs=cfg.epochs, batch_size=cfg.batch_size,
                                  seed=cfg.seed, lr=cfg.lr, val=small_data.pairs("val"))
    diff = max(float((a - b).detach().abs().max()) for a, b in zip(fast.model.net.parameters(), plain.parameters(), strict=False))
    assert diff < 1e-10


def test_nonfinite_loss_stops_with_context(small_data):
    """A NaN in the training data stops training with TrainingDiverged naming system, model,
    seed and epoch."""
    traj = small_data.trajectories.copy()
    traj[small_data.split["train"][0], 5, 1] = np.nan
    bad = Dataset(config=small_data.config, t=small_data.t, trajectories=traj, split=small_data.split)
    with pytest.raises(training.TrainingDiverged, match=r"system=pendulum, model=mlp, seed=42, epoch=1"):
        training.train(bad, C.ModelConfig(kind="mlp"), QUICK)


def test_thread_count_restored(small_data):
    """Training fixes the torch thread count for its duration only."""
    torch.set_num_threads(2)
    training.train(small_data, C.ModelConfig(kind="mlp"), dataclasses.replace(QUICK, epochs=1))
    assert torch.get_num_threads() == 2


@pytest.mark.parametrize("kind", ["mlp", "hnn", "separable_hnn"])
def test_engines_train_the_same_model(small_data, kind):
    """The NumPy engine (the default), the torch kernels and their torch.compile'd form train the
    same model to round-off; each is deterministic; the engine is part of the stored model's key."""
    hidden = (45, 45, 45) if kind == "separable_hnn" else (64, 64, 64)
    mc = C.ModelConfig.of(kind, hidden)
    cfgs = [dataclasses.replace(QUICK, engine=e) for e in C.ENGINES]
    assert QUICK.engine == "numpy" == C.ENGINES[0]
    runs = [training.train(small_data, mc, c) for c in cfgs]
    for r in runs[1:]:
        assert float((_weights(runs[0]) - _weights(r)).abs().max()) < 1e-13
        np.testing.assert_allclose(runs[0].history, r.history, rtol=1e-11)
    assert not torch.equal(_weights(runs[0]), _weights(runs[2]))  # other bits: other arithmetic
    for c, r in zip(cfgs[:2], runs, strict=False):
        assert torch.equal(_weights(r), _weights(training.train(small_data, mc, c)))
    assert len({trained.model_key(small_data.config, mc, c) for c in cfgs}) == 3


def test_cuda_needs_the_torch_engine():
    """A CUDA training must name the torch engine; the error names the field and the value allowed."""
    with pytest.raises(ValueError, match=r"TrainConfig.engine='numpy' is invalid: allowed 'torch' with device='cuda'"):
        C.TrainConfig(device="cuda")
    assert C.TrainConfig(device="cuda", engine="torch").engine == "torch"
