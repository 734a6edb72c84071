"""Model B: a Hamiltonian neural network, Ĥ_θ: R^{2d} -> R, with field J∇Ĥ (paper §3.2).

The input gradient ∇Ĥ of the tanh network is computed by an explicit reverse pass
(``g <- (g ⊙ (1 - h²)) W``), which is exactly what autograd computes, but built from ordinary
differentiable tensor operations: training then needs one backward pass instead of a double
backward through ``autograd.grad(create_graph=True)``, and inference needs no autograd graph
at all. :meth:`HNN.vector_field_autograd` is the autograd reference; a test asserts the two
agree to round-off.
"""

from __future__ import annotations

import torch
from torch import nn

from hnnbook.models import kernels, npkernels
from hnnbook.models.network import autograd_field, tanh_mlp, widths


class HNN(nn.Module):
    """Ĥ_θ with ``vector_field = (∂Ĥ/∂p, -∂Ĥ/∂q)``; 8,577 parameters at d = 1."""

    kind = "hnn"
    #: the NumPy kernel's revisions, each still runnable (:data:`hnnbook.models.npkernels.KERNEL`)
    kernel_revisions = npkernels.KERNEL
    separable = False
    #: Trained on the central-difference derivative targets (:meth:`hnnbook.data.Dataset.pairs`).
    target = "derivative"

    def __init__(self, dim: int, *, hidden: tuple[int, ...] = (64, 64, 64), generator: torch.Generator):
        super().__init__()
        self.dim = dim
        self.net = tanh_mlp((2 * dim, *hidden, 1), generator)

    def hamiltonian(self, x: torch.Tensor) -> torch.Tensor:
        """Ĥ(x), shape ``(batch,)``."""
        return kernels.mlp_forward(list(self.net.parameters()), x).squeeze(-1)

    def grad_hamiltonian(self, x: torch.Tensor) -> torch.Tensor:
        """∇Ĥ(x) = (∂Ĥ/∂q, ∂Ĥ/∂p), shape ``(batch, 2*dim)``, by the explicit reverse pass."""
        return kernels.hnn_input_grad(list(self.net.parameters()), x)

    def vector_field(self, x: torch.Tensor) -> torch.Tensor:
        """J∇Ĥ(x) = (∂Ĥ/∂p, -∂Ĥ/∂q)."""
        return kernels.hnn_forward(list(self.net.parameters()), x, self.dim)

    #: ``model(x)`` is the vector field for every model (the one contract the integrators use); Ĥ is
    #: :meth:`hamiltonian`.
    forward = vector_field

    def vector_field_autograd(self, x: torch.Tensor, *, create_graph: bool = False) -> torch.Tensor:
        """J∇Ĥ(x) by ``torch.autograd.grad`` (the reference the paper describes)."""
        return autograd_field(self.hamiltonian, x, self.dim, create_graph=create_graph)

    def kernel(self):
        """``(loss_and_grad(params, grads, x, y), forward(params, x))`` on the flat parameter list."""
        d = self.dim
        return ((lambda P, G, x, y: kernels.hnn_loss_and_grad(P, G, x, y, d)),
                (lambda P, x: kernels.hnn_forward(P, x, d)))

    def numpy_kernel(self):
        """:meth:`kernel` in NumPy (:mod:`hnnbook.models.npkernels`), on NumPy views, with its own buffers."""
        d, ws, wf = self.dim, npkernels.Workspace(widths(self.net)), npkernels.Workspace(widths(self.net))
        return ((lambda P, G, x, y: npkernels.hnn_loss_and_grad(P, G, x, y, d, ws)),
                (lambda P, x: npkernels.hnn_forward(P, x, d, wf)))

    def widths(self) -> dict[str, list[int]]:
        return {"net": widths(self.net)}
