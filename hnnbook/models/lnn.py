"""A Lagrangian neural network (Cranmer, Greydanus, Hoyer, Battaglia, Spergel & Ho 2020):
a network L̂(q, q̇) whose accelerations come from the Euler–Lagrange equations (paper §7,
limitation (ii)).

    d/dt ∂L/∂q̇ = ∂L/∂q   ⇒   M q̈ = ∂L/∂q − C q̇,   M = ∂²L/∂q̇², C_jk = ∂²L/∂q̇_j ∂q_k.

The state is ``(q, q̇)``. On the book's pendulum and Kepler problems (unit mass) q̇ = p, so the
data's ``(q, p)`` states and central-difference targets are the LNN's own, unchanged; a system
whose momenta are not its velocities (the double pendulum) would need the Legendre map first,
and the book does not train an LNN there.

The gradient and the two Hessian blocks of the tanh network are propagated forward through its
layers in closed form (first and second input derivatives of every unit), so a field costs one
pass and training one backward pass, never a double or triple backward;
:func:`lagrangian_field` is the autograd reference (``torch.func``) it is tested against, and
that reference on the true Lagrangian gives the true field.

A singular M (a network whose L̂ is not convex in q̇ somewhere) has no Euler–Lagrange solution.
The guard g (our choice, :attr:`hnnbook.config.ModelConfig.guard`; Cranmer et al. use a
pseudo-inverse and a tuned initialisation): where every eigenvalue of M has ``|λ| >= g`` the
solve is exact, ``q̈ = M⁻¹ rhs``; elsewhere ``q̈ = V diag(λ / max(λ², g²)) Vᵀ rhs``: continuous
in M, exact in the well-conditioned directions and bounded by ``|rhs| / g`` (at one degree of
freedom, ``M rhs / max(M², g²)``). The choice cuts both ways, and ``tools/lnn_guard.py``
measures it: a network at PyTorch's default initialisation has ``|M|`` of order 1e-2 or less,
so a guard far below that lets the first accelerations explode and training does not recover;
a guard above the M the network settles at lets it fit the data through the fallback, which is
an unconstrained function of (q, q̇) and not an Euler–Lagrange model (the book's first LNNs,
trained with g = 0.1, did: along their rollouts the guard was active everywhere). The default
g = 0.01 trains and stays silent; :func:`guarded` measures where it acts, and chapter 15 checks it
along every rollout.
"""

from __future__ import annotations

import torch
from torch import nn

from hnnbook.models import autodiff, npeuler, nplnn
from hnnbook.models.network import tanh_mlp, widths


def euler_lagrange(grad: torch.Tensor, hess_v: torch.Tensor, x: torch.Tensor, dim: int,
                   guard: float) -> torch.Tensor:
    """The field ``(q̇, q̈)`` from ∂L/∂(q, q̇) ``(B, 2d)`` and ∂²L/∂q̇∂(q, q̇) ``(B, d, 2d)``, with the
    guarded solve of the module docstring (``guard`` = g; 0 solves exactly everywhere)."""
    g = guard
    v = x[:, dim:]
    M, C = hess_v[:, :, dim:], hess_v[:, :, :dim]
    rhs = grad[:, :dim] - torch.einsum("bjk,bk->bj", C, v)
    if dim == 1:
        m = M[:, 0, 0]
        acc = (m * rhs[:, 0] / torch.clamp(m * m, min=g * g)).unsqueeze(1)
    else:
        with torch.no_grad():
            ok = torch.linalg.eigvalsh(M).abs().min(1).values >= g
        # stand-ins where a branch is not taken, so neither branch meets a singular or degenerate matrix
        eye = torch.eye(dim, dtype=x.dtype, device=x.device).expand_as(M)
        spread = torch.diag(torch.arange(1.0, dim + 1.0, dtype=x.dtype, device=x.device)).expand_as(M)
        solved = torch.linalg.solve(torch.where(ok[:, None, None], M, eye), rhs)
        lam, V = torch.linalg.eigh(torch.where(ok[:, None, None], spread, M))
        inv = lam / torch.clamp(lam * lam, min=g * g)
        clamped = torch.einsum("bjk,bk->bj", V, inv * torch.einsum("bkj,bk->bj", V, rhs))
        acc = torch.where(ok[:, None], solved, clamped)
    return torch.cat([v, acc], dim=1)


def tanh_lagrangian_derivatives(params, x: torch.Tensor, dim: int) -> tuple[torch.Tensor, torch.Tensor]:
    """∂L̂/∂x ``(B, 2d)`` and ∂²L̂/∂q̇∂x ``(B, d, 2d)`` of the tanh network ``params = [W1, b1, ...]``
    (scalar output), by forward propagation of each unit's first derivatives J ``(n, B, 2d)`` and
    second derivatives T ``(n, B, d, 2d)`` with respect to (q̇, x). Unit-major, so every layer's
    propagation is one matrix product ``W @ J`` over the whole batch."""
    Ws, bs = params[0::2], params[1::2]
    B = x.shape[0]
    W = Ws[0]
    s = autodiff.tanh(autodiff.matmul(W, x.T) + bs[0][:, None])                   # (n, B)
    s1 = 1.0 - s * s
    J = s1[:, :, None] * W[:, None, :]
    T = (-2.0 * s * s1)[:, :, None, None] * (W[:, None, dim:, None] * W[:, None, None, :])
    for W, b in zip(Ws[1:-1], bs[1:-1], strict=True):
        m = W.shape[1]
        s = autodiff.tanh(autodiff.matmul(W, s) + b[:, None])
        s1 = 1.0 - s * s
        Ja = autodiff.matmul(W, J.reshape(m, -1)).reshape(-1, B, 2 * dim)
        Ta = autodiff.matmul(W, T.reshape(m, -1)).reshape(-1, B, dim, 2 * dim)
        J = s1[:, :, None] * Ja
        T = (-2.0 * s * s1)[:, :, None, None] * (Ja[:, :, dim:, None] * Ja[:, :, None, :]) + s1[:, :, None, None] * Ta
    w = Ws[-1]                                                    # (1, n)
    m = w.shape[1]
    grad = autodiff.matmul(w, J.reshape(m, -1)).reshape(B, 2 * dim)
    hess_v = autodiff.matmul(w, T.reshape(m, -1)).reshape(B, dim, 2 * dim)
    return grad, hess_v


def lnn_field(params, x: torch.Tensor, dim: int, guard: float) -> torch.Tensor:
    """The Euler–Lagrange field of the tanh network L̂ in closed form."""
    return euler_lagrange(*tanh_lagrangian_derivatives(params, x, dim), x, dim, guard)


def lagrangian_field(lagrangian, x: torch.Tensor, dim: int, guard: float) -> torch.Tensor:
    """The Euler–Lagrange field of any scalar ``lagrangian(x)`` (one state, ``(2d,)`` -> scalar) by
    ``torch.func`` (the reference; on the true Lagrangian it is the true field)."""
    from torch.func import grad, hessian, vmap

    g = vmap(grad(lagrangian))(x)
    h = vmap(hessian(lagrangian))(x)[:, dim:, :]
    return euler_lagrange(g, h, x, dim, guard)


def guarded(model, x: torch.Tensor, block: int = 4096) -> tuple[torch.Tensor, torch.Tensor]:
    """Where the guard of :func:`euler_lagrange` is active for ``model`` at the states ``x``: the
    smallest |eigenvalue| of ∂²L̂/∂q̇² below ``model.guard`` (there the field is not the
    Euler–Lagrange solution). Returns ``(bool (B,), min |eigenvalue| (B,))``."""
    out = []
    with torch.no_grad():
        for i in range(0, x.shape[0], block):
            _, h = tanh_lagrangian_derivatives(list(model.net.parameters()), x[i:i + block], model.dim)
            out.append(torch.linalg.eigvalsh(h[:, :, model.dim:]).abs().min(1).values)
    low = torch.cat(out)
    return low < model.guard, low


class LNN(nn.Module):
    """L̂_θ: R^{2d} -> R of ``(q, q̇)``; ``vector_field = (q̇, q̈)`` by Euler–Lagrange; the HNN's
    architecture, so 8,577 parameters at d = 1 with 64³ hidden units."""

    kind = "lnn"
    separable = False
    #: 2: the NumPy kernel's tanh built from NumPy's vectorised exp (``np.tanh`` is scalar
    #: without AVX-512; :mod:`hnnbook.models.nplnn`); 3: tanh one compiled pass with its own exp
    #: (:mod:`hnnbook.models.nptanh`; NumPy's exp is scalar without AVX-512 too); 4: the derivatives
    #: forward over reverse, 6 (1 + d) product columns a layer against 3 (1 + 2d + 2d²); 5: at
    #: d = 1 the Euler–Lagrange solve, the loss and their gradient in one compiled pass
    #: (:func:`hnnbook.models.npeuler.el1_loss`) instead of torch's autograd; d > 1 as 4; 6: the
    #: same at d > 1, the guard's eigendecompositions by Jacobi rotations
    #: (:func:`hnnbook.models.npeuler.eln_loss`); d = 1 as 5.
    kernel_revision = 6
    #: Trained on the central-difference derivative targets, like the MLP and the HNN.
    target = "derivative"

    def __init__(self, dim: int, *, hidden: tuple[int, ...] = (64, 64, 64), generator: torch.Generator,
                 guard: float):
        super().__init__()
        if not guard >= 0:
            raise ValueError(f"guard={guard!r} is invalid for an lnn: allowed a number >= 0")
        self.dim, self.guard = dim, float(guard)
        self.net = tanh_mlp((2 * dim, *hidden, 1), generator)

    def lagrangian(self, x: torch.Tensor) -> torch.Tensor:
        """L̂(x), shape ``(batch,)``."""
        return self.net(x).squeeze(-1)

    def vector_field(self, x: torch.Tensor) -> torch.Tensor:
        return lnn_field(list(self.net.parameters()), x, self.dim, self.guard)

    forward = vector_field

    def vector_field_autograd(self, x: torch.Tensor) -> torch.Tensor:
        """The field by :func:`lagrangian_field` on this network (the reference)."""
        return lagrangian_field(lambda z: self.net(z.unsqueeze(0)).squeeze(), x, self.dim, self.guard)

    def _predict(self, params, x):
        return lnn_field(params, x, self.dim, self.guard)

    def _predict_numpy(self, params, x, ws=None):
        return euler_lagrange(*nplnn.LagrangianDerivatives.apply(x, self.dim, ws, *params), x, self.dim, self.guard)

    def kernel(self):
        return autodiff.torch_kernel(self._predict)

    def numpy_kernel(self):
        """The CPU training path: the derivatives and their gradient in closed form
        (:mod:`hnnbook.models.nplnn`), and the Euler–Lagrange solve with its gradient too
        (:func:`hnnbook.models.npeuler.loss_and_grad`): no autograd."""
        ws = nplnn.Workspace()  # the kernel's arrays, made once for the training
        _, forward = autodiff.numpy_kernel(lambda params, x: self._predict_numpy(params, x, ws))
        return (lambda P, G, x, y: npeuler.loss_and_grad(P, G, x, y, self.guard, ws)), forward

    def widths(self) -> dict[str, list[int]]:
        return {"net": widths(self.net)}
