"""The plain reference implementation: what a straightforward PyTorch port of the paper does.

``nn.Sequential`` with ``nn.Tanh``, the HNN field by ``torch.autograd.grad(create_graph=True)``
(the one autograd oracle, :func:`hnnbook.models.network.autograd_field`)
and ``torch.optim.Adam``. It is the oracle the tests compare the fast path against and the
baseline every benchmark ratio is measured against, in the same process. It is never used to
produce the book's results.
"""

from __future__ import annotations

import copy

import torch
from torch import nn

from hnnbook.models.network import autograd_field, tanh_mlp


def plain_network(sizes: tuple[int, ...], generator: torch.Generator) -> nn.Sequential:
    """The same network and initialisation as :func:`hnnbook.models.network.tanh_mlp`."""
    return tanh_mlp(sizes, generator)


def plain_field(kind: str, net: nn.Sequential, x: torch.Tensor, *, create_graph: bool) -> torch.Tensor:
    """The model's vector field the plain way (MLP: ``net(x)``; HNN: autograd J∇Ĥ; the second-order
    and Newtonian nets: ``(p, net(x))`` and ``(p, net(q))``)."""
    if kind == "mlp":
        return net(x)
    d = x.shape[-1] // 2
    if kind in ("second_order", "newtonian"):
        return torch.cat([x[..., d:], net(x if kind == "second_order" else x[..., :d])], dim=-1)
    return autograd_field(net, x, x.shape[-1] // 2, create_graph=create_graph)


def plain_train_step(kind: str, net: nn.Sequential, opt: torch.optim.Optimizer, x, y) -> float:
    """One Adam step on the MSE loss; returns the loss."""
    opt.zero_grad(set_to_none=True)
    loss = ((plain_field(kind, net, x, create_graph=True) - y) ** 2).sum(-1).mean()
    loss.backward()
    opt.step()
    return float(loss.detach())


def plain_train(kind: str, sizes, x, y, *, epochs: int, batch_size: int, seed: int, lr: float = 1e-3,
                val=None):
    """The paper's loop, plainly: returns the final network. With ``val = (x_val, y_val)`` it also
    evaluates the validation MSE after every epoch and keeps the best network's weights, as the
    protocol does (paper §3.3): what a plain implementation of the whole protocol pays."""
    gen = torch.Generator().manual_seed(seed)
    net = plain_network(tuple(sizes), gen)
    opt = torch.optim.Adam(net.parameters(), lr=lr, betas=(0.9, 0.999), eps=1e-8)
    best_val, best = float("inf"), None
    for _ in range(epochs):
        perm = torch.randperm(x.shape[0], generator=gen)
        for i in range(0, x.shape[0], batch_size):
            idx = perm[i:i + batch_size]
            plain_train_step(kind, net, opt, x[idx], y[idx])
        if val is not None:
            with torch.no_grad():
                loss = float(((plain_field(kind, net, val[0], create_graph=False) - val[1]) ** 2).sum(-1).mean())
            if loss < best_val:
                best_val, best = loss, copy.deepcopy(net.state_dict())
    if best is not None:
        net.load_state_dict(best)
    return net


def plain_lnn_field(net: nn.Sequential, x: torch.Tensor) -> torch.Tensor:
    """The Lagrangian network's field the plain way (Cranmer et al.'s recipe in torch): the gradient
    and Hessian of ``net`` per state by ``torch.func``, then the Euler–Lagrange solve by a
    pseudo-inverse."""
    from torch.func import grad, hessian, vmap

    d = x.shape[-1] // 2

    def lag(z):
        return net(z.unsqueeze(0)).squeeze()

    g, h = vmap(grad(lag))(x), vmap(hessian(lag))(x)
    M, C = h[:, d:, d:], h[:, d:, :d]
    rhs = g[:, :d] - torch.einsum("bjk,bk->bj", C, x[:, d:])
    return torch.cat([x[:, d:], torch.einsum("bjk,bk->bj", torch.linalg.pinv(M), rhs)], dim=1)


def plain_sympnet_map(kind: str, params, x: torch.Tensor, sizes: tuple[int, ...]) -> torch.Tensor:
    """A SympNet's map with plain torch operations (``torch.tanh``, ``@``), the parameters in the
    order of :mod:`hnnbook.models.sympnet`: what a straightforward port of Jin et al. computes."""
    d = x.shape[-1] // 2
    q, p = x[:, :d], x[:, d:]
    if kind == "g_sympnet":
        for i in range(len(sizes)):
            K, a, b = params[3 * i:3 * i + 3]
            if i % 2 == 0:
                p = p + (torch.tanh(q @ K.T + b) * a) @ K
            else:
                q = q + (torch.tanh(p @ K.T + b) * a) @ K
        return torch.cat([q, p], 1)
    i = 0
    for layer, m in enumerate((*sizes, sizes[-1])):
        for j in range(m):
            S = params[i + j] + params[i + j].T
            if j % 2 == 0:
                p = p + q @ S
            else:
                q = q + p @ S
        q, p = q + params[i + m], p + params[i + m + 1]
        i += m + 2
        if layer < len(sizes):
            a = params[i]
            if layer % 2 == 0:
                p = p + torch.tanh(q) * a
            else:
                q = q + torch.tanh(p) * a
            i += 1
    return torch.cat([q, p], 1)
