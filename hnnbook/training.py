"""Training: Adam on central-difference targets, best-validation checkpoint (paper §3.3).

Contract: :func:`train` is a pure function of (data config, model config, train config):
the seed comes from ``TrainConfig.seed`` through an explicit ``torch.Generator`` (weight
initialisation first, then the batch order), the torch and BLAS thread counts are fixed for
the duration, so the same configs give bit-identical weights. Training knows nothing of files:
:mod:`hnnbook.experiments.trained` wraps it in the store.

The hot path uses the closed-form gradients on one flat parameter vector, by the engine
``TrainConfig.engine`` names: NumPy on OpenBLAS with Numba-fused passes
(:mod:`hnnbook.models.npkernels`, the default), or the torch kernels of
:mod:`hnnbook.models.kernels` (eager or through ``torch.compile``); an Adam update that follows
``torch.optim.Adam``'s arithmetic exactly; and a validation pass in cache-sized blocks
(``benchmarks/speed/routes.py`` measures each of these against the alternatives).
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass

import numpy as np
import torch
from threadpoolctl import threadpool_limits

from hnnbook import config as C
from hnnbook import host, models
from hnnbook.data import Dataset
from hnnbook.models import kernels, npkernels


class TrainingDiverged(RuntimeError):
    """A non-finite training loss."""


@dataclass(frozen=True, eq=False)
class TrainedModel:
    """A trained model and its record.

    Attributes:
        model: the best-validation model (eval mode, float64).
        history: per-epoch ``[train_loss, val_loss]``, shape ``(epochs, 2)``.
        best_epoch: epoch (1-based) of the retained checkpoint.
        meta: the sidecar (config, key, counts, timings).
    """

    model: torch.nn.Module
    history: np.ndarray
    best_epoch: int
    meta: dict

    @property
    def best_val(self) -> float:
        return float(self.history[self.best_epoch - 1, 1])


@contextlib.contextmanager
def torch_threads(n: int):
    """Run with ``n`` torch threads (results depend on the thread count), then restore."""
    old = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(old)


def mse(pred: torch.Tensor, target: torch.Tensor) -> float:
    """Mean over samples of the squared Euclidean error (paper §3.2 loss)."""
    r = pred - target
    return float(torch.einsum("ij,ij->", r, r)) / r.shape[0]


#: Rows per block of the validation pass: blocks that stay in cache run ~2.4x faster than one
#: 14,985-row product (``benchmarks/speed/routes.py``: ``val_full`` vs ``val_blocked``).
VAL_BLOCK = 1024


def blocked_mse(forward, params, x: torch.Tensor, y: torch.Tensor, block: int = VAL_BLOCK) -> float:
    """:func:`mse` of ``forward(params, x)`` against ``y``, evaluated ``block`` rows at a time."""
    total = 0.0
    with torch.no_grad():
        for i in range(0, x.shape[0], block):
            r = forward(params, x[i:i + block]) - y[i:i + block]
            total += float(torch.einsum("ij,ij->", r, r))
    return total / x.shape[0]


def gradient_step(loss_and_grad, shapes, compiled: bool):
    """``step(theta, x, y) -> (loss, grad)``: the model's closed-form loss gradient as a pure
    function of the flat parameters, compiled by ``torch.compile`` (Inductor; fixed shapes, one
    graph per batch size) when ``compiled``."""

    def step(theta, x, y):
        grad = torch.zeros_like(theta)
        loss = loss_and_grad(kernels.views(theta, shapes), kernels.views(grad, shapes), x, y)
        return loss, grad

    if not compiled:
        return step
    # A fresh compile cache per training: every training then traces the same two graphs (full and
    # last batch) whatever ran before it in the process, and never meets Dynamo's recompile limit,
    # past which it would fall back to eager, and to other bits. Inductor's on-disk cache makes
    # the recompile cheap.
    torch._dynamo.reset()
    return torch.compile(step, dynamic=False, fullgraph=True)


class _NumpyEngine:
    """Flat parameters, Adam state and data as NumPy arrays; steps by the model's ``numpy_kernel``."""

    def __init__(self, model, theta: torch.Tensor, shapes, data: Dataset, train_cfg: C.TrainConfig):
        self.theta = theta.numpy().copy()
        self.grad, self.m, self.v = (np.zeros_like(self.theta) for _ in range(3))
        self.params, grads = npkernels.views(self.theta, shapes), npkernels.views(self.grad, shapes)
        loss_and_grad, self._forward = model.numpy_kernel()
        self._step = lambda x, y: loss_and_grad(self.params, grads, x, y)
        target = model.target
        self.x, self.y = (t.numpy() for t in data.pairs("train", train_cfg.n_train_trajectories, target=target))
        self.x_val, self.y_val = (t.numpy() for t in data.pairs("val", target=target))
        self._xb = np.empty((train_cfg.batch_size, self.x.shape[1]))
        self._yb = np.empty((train_cfg.batch_size, self.y.shape[1]))
        self._adam = (train_cfg.lr, train_cfg.beta1, train_cfg.beta2, train_cfg.eps)

    def step(self, idx: torch.Tensor, step: int) -> float:
        i = idx.numpy()
        xb, yb = self._xb[:i.size], self._yb[:i.size]
        np.take(self.x, i, axis=0, out=xb)
        np.take(self.y, i, axis=0, out=yb)
        loss = self._step(xb, yb)
        npkernels.adam(self.theta, self.grad, self.m, self.v, step, *self._adam)
        return loss

    def validate(self) -> float:
        total = 0.0
        for i in range(0, self.x_val.shape[0], VAL_BLOCK):
            total += npkernels.squared_error(self._forward(self.params, self.x_val[i:i + VAL_BLOCK]),
                                             self.y_val[i:i + VAL_BLOCK])
        return total / self.x_val.shape[0]

    def weights(self) -> torch.Tensor:
        return torch.from_numpy(self.theta.copy())


class _TorchEngine:
    """Flat parameters, Adam state and data as torch tensors on the device; steps by the model's
    torch ``kernel`` (eager, or through ``torch.compile``)."""

    def __init__(self, model, theta: torch.Tensor, shapes, data: Dataset, train_cfg: C.TrainConfig):
        dev = torch.device(train_cfg.device)
        self.theta = theta.to(dev)
        self.m, self.v = torch.zeros_like(self.theta), torch.zeros_like(self.theta)
        self.params = kernels.views(self.theta, shapes)
        loss_and_grad, self._forward = model.kernel()
        self._step = gradient_step(loss_and_grad, shapes, train_cfg.engine == "torch_compiled")
        target = model.target
        self.x, self.y = (t.to(dev) for t in data.pairs("train", train_cfg.n_train_trajectories, target=target))
        self.x_val, self.y_val = (t.to(dev) for t in data.pairs("val", target=target))
        self._dev = dev
        self._adam = (train_cfg.lr, train_cfg.beta1, train_cfg.beta2, train_cfg.eps)

    def step(self, idx: torch.Tensor, step: int) -> float:
        idx = idx.to(self._dev)
        loss, grad = self._step(self.theta, self.x[idx], self.y[idx])
        kernels.adam_(self.theta, grad, self.m, self.v, step, *self._adam)
        return float(loss)

    def validate(self) -> float:
        return blocked_mse(self._forward, self.params, self.x_val, self.y_val)

    def weights(self) -> torch.Tensor:
        return self.theta.detach().cpu().clone()


def train(data: Dataset, model_cfg: C.ModelConfig, train_cfg: C.TrainConfig, *, progress=None) -> TrainedModel:
    """Train one model under the paper's protocol.

    Args:
        data: the dataset (its train and validation splits are used).
        model_cfg: the architecture.
        train_cfg: the protocol, seed and engine.
        progress: optional ``callable(epoch, epochs, train_loss, val_loss)`` after each epoch.

    Returns:
        The best-validation model with its loss history.

    Raises:
        TrainingDiverged: a non-finite loss, naming system, model, seed and epoch.
    """
    t0 = time.perf_counter()
    system = data.system
    if train_cfg.device == "cuda" and not torch.cuda.is_available():
        raise ValueError("TrainConfig.device='cuda' is invalid here: no CUDA device is available; allowed 'cpu'")
    with torch_threads(train_cfg.threads), threadpool_limits(train_cfg.threads, user_api="blas"):
        gen = torch.Generator().manual_seed(train_cfg.seed)
        model = models.build(model_cfg, system.dim, generator=gen, dt=data.config.dt)
        shapes = [tuple(p.shape) for p in model.parameters()]
        theta = torch.cat([p.detach().reshape(-1) for p in model.parameters()])
        engine = (_NumpyEngine if train_cfg.engine == "numpy" else _TorchEngine)(model, theta, shapes, data, train_cfg)
        n, bs = engine.x.shape[0], train_cfg.batch_size
        history = np.empty((train_cfg.epochs, 2))
        best, best_val, best_epoch, step = engine.weights(), float("inf"), 0, 0
        for epoch in range(1, train_cfg.epochs + 1):
            perm = torch.randperm(n, generator=gen)  # drawn on the CPU generator for every engine
            total = 0.0
            for i in range(0, n, bs):
                idx = perm[i:i + bs]
                step += 1
                loss = engine.step(idx, step)
                if not np.isfinite(loss):
                    raise TrainingDiverged(
                        f"non-finite training loss {loss} for system={system.name}, model={model_cfg.kind}, "
                        f"seed={train_cfg.seed}, epoch={epoch}")
                total += loss * idx.numel()
            val = engine.validate()
            history[epoch - 1] = (total / n, val)
            if not np.isfinite(val):
                raise TrainingDiverged(
                    f"non-finite validation loss for system={system.name}, model={model_cfg.kind}, "
                    f"seed={train_cfg.seed}, epoch={epoch}")
            if val < best_val:
                best_val, best_epoch = val, epoch
                best = engine.weights()
            if progress is not None:
                progress(epoch, train_cfg.epochs, total / n, val)
        with torch.no_grad():
            for p, b in zip(model.parameters(), kernels.views(best, shapes), strict=False):
                p.copy_(b)
    model.eval()
    meta = {
        "system": system.name, "dim": system.dim, "kind": model_cfg.kind, "widths": model.widths(),
        "activation": model_cfg.activation,
        "seed": train_cfg.seed, "n_parameters": models.count_parameters(model),
        "n_train_trajectories": train_cfg.n_train_trajectories or data.config.split_counts[0],
        "n_train_pairs": int(n), "best_epoch": best_epoch, "best_val": best_val,
        "history": {"train": history[:, 0].tolist(), "val": history[:, 1].tolist()},
        "train_seconds": time.perf_counter() - t0, "torch": torch.__version__, "numpy": np.__version__,
        "device": train_cfg.device, "engine": train_cfg.engine, "platform": host.describe(),
    }
    if train_cfg.engine == "numpy":
        meta["kernel_revision"] = models.kernel_revision(model)
    return TrainedModel(model=model, history=history, best_epoch=best_epoch, meta=meta)
