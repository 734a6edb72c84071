"""Model kinds, declared once: what a kind is called and how it is drawn, how it is rolled out,
which config field holds its sizes, how it is described in words, and where its class lives.

A model kind is its class (a module under ``hnnbook/models/``, with the contract of
:mod:`hnnbook.models`) and one :class:`Kind` record registered here. Everything else reads the
record: config validation (:data:`hnnbook.config.MODEL_KINDS` is the registry's names), the display
names and styles (:mod:`hnnbook.names`), the class a config builds (:func:`hnnbook.models.build`),
the NumPy inference path (:func:`hnnbook.models.fast`) and the chapters' architecture prose. The
golden values of ``tests/test_numerics.py`` cover every registered kind, so a new one fails there
until its values are written.

This module imports nothing of the package but :mod:`hnnbook.catalog` (the config, near the bottom of the
import graph, reads it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from hnnbook.catalog import Catalog

#: The LNN's singular-Hessian guard when a config names none (our choice, measured by
#: ``tools/lnn_guard.py``: the largest guard that training leaves silent).
LNN_GUARD = 0.01
#: The :class:`hnnbook.config.ModelConfig` fields that hold a kind's sizes, and what each lists: one
#: name per meaning (a kind's record names its field; a store key keeps them all under ``hidden``).
SIZE_FIELDS = {"hidden": "layer widths", "module_widths": "module widths",
               "sublayer_counts": "sublayer counts"}
ROLLOUTS = ("RK4", "its learned map")


def _layers(out: Callable[[int], int]) -> Callable[[tuple, int], str]:
    return lambda hidden, dim: f"{2 * dim}→{'→'.join(map(str, hidden))}→{out(dim)}"


@dataclass(frozen=True)
class Kind:
    """One model kind.

    Attributes:
        name: its identifier in configs and store keys (``"hnn"``).
        label: its short name in tables and titles (``"HNN"``).
        run_label: the legend label of its run under the matched integrator (``"Model B (HNN)"``).
        color, ls, marker: how its run is drawn (:class:`hnnbook.names.Style`).
        cls: where its class lives, ``"module:Class"`` (imported when a model is built).
        sizes: the ``ModelConfig`` field that holds its sizes, one of :data:`SIZE_FIELDS`.
        describe: its architecture in words from ``(sizes, dim)`` (``"2→64→64→64→1"``).
        rollout: how it is rolled out, one of :data:`ROLLOUTS` (a map's own step, or the matched RK4).
        numpy_field: it has a closed-form NumPy inference field (:class:`hnnbook.models.FastField`).
        numpy_map: it is a map with a NumPy map (the model's ``numpy_map()``), which rollouts use
            from inference revision 4 on (:class:`hnnbook.models.inference.FastMap`).
        guard: its default singular-Hessian guard (an LNN's), None for a kind without one.
        default_sizes: its sizes when a config names none.
    """

    name: str
    label: str
    run_label: str
    color: str
    ls: str | tuple
    marker: str
    cls: str
    sizes: str
    describe: Callable[[tuple, int], str]
    rollout: str = "RK4"
    numpy_field: bool = False
    numpy_map: bool = False
    guard: float | None = None
    default_sizes: tuple[int, ...] = (64, 64, 64)

    def __post_init__(self):
        if self.sizes not in SIZE_FIELDS:
            raise ValueError(f"Kind.sizes={self.sizes!r} is invalid: allowed one of {tuple(SIZE_FIELDS)}")
        if self.rollout not in ROLLOUTS:
            raise ValueError(f"Kind.rollout={self.rollout!r} is invalid: allowed one of {ROLLOUTS}")
        if ":" not in self.cls:
            raise ValueError(f"Kind.cls={self.cls!r} is invalid: allowed 'module:Class'")


#: Every registered kind by name, in the order of registration (the book's order).
KINDS: Catalog = Catalog("kind")


def register(kind: Kind) -> Kind:
    """Add ``kind`` to :data:`KINDS` and return it.

    Raises:
        ValueError: another kind holds its name.
    """
    return KINDS.add(kind.name, kind, "Kind")


def get(name: str) -> Kind:
    """The kind called ``name``.

    Raises:
        ValueError: naming the registered kinds.
    """
    return KINDS.find(name)


register(Kind("mlp", "MLP", "Model A (MLP)", "#D55E00", "--", "s", "hnnbook.models.mlp:MLP", "hidden",
              _layers(lambda d: 2 * d), numpy_field=True))
register(Kind("hnn", "HNN", "Model B (HNN)", "#0072B2", "-", "o", "hnnbook.models.hnn:HNN", "hidden",
              _layers(lambda d: 1), numpy_field=True))
register(Kind("separable_hnn", "separable HNN", "separable HNN", "#009E73", "-.", "D",
              "hnnbook.models.separable:SeparableHNN", "hidden",
              lambda h, d: f"2 × ({d}→{'→'.join(map(str, h))}→1)", numpy_field=True))
register(Kind("lnn", "LNN", "LNN", "#882255", (0, (3, 1, 1, 1)), "*", "hnnbook.models.lnn:LNN", "hidden",
              _layers(lambda d: 1), guard=LNN_GUARD))  # Paul Tol's wine
register(Kind("g_sympnet", "G-SympNet", "G-SympNet", "#E69F00", (0, (5, 2)), "P", "hnnbook.models.sympnet:GSympNet",
              "module_widths", lambda h, d: f"{len(h)} gradient modules of width {h[0]}", rollout="its learned map",
              default_sizes=(360,) * 8, numpy_map=True))
register(Kind("la_sympnet", "LA-SympNet", "LA-SympNet", "#999933", (0, (1, 1)), "X",  # Paul Tol's olive
              "hnnbook.models.sympnet:LASympNet", "sublayer_counts",
              lambda h, d: f"{len(h)} layers of {h[0]} linear sublayers + activation", rollout="its learned map",
              default_sizes=(4,) * 16, numpy_map=True))
register(Kind("second_order", "second-order net", "second-order net", "#332288", (0, (4, 1, 1, 1, 1, 1)), "p",
              "hnnbook.models.second_order:SecondOrder", "hidden",
              lambda h, d: f"q̇ = p, ṗ = {2 * d}→{'→'.join(map(str, h))}→{d}", numpy_field=True))  # Paul Tol's indigo
register(Kind("newtonian", "Newtonian net", "Newtonian net", "#44AA99", (0, (6, 2)), "d",
              "hnnbook.models.second_order:Newtonian", "hidden",
              lambda h, d: f"q̇ = p, ṗ = {d}→{'→'.join(map(str, h))}→{d} of q", numpy_field=True))  # Paul Tol's teal
