"""Training kernels by reverse-mode autograd, for what has no closed-form loss gradient: the
LNN's Euler–Lagrange solve (above its closed-form derivatives, :mod:`hnnbook.models.nplnn`) and
the torch engine's SympNet and LNN kernels (the LA-SympNet's NumPy kernel was this until its
revision 2, now revision 3: :class:`hnnbook.models.nplasympnet.LAKernel`).

A model's ``predict(params, x)`` (torch operations on a flat parameter list) becomes the
``(loss_and_grad(P, G, x, y), forward(P, x))`` pair of the model contract, in torch
(:func:`torch_kernel`) and on NumPy views (:func:`numpy_kernel`: ``torch.from_numpy`` shares the
NumPy engine's buffers, so the engine, its Adam update and its validation pass are unchanged).
The loss is the protocol's: the mean over samples of the squared Euclidean error.
"""

from __future__ import annotations

import numpy as np
import torch


class _NumpyTanh(torch.autograd.Function):
    """tanh by NumPy (SIMD; about 3x torch's float64 tanh on one thread for the SympNets' wide
    modules), with the derivative 1 − tanh² in the backward pass."""

    @staticmethod
    def forward(ctx, z):
        s = torch.from_numpy(np.tanh(z.detach().numpy()))
        ctx.save_for_backward(s)
        return s

    @staticmethod
    def backward(ctx, g):
        (s,) = ctx.saved_tensors
        return g * (1.0 - s * s)


class _NumpyMatmul(torch.autograd.Function):
    """``a @ b`` of 2-D float64 tensors by NumPy's BLAS (OpenBLAS: about 3x torch's MKL under the
    reproducible ``MKL_CBWR`` mode the book sets, for these shapes), backward included."""

    @staticmethod
    def forward(ctx, a, b):
        ctx.save_for_backward(a, b)
        return torch.from_numpy(a.detach().numpy() @ b.detach().numpy())

    @staticmethod
    def backward(ctx, g):
        a, b = ctx.saved_tensors
        gn = g.numpy()
        ga = torch.from_numpy(gn @ b.detach().numpy().T) if ctx.needs_input_grad[0] else None
        gb = torch.from_numpy(a.detach().numpy().T @ gn) if ctx.needs_input_grad[1] else None
        return ga, gb


def matmul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """``a @ b`` of 2-D tensors, through NumPy on the CPU (differentiable once)."""
    return a @ b if a.device.type != "cpu" else _NumpyMatmul.apply(a, b)


def tanh(z: torch.Tensor) -> torch.Tensor:
    """``torch.tanh`` on any device, through NumPy on the CPU (differentiable once)."""
    return torch.tanh(z) if z.device.type != "cpu" else _NumpyTanh.apply(z)


def torch_kernel(predict):
    """``(loss_and_grad, forward)`` on torch parameter views; ``loss_and_grad`` writes the loss
    gradient into ``G`` and returns the loss."""

    def loss_and_grad(P, G, x, y):
        with torch.enable_grad():
            ps = [p.detach().requires_grad_(True) for p in P]
            r = predict(ps, x) - y
            loss = torch.einsum("ij,ij->", r, r) / x.shape[0]
            # allow_unused: a parameter the prediction does not depend on (the LNN's output bias: the
            # Euler–Lagrange field sees only derivatives of L̂) gets a zero gradient, so Adam leaves it.
            grads = torch.autograd.grad(loss, ps, allow_unused=True)
        for g, gi in zip(G, grads, strict=True):
            if gi is None:
                g.zero_()
            else:
                g.copy_(gi)
        return loss.detach()

    def forward(P, x):
        with torch.no_grad():
            return predict(P, x)

    return loss_and_grad, forward


def numpy_kernel(predict):
    """:func:`torch_kernel` on NumPy parameter views and batches (zero-copy through
    ``torch.from_numpy``); returns the loss as a float and predictions as NumPy arrays."""
    lg, fw = torch_kernel(predict)

    def loss_and_grad(P, G, x, y):
        t = torch.from_numpy
        return float(lg([t(p) for p in P], [t(g) for g in G], t(x), t(y)))

    def forward(P, x):
        return fw([torch.from_numpy(p) for p in P], torch.from_numpy(x)).numpy()

    return loss_and_grad, forward
