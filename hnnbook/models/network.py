"""The tanh multilayer perceptron both models are built from.

Initialisation matches ``torch.nn.Linear``'s default (weights and biases from
U(-1/sqrt(fan_in), 1/sqrt(fan_in))) but draws from an explicit generator, so the seed comes
from the config and never from global state.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from hnnbook.models import kernels


def tanh_mlp(sizes: tuple[int, ...], generator: torch.Generator) -> nn.Sequential:
    """``Linear -> Tanh -> ... -> Linear`` with layer sizes ``sizes``, float64.

    The ``nn.Sequential`` fixes the state_dict layout (a user can load it without hnnbook);
    the models evaluate it through :mod:`hnnbook.models.kernels`: the same function, faster.

    Args:
        sizes: ``(in, hidden..., out)``, e.g. ``(2, 64, 64, 64, 1)``.
        generator: the initialisation generator.
    """
    layers: list[nn.Module] = []
    for i, (n_in, n_out) in enumerate(zip(sizes[:-1], sizes[1:], strict=False)):
        lin = nn.Linear(n_in, n_out, dtype=torch.float64)
        bound = 1.0 / math.sqrt(n_in)
        with torch.no_grad():
            lin.weight.uniform_(-bound, bound, generator=generator)
            lin.bias.uniform_(-bound, bound, generator=generator)
        layers.append(lin)
        if i < len(sizes) - 2:
            layers.append(nn.Tanh())
    return nn.Sequential(*layers)


def linears(net: nn.Sequential) -> list[nn.Linear]:
    """The ``Linear`` layers of ``net`` in order."""
    return [m for m in net if isinstance(m, nn.Linear)]


def widths(net: nn.Sequential) -> list[int]:
    """Layer sizes ``[in, hidden..., out]`` of ``net``."""
    lins = linears(net)
    return [lins[0].in_features] + [m.out_features for m in lins]


def count_parameters(model: nn.Module) -> int:
    """Number of trainable scalars."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)


def autograd_field(hamiltonian, x: torch.Tensor, dim: int, *, create_graph: bool = False) -> torch.Tensor:
    """J∇H(x) = (∂H/∂p, -∂H/∂q) of a scalar ``hamiltonian`` by ``torch.autograd.grad``: the
    reference the paper describes, which the models' closed-form fields are tested against."""
    with torch.enable_grad():
        x = x.detach().requires_grad_(True)
        (g,) = torch.autograd.grad(hamiltonian(x).sum(), x, create_graph=create_graph)
    return kernels.apply_j(g, dim)
