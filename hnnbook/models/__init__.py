"""The learned dynamics compared in the book.

Contract: every model is a ``torch.nn.Module`` in float64 with ``vector_field(x) -> dx/dt`` (also ``model(x)``)
on ``(batch, 2*dim)`` tensors (the one contract the integrators use), ``separable``,
``kernel()`` (its closed-form loss gradient and field on a flat parameter list, in torch) and
``numpy_kernel()`` (the same in NumPy: the CPU training path), ``widths()``, and a ``state_dict`` whose tensors are those of plain
``nn.Sequential`` stacks of ``Linear``/``Tanh`` layers (keys ``net.0.weight``, ``net.0.bias``,
``net.2.weight``, ... in layer order; ``kinetic.*`` and ``potential.*`` for the separable
HNN), so a stored model loads without hnnbook.

Paper: §3.2 (Model A = MLP, Model B = HNN).
"""

from __future__ import annotations

import torch

from hnnbook.config import ModelConfig
from hnnbook.models.hnn import HNN
from hnnbook.models.inference import FastField, fast
from hnnbook.models.mlp import MLP
from hnnbook.models.network import count_parameters, widths
from hnnbook.models.separable import SeparableHNN, matched_width

__all__ = ["MLP", "HNN", "SeparableHNN", "FastField", "fast", "build", "count_parameters", "matched_width", "widths"]


def build(cfg: ModelConfig, dim: int, *, generator: torch.Generator | None = None) -> torch.nn.Module:
    """A freshly initialised model for a system with ``dim`` degrees of freedom.

    Args:
        cfg: the architecture.
        dim: degrees of freedom (state size is ``2*dim``).
        generator: seeds the initialisation (never the global RNG); ``None``: zeros-free
            deterministic default seed 0.
    """
    if generator is None:
        generator = torch.Generator().manual_seed(0)
    cls = {"mlp": MLP, "hnn": HNN, "separable_hnn": SeparableHNN}[cfg.kind]
    return cls(dim, hidden=cfg.hidden, generator=generator)
