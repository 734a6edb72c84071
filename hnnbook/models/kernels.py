"""Hand-derived loss gradients for the tanh MLP and the HNN: the training hot path.

A plain implementation trains Model B with ``autograd.grad(create_graph=True)`` and a
double backward; on 2 CPU cores at batch 512 that costs ~4 ms a step, most of it framework
overhead and ``torch.tanh`` (which is ~4x slower than ``sigmoid`` in float64 here). These
kernels compute the same loss and the same parameter gradient in closed form with a few
large matrix products into preallocated buffers, and ``tanh(z) = 2σ(2z) - 1`` (absolute error
<= 4e-16). Tests assert they equal autograd's gradient to round-off.

Parameters are held as one flat float64 vector with views in ``nn.Sequential`` layer order
``[W1, b1, W2, b2, ...]`` (``W`` of shape ``(out, in)``), so the optimiser works on one tensor.
The separable HNN's two networks are two such lists, side by side.

Notation (L hidden layers): ``h_0 = x``, ``h_l = tanh(h_{l-1} W_lᵀ + b_l)``,
``d_l = 1 - h_l²``. MLP output ``h_L W_{L+1}ᵀ + b_{L+1}``. HNN input gradient by the reverse
pass ``a_L = w_{L+1}``, ``s_l = a_l ⊙ d_l``, ``a_{l-1} = s_l W_l``, ``∇Ĥ = a_0``; its field is
``(∂Ĥ/∂p, -∂Ĥ/∂q)``. Loss: ``mean_b ||f(x_b) - y_b||²`` (paper §3.2).
"""

from __future__ import annotations

import torch


def tanh(z: torch.Tensor) -> torch.Tensor:
    """tanh via the logistic function, ``2σ(2z) - 1``; differentiable by autograd too."""
    s = torch.sigmoid(2.0 * z)
    if s.requires_grad:
        return 2.0 * s - 1.0
    return s.mul_(2.0).sub_(1.0)


def views(flat: torch.Tensor, shape_list) -> list[torch.Tensor]:
    """Views into ``flat`` with the given parameter shapes ``[(out, in), (out,), ...]``."""
    out, i = [], 0
    for s in shape_list:
        n = 1
        for k in s:
            n *= k
        out.append(flat[i:i + n].view(s))
        i += n
    if i != flat.numel():
        raise ValueError(f"flat has {flat.numel()} entries, the shapes need {i}")
    return out


def _hidden(params, x):
    hs = [x]
    for l in range(0, len(params) - 2, 2):
        hs.append(tanh(torch.addmm(params[l + 1], hs[-1], params[l].T)))
    return hs


def mlp_forward(params: list[torch.Tensor], x: torch.Tensor) -> torch.Tensor:
    """Model A's field ``f(x)``, shape ``(batch, out)``."""
    h = _hidden(params, x)[-1]
    return torch.addmm(params[-1], h, params[-2].T)


def hnn_input_grad(params: list[torch.Tensor], x: torch.Tensor) -> torch.Tensor:
    """``∇Ĥ(x)``, shape ``(batch, in)``, by the explicit reverse pass."""
    hs = _hidden(params, x)
    a = params[-2]
    for l in range(len(hs) - 1, 0, -1):
        a = (a * (1.0 - hs[l] * hs[l])) @ params[2 * (l - 1)]
    return a


def apply_j(g: torch.Tensor, dim: int) -> torch.Tensor:
    """``J∇H = (∂H/∂p, -∂H/∂q)`` from ``∇H = (∂H/∂q, ∂H/∂p)`` on the last axis."""
    return torch.cat([g[..., dim:], -g[..., :dim]], dim=-1)


def hnn_forward(params: list[torch.Tensor], x: torch.Tensor, dim: int) -> torch.Tensor:
    """Model B's field ``J∇Ĥ(x) = (∂Ĥ/∂p, -∂Ĥ/∂q)``."""
    return apply_j(hnn_input_grad(params, x), dim)


def mlp_loss_and_grad(params, grads, x, y) -> torch.Tensor:
    """Loss of Model A on ``(x, y)`` (a 0-dim tensor); writes ``∂loss/∂θ`` into ``grads`` (same layout)."""
    hs = _hidden(params, x)
    n_lin = len(params) // 2
    r = torch.addmm(params[-1], hs[-1], params[-2].T).sub_(y)
    loss = torch.einsum("ij,ij->", r, r) / x.shape[0]
    dz = r.mul_(2.0 / x.shape[0])
    for k in range(n_lin - 1, -1, -1):
        torch.mm(dz.T, hs[k], out=grads[2 * k])
        torch.sum(dz, 0, out=grads[2 * k + 1])
        if k > 0:
            h = hs[k]
            dz = (dz @ params[2 * k]).mul_(1.0 - h * h)
    return loss


def grad_pass(params, x):
    """Forward and reverse pass of a scalar tanh network: ``∇N(x)`` and the tape for :func:`grad_backward`."""
    hs = _hidden(params, x)
    n_hidden = len(hs) - 1
    ds = [None] + [1.0 - h * h for h in hs[1:]]
    # reverse pass: a_L = w_{L+1}; s_l = a_l ⊙ d_l; a_{l-1} = s_l W_l
    a = [None] * (n_hidden + 1)
    s = [None] * (n_hidden + 1)
    a[n_hidden] = params[-2]
    for l in range(n_hidden, 0, -1):
        s[l] = a[l] * ds[l]
        a[l - 1] = s[l] @ params[2 * (l - 1)]
    return a[0], (hs, ds, a, s)


def grad_backward(params, grads, tape, da) -> None:
    """Given ``da = ∂loss/∂(∇N)``, write ``∂loss/∂θ`` into ``grads`` (same layout as ``params``)."""
    hs, ds, a, s = tape
    n_hidden = len(hs) - 1
    dh = [None] * (n_hidden + 1)  # reverse-pass contributions to ∂loss/∂h_l
    for l in range(1, n_hidden + 1):
        w = params[2 * (l - 1)]
        torch.mm(s[l].T, da, out=grads[2 * (l - 1)])  # a_{l-1} = s_l W_l
        dsl = da @ w.T
        dh[l] = (dsl * a[l]).mul_(-2.0).mul_(hs[l])  # through d_l = 1 - h_l²
        if l < n_hidden:
            da = dsl.mul_(ds[l])
        else:
            torch.sum(dsl.mul_(ds[l]), 0, keepdim=True, out=grads[-2])  # a_L = w_{L+1}
    grads[-1].zero_()  # the output bias does not enter the gradient
    # forward pass: h_l = tanh(h_{l-1} W_lᵀ + b_l)
    dz = dh[n_hidden].mul_(ds[n_hidden])
    for l in range(n_hidden, 0, -1):
        grads[2 * (l - 1)].addmm_(dz.T, hs[l - 1])
        torch.sum(dz, 0, out=grads[2 * l - 1])
        if l > 1:
            dz = (dz @ params[2 * (l - 1)]).add_(dh[l - 1]).mul_(ds[l - 1])


def hnn_loss_and_grad(params, grads, x, y, dim: int) -> torch.Tensor:
    """Loss of Model B on ``(x, y)`` (a 0-dim tensor); writes ``∂loss/∂θ`` into ``grads`` (same layout)."""
    g, tape = grad_pass(params, x)
    r = apply_j(g, dim).sub_(y)
    loss = torch.einsum("ij,ij->", r, r) / x.shape[0]
    r.mul_(2.0 / x.shape[0])
    grad_backward(params, grads, tape, torch.cat([-r[:, dim:], r[:, :dim]], dim=1))
    return loss


def separable_forward(params_t, params_v, x, dim: int) -> torch.Tensor:
    """Field of Ĥ = T̂(p) + V̂(q): ``(∇T̂(p), -∇V̂(q))``."""
    return torch.cat([hnn_input_grad(params_t, x[:, dim:]), -hnn_input_grad(params_v, x[:, :dim])], dim=1)


def separable_loss_and_grad(params_t, grads_t, params_v, grads_v, x, y, dim: int) -> torch.Tensor:
    """Loss of the separable HNN; the two networks' gradients are independent."""
    g_t, tape_t = grad_pass(params_t, x[:, dim:].contiguous())
    g_v, tape_v = grad_pass(params_v, x[:, :dim].contiguous())
    r_q = g_t - y[:, :dim]
    r_p = g_v.neg().sub_(y[:, dim:])
    loss = (torch.einsum("ij,ij->", r_q, r_q) + torch.einsum("ij,ij->", r_p, r_p)) / x.shape[0]
    c = 2.0 / x.shape[0]
    grad_backward(params_t, grads_t, tape_t, r_q.mul_(c))
    grad_backward(params_v, grads_v, tape_v, r_p.mul_(-c))
    return loss


def adam_(theta, grad, m, v, step: int, lr: float, beta1: float, beta2: float, eps: float) -> None:
    """One ``torch.optim.Adam`` update (no weight decay, no amsgrad) of the flat ``theta`` in
    place, in torch's order of operations (the NumPy engine's twin is :func:`npkernels.adam`)."""
    m.lerp_(grad, 1 - beta1)
    v.mul_(beta2).addcmul_(grad, grad, value=1 - beta2)
    denom = (v.sqrt() / ((1 - beta2 ** step) ** 0.5)).add_(eps)
    theta.addcdiv_(m, denom, value=-lr / (1 - beta1 ** step))
