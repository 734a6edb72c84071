"""Display names and colours: the one place the book spells a run, a model or a method.

Keys are the identifiers the library uses (model kinds, run labels, grid columns); values are
what a table or a legend shows. A run's label, colour, line style and marker are one
:class:`Style` record (:data:`STYLE`), fixed across the book: truth black, MLP vermillion dashed,
HNN blue solid, HNN + Verlet pink dotted.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from hnnbook import kinds


class _ByKind(Mapping):
    """A live view of one field of every registered model kind (:data:`hnnbook.kinds.KINDS`), so a
    kind registered after this module was imported is named too."""

    def __init__(self, field: str):
        self._field = field

    def __getitem__(self, kind: str):
        return getattr(kinds.KINDS[kind], self._field)

    def __iter__(self):
        return iter(kinds.KINDS)

    def __len__(self) -> int:
        return len(kinds.KINDS)


#: Models, short (table rows, titles): each kind's :attr:`~hnnbook.kinds.Kind.label`.
MODEL = _ByKind("label")
#: How each model kind is rolled out: the matched RK4, or its own map.
ROLLOUT = _ByKind("rollout")

#: Integrators, by grid column.
METHOD = {"rk4": "RK4", "verlet": "velocity Verlet", "implicit_midpoint": "implicit midpoint",
          "tao": "Tao (doubled space)"}


@dataclass(frozen=True)
class Style:
    """How one run is drawn and named, the same in every figure and table: its label, its colour
    (the Okabe-Ito palette, distinct under the common colour-vision deficiencies), and a line style
    and a marker as the second cue."""

    label: str
    color: str
    ls: str | tuple
    marker: str

    def line(self) -> dict:
        """The run's line keywords for matplotlib: colour, line style and label."""
        return {"color": self.color, "ls": self.ls, "label": self.label}


class _Styles(Mapping):
    """Every run's :class:`Style`: the runs that are not a model kind's own (the truth, the Verlet
    runs) fixed here, each model kind's from its record (:class:`hnnbook.kinds.Kind`)."""

    def __getitem__(self, run: str) -> Style:
        if run in _RUNS:
            return _RUNS[run]
        k = kinds.KINDS[run]
        return Style(k.run_label, k.color, k.ls, k.marker)

    def __iter__(self):
        return iter([*_RUNS, *(k for k in kinds.KINDS if k not in _RUNS)])

    def __len__(self) -> int:
        return len(list(iter(self)))


#: The runs that are not one model kind under its matched integrator.
_RUNS = {
    "rk4_truth": Style("RK4 truth", "black", "-", "x"),
    "hnn_verlet": Style("HNN + Verlet (diagnostic)", "#CC79A7", ":", "^"),
    "separable_hnn_verlet": Style("separable HNN + Verlet", "#56B4E9", (0, (6, 1.5, 1, 1.5, 1, 1.5)), "v"),
}
#: Every run's style: the paper's roles (Model A, Model B) and the baselines from their kinds'
#: records, the diagnostic and the truth from :data:`_RUNS`.
STYLE = _Styles()

#: The data splits (method chapter).
SPLIT_COLOR = {"train": "#0072B2", "val": "#E69F00", "test": "#D55E00"}
SPLIT_LINESTYLE = {"train": "-", "val": "--", "test": ":"}
#: Integrators' line styles in the grid figure.
METHOD_LINESTYLE = {"rk4": "-", "verlet": "--", "implicit_midpoint": ":", "tao": "-."}


def run_with_method(run: str) -> str:
    """``"hnn"`` -> ``"HNN + RK4"``, ``"separable_hnn_verlet"`` -> ``"separable HNN + Verlet ✓"``
    (✓: a symplectic map of the model's Ĥ)."""
    if run.endswith("_verlet"):
        kind = run[: -len("_verlet")]
        return f"{MODEL[kind]} + Verlet" + (" ✓" if kind == "separable_hnn" else " (diagnostic)")
    return f"{MODEL[run]} + RK4"


#: Integrators as a run label's suffix names them (``hnn_implicit_midpoint``).
_SUFFIX = {"rk4": "RK4", "implicit_midpoint": "implicit midpoint", "tao": "Tao", "verlet": "Verlet"}

#: The energy bands whose test orbits' chaos the book measures (chapter 14).
BAND = {"double_pendulum_regular": "double pendulum, regular band",
        "double_pendulum_chaotic": "double pendulum, chaotic band",
        "henon_heiles": "Hénon-Heiles (chapter 12's band)",
        "henon_heiles_near_escape": "Hénon-Heiles near the escape energy"}


def model_with_method(run: str) -> str:
    """A run labelled ``<model kind>_<integrator>``: ``"separable_hnn_implicit_midpoint"`` ->
    ``"separable HNN + implicit midpoint"``."""
    method = next(m for m in _SUFFIX if run.endswith("_" + m))
    return f"{MODEL[run[: -len(method) - 1]]} + {_SUFFIX[method]}"
