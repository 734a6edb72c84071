"""A separable Hamiltonian network, Ĥ(q, p) = T̂(p) + V̂(q) (paper §7, future work (a)).

Two scalar tanh networks, one of p and one of q. Its mixed derivative ∂²Ĥ/∂q∂p is zero by
construction, so velocity Verlet is a symplectic integrator of Ĥ: the model declares
``separable = True`` and exposes ``grad_kinetic`` / ``grad_potential`` like a true system.

Parameter matching: each network is d → h → h → h → 1; with h = 45 the pair has 8,552 parameters
at d = 1 (the generic HNN: 8,577, 0.3 % more), the closest width below it
(:func:`matched_width`).
"""

from __future__ import annotations

import torch
from torch import nn

from hnnbook.models import kernels, npkernels
from hnnbook.models.network import autograd_field, tanh_mlp, widths


def matched_width(target: int, dim: int, depth: int = 3) -> int:
    """The largest width h whose two ``dim -> h^depth -> 1`` networks have at most ``target`` parameters."""
    h = 1
    while 2 * _count(dim, h + 1, depth) <= target:
        h += 1
    return h


def _count(dim: int, h: int, depth: int) -> int:
    return (dim * h + h) + (depth - 1) * (h * h + h) + (h + 1)


class SeparableHNN(nn.Module):
    """Ĥ = T̂(p) + V̂(q); ``vector_field = (∇T̂(p), -∇V̂(q))``."""

    kind = "separable_hnn"
    #: the NumPy kernel's revisions, each still runnable (:data:`hnnbook.models.npkernels.KERNEL`)
    kernel_revisions = npkernels.KERNEL
    separable = True
    #: Trained on the central-difference derivative targets (:meth:`hnnbook.data.Dataset.pairs`).
    target = "derivative"

    def __init__(self, dim: int, *, hidden: tuple[int, ...] = (45, 45, 45), generator: torch.Generator):
        super().__init__()
        self.dim = dim
        self.kinetic = tanh_mlp((dim, *hidden, 1), generator)
        self.potential = tanh_mlp((dim, *hidden, 1), generator)
        self._n_kinetic = len(list(self.kinetic.parameters()))

    def _split(self, params):
        return params[:self._n_kinetic], params[self._n_kinetic:]

    def hamiltonian(self, x: torch.Tensor) -> torch.Tensor:
        pt, pv = self._split(list(self.parameters()))
        d = self.dim
        return (kernels.mlp_forward(pt, x[:, d:]) + kernels.mlp_forward(pv, x[:, :d])).squeeze(-1)

    def grad_kinetic(self, p: torch.Tensor) -> torch.Tensor:
        """∇T̂(p)."""
        return kernels.hnn_input_grad(list(self.kinetic.parameters()), p)

    def grad_potential(self, q: torch.Tensor) -> torch.Tensor:
        """∇V̂(q)."""
        return kernels.hnn_input_grad(list(self.potential.parameters()), q)

    def vector_field(self, x: torch.Tensor) -> torch.Tensor:
        pt, pv = self._split(list(self.parameters()))
        return kernels.separable_forward(pt, pv, x, self.dim)

    #: ``model(x)`` is the vector field for every model (the one contract the integrators use); Ĥ is
    #: :meth:`hamiltonian`.
    forward = vector_field

    def vector_field_autograd(self, x: torch.Tensor, *, create_graph: bool = False) -> torch.Tensor:
        """J∇Ĥ(x) by ``torch.autograd.grad`` (the reference the paper describes)."""
        return autograd_field(self.hamiltonian, x, self.dim, create_graph=create_graph)

    def kernel(self):
        """``(loss_and_grad(params, grads, x, y), forward(params, x))`` on the flat parameter list."""
        d, n = self.dim, self._n_kinetic
        return ((lambda P, G, x, y: kernels.separable_loss_and_grad(P[:n], G[:n], P[n:], G[n:], x, y, d)),
                (lambda P, x: kernels.separable_forward(P[:n], P[n:], x, d)))

    def numpy_kernel(self):
        """:meth:`kernel` in NumPy (:mod:`hnnbook.models.npkernels`), on NumPy views, with its own buffers."""
        d, n = self.dim, self._n_kinetic
        W = npkernels.Workspace
        wt, wv, ft, fv = W(widths(self.kinetic)), W(widths(self.potential)), W(widths(self.kinetic)), W(widths(self.potential))
        return ((lambda P, G, x, y: npkernels.separable_loss_and_grad(P[:n], G[:n], P[n:], G[n:], x, y, d, wt, wv)),
                (lambda P, x: npkernels.separable_forward(P[:n], P[n:], x, d, ft, fv)))

    def widths(self) -> dict[str, list[int]]:
        return {"kinetic": widths(self.kinetic), "potential": widths(self.potential)}
