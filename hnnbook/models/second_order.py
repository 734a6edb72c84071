"""The rungs between the MLP and the HNN (issue 31, after Gruver et al., ICLR 2022): networks with
the second-order structure ``dq/dt = p`` built in, learning the acceleration only.

- :class:`SecondOrder`: ``(dq/dt, dp/dt) = (p, f_θ(q, p))``, an MLP ``R^{2d} -> R^d``;
- :class:`Newtonian`: ``(dq/dt, dp/dt) = (p, f_θ(q))``, a force field ``R^d -> R^d`` of position
  alone, not constrained to be conservative (for d = 1 every such field is one: V = -∫f).

Both need the canonical momentum to be the velocity (unit masses, T = |p|²/2): the pendulum,
Kepler and Hénon-Heiles, not the double pendulum. The ladder MLP → second-order → Newtonian →
separable HNN (``dp/dt = -∇V_θ(q)``) → HNN adds one constraint per step.

The loss is the protocol's, on the same central-difference targets ``y = (q̇, ṗ)``:
``(1/B) Σ ‖(p, f) - y‖²``. Its ``q̇`` part, ``(1/B) Σ ‖p - q̇‖²``, holds no parameter: it adds the
targets' own central-difference error as a constant and leaves every gradient that of the
acceleration alone, so training on the ``ṗ`` components only (the alternative) takes the same
steps and keeps the same best epoch; only the reported losses differ, by that constant. Both
train through the MLP's NumPy kernel (:func:`hnnbook.models.npkernels.mlp_loss_and_grad`).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from hnnbook.models import kernels, npkernels
from hnnbook.models.network import tanh_mlp, widths


class _Accelerated(nn.Module):
    """``(dq/dt, dp/dt) = (p, net(inputs(x)))``; subclasses choose the inputs."""

    target = "derivative"
    #: the NumPy kernel's revisions, each still runnable (:data:`hnnbook.models.npkernels.KERNEL`)
    kernel_revisions = npkernels.KERNEL

    def __init__(self, dim: int, n_in: int, hidden: tuple[int, ...], generator: torch.Generator):
        super().__init__()
        self.dim = dim
        self.net = tanh_mlp((n_in, *hidden, dim), generator)

    @staticmethod
    def inputs(x, dim: int):
        raise NotImplementedError

    def vector_field(self, x: torch.Tensor) -> torch.Tensor:
        """``(p, f_θ(·))`` for ``x`` of shape ``(batch, 2*dim)``."""
        d = self.dim
        return torch.cat([x[:, d:], kernels.mlp_forward(list(self.net.parameters()), self.inputs(x, d))], dim=1)

    forward = vector_field

    def kernel(self):
        """``(loss_and_grad(params, grads, x, y), forward(params, x))`` on the flat parameter list."""
        d, inputs = self.dim, self.inputs

        def loss_and_grad(P, G, x, y):
            rest = x[:, d:] - y[:, :d]
            return kernels.mlp_loss_and_grad(P, G, inputs(x, d), y[:, d:]) + (rest * rest).sum() / x.shape[0]

        return loss_and_grad, lambda P, x: torch.cat([x[:, d:], kernels.mlp_forward(P, inputs(x, d))], dim=1)

    def numpy_kernel(self):
        """:meth:`kernel` in NumPy, on the MLP kernel's buffers (the acceleration's gradient is the MLP's)."""
        d, inputs = self.dim, self.inputs
        ws, wf = npkernels.Workspace(widths(self.net)), npkernels.Workspace(widths(self.net))

        def loss_and_grad(P, G, x, y):
            rest = x[:, d:] - y[:, :d]
            acc = np.ascontiguousarray(y[:, d:])
            return npkernels.mlp_loss_and_grad(P, G, inputs(x, d), acc, ws) + float(np.einsum("ij,ij->", rest, rest)) / x.shape[0]

        return loss_and_grad, lambda P, x: np.concatenate([x[:, d:], npkernels.mlp_forward(P, inputs(x, d), wf)], 1)

    def widths(self) -> dict[str, list[int]]:
        return {"net": widths(self.net)}


class SecondOrder(_Accelerated):
    """A second-order network: ``dq/dt = p``, ``dp/dt = f_θ(q, p)``; ``f`` is an MLP ``R^{2d} -> R^d``."""

    kind = "second_order"
    separable = False

    def __init__(self, dim: int, *, hidden: tuple[int, ...] = (64, 64, 64), generator: torch.Generator):
        super().__init__(dim, 2 * dim, hidden, generator)

    @staticmethod
    def inputs(x, dim: int):
        return x


class Newtonian(_Accelerated):
    """A Newtonian network: ``dq/dt = p``, ``dp/dt = f_θ(q)``, a learned force field of position alone.

    ``separable``: its q-part depends on p alone and its p-part on q alone, so velocity Verlet
    applies as a splitting (explicit, second order, reversible); it is symplectic where ``f`` is a
    gradient, which this network does not impose beyond d = 1.
    """

    kind = "newtonian"
    separable = True

    def __init__(self, dim: int, *, hidden: tuple[int, ...] = (64, 64, 64), generator: torch.Generator):
        super().__init__(dim, dim, hidden, generator)

    @staticmethod
    def inputs(x, dim: int):
        return x[:, :dim]
