"""The learned dynamics compared in the book.

Contract: every model is a ``torch.nn.Module`` in float64 with ``vector_field(x) -> dx/dt`` (also ``model(x)``)
on ``(batch, 2*dim)`` tensors (the one contract the integrators use), ``separable``,
``kernel()`` (its closed-form loss gradient and field on a flat parameter list, in torch) and
``numpy_kernel()`` (the same in NumPy: the CPU training path), ``widths()`` (each part's sizes, ``dict[str, list[int]]``: ``{"net": [in, hidden..., out]}`` for a layered net, ``kinetic``/``potential`` for the separable HNN's two, the SympNets' ``module_widths`` or ``sublayer_counts``), and a ``state_dict`` whose tensors are those of plain
``nn.Sequential`` stacks of ``Linear``/``Tanh`` layers (keys ``net.0.weight``, ``net.0.bias``,
``net.2.weight``, ... in layer order; ``kinetic.*`` and ``potential.*`` for the separable
HNN), so a stored model loads without hnnbook.

The baselines the paper names (§7 (ii)) keep the contract where they can: the LNN is a field
like the others; a SympNet is a *map* (``is_map``): ``model(x)`` and ``flow_map(x)`` are its state
one step Δt later, its ``vector_field`` refuses, and it is rolled out by
:data:`hnnbook.integrators.LEARNED_MAP`. Every model declares the pairs it trains on
(``target``: ``"step"`` for a map, the central-difference ``"derivative"`` for the rest). The
SympNets and the LNN train through closed forms (:mod:`npsympnet`, :mod:`nplasympnet`, :mod:`nplnn`), the LNN's
Euler–Lagrange solve through autograd (:mod:`hnnbook.models.autodiff`). A kernel rewritten within
round-off carries a revision (:func:`kernel_revision`), recorded with each model trained by it;
the rollouts' NumPy field carries one of its own, recorded with each result
(:data:`hnnbook.models.inference.REVISION`).

Paper: §3.2 (Model A = MLP, Model B = HNN).
"""

from __future__ import annotations

import importlib

import torch

from hnnbook import kinds
from hnnbook.config import ModelConfig
from hnnbook.models.hnn import HNN
from hnnbook.models.inference import FastField, fast
from hnnbook.models.lnn import LNN
from hnnbook.models.mlp import MLP
from hnnbook.models.network import count_parameters, widths
from hnnbook.models.separable import SeparableHNN, matched_width
from hnnbook.models.sympnet import GSympNet, LASympNet

__all__ = ["MLP", "HNN", "SeparableHNN", "LNN", "GSympNet", "LASympNet", "FastField", "fast", "build", "count_parameters", "model_class", "kernel_revision", "replayable", "revision_change", "matched_width", "widths"]


def kernel_revision(model) -> int:
    """The revision of ``model``'s NumPy training kernel that runs now (a class or an instance):
    for a kind whose kernel keeps its older revisions runnable (``kernel_revisions``, a
    :class:`hnnbook.models.revisions.Revisions`: the MLP-shaped kinds) the one in force there; else
    its class's ``kernel_revision`` (1 where it was never revised). A rewrite that moves a kernel's
    arithmetic only within round-off (another order of the same sums, another ``tanh``) bumps it;
    one that moves it further bumps :data:`hnnbook.store.NUMERICS`. The sidecar records it."""
    runnable = getattr(model, "kernel_revisions", None)
    return runnable.current() if runnable is not None else int(getattr(model, "kernel_revision", 1))


def replayable(meta: dict, model) -> int | None:
    """The kernel revision a NumPy-engine sidecar ``meta`` records where ``model``'s kernel (a
    class or an instance) can still run it, so a retraining runs at it
    (``model.kernel_revisions.at``) and keeps the bit promise; None otherwise."""
    runnable = getattr(model, "kernel_revisions", None)
    then = meta.get("kernel_revision", 1)
    if meta.get("engine", "numpy") != "numpy" or runnable is None or then not in runnable.ways:
        return None
    return then


def revision_change(meta: dict, model) -> tuple[int, int] | None:
    """``(recorded, current)`` kernel revisions where a sidecar's ``meta`` of the NumPy engine
    records another revision of ``model``'s kernel (a class or an instance) than the current one
    (a sidecar written before revisions were recorded: revision 1) and that revision can no longer
    run (:func:`replayable`): a retraining then agrees with it to round-off, not bits. None where
    they agree, where the recorded revision is replayable, or where the model was trained by another
    engine, whose kernels carry no revision."""
    if meta.get("engine", "numpy") != "numpy" or replayable(meta, model) is not None:
        return None
    then, now = meta.get("kernel_revision", 1), kernel_revision(model)
    return None if then == now else (then, now)


def model_class(kind: str) -> type:
    """The class of the registered model kind ``kind`` (its :attr:`hnnbook.kinds.Kind.cls`).

    Raises:
        ValueError: ``kind`` is not registered, naming the kinds that are.
    """
    module, name = kinds.get(kind).cls.split(":")
    return getattr(importlib.import_module(module), name)


def build(cfg: ModelConfig, dim: int, *, generator: torch.Generator | None = None,
          dt: float | None = None) -> torch.nn.Module:
    """A freshly initialised model for a system with ``dim`` degrees of freedom.

    Args:
        cfg: the architecture.
        dim: degrees of freedom (state size is ``2*dim``).
        generator: seeds the initialisation (never the global RNG); ``None``: zeros-free
            deterministic default seed 0.
        dt: the data's step; a SympNet learns the map of that step and needs it.
    """
    if generator is None:
        generator = torch.Generator().manual_seed(0)
    cls = model_class(cfg.kind)
    extra = {"guard": cfg.guard} if cfg.guard is not None else {}
    if getattr(cls, "is_map", False):
        extra["dt"] = dt
    return cls(dim, **{kinds.get(cfg.kind).sizes: cfg.sizes}, generator=generator, **extra)
