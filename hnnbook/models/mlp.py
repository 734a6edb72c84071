"""Model A: a standard network that predicts the vector field directly (paper §3.2)."""

from __future__ import annotations

import torch
from torch import nn

from hnnbook.models import kernels, npkernels
from hnnbook.models.network import tanh_mlp, widths


class MLP(nn.Module):
    """f_φ: R^{2d} -> R^{2d}, ``(q, p) -> (dq/dt, dp/dt)``; 8,642 parameters at d = 1."""

    kind = "mlp"
    #: the NumPy kernel's revisions, each still runnable (:data:`hnnbook.models.npkernels.KERNEL`)
    kernel_revisions = npkernels.KERNEL
    separable = False
    #: Trained on the central-difference derivative targets (:meth:`hnnbook.data.Dataset.pairs`).
    target = "derivative"

    def __init__(self, dim: int, *, hidden: tuple[int, ...] = (64, 64, 64), generator: torch.Generator):
        super().__init__()
        self.dim = dim
        self.net = tanh_mlp((2 * dim, *hidden, 2 * dim), generator)

    def vector_field(self, x: torch.Tensor) -> torch.Tensor:
        """Predicted ``dx/dt`` for ``x`` of shape ``(batch, 2*dim)``."""
        return kernels.mlp_forward(list(self.net.parameters()), x)

    forward = vector_field

    def kernel(self):
        """``(loss_and_grad(params, grads, x, y), forward(params, x))`` on the flat parameter list."""
        return kernels.mlp_loss_and_grad, kernels.mlp_forward

    def numpy_kernel(self):
        """:meth:`kernel` in NumPy (:mod:`hnnbook.models.npkernels`), on NumPy views, with its own buffers."""
        ws, wf = npkernels.Workspace(widths(self.net)), npkernels.Workspace(widths(self.net))
        return ((lambda P, G, x, y: npkernels.mlp_loss_and_grad(P, G, x, y, ws)),
                (lambda P, x: npkernels.mlp_forward(P, x, wf)))

    def widths(self) -> dict[str, list[int]]:
        return {"net": widths(self.net)}
