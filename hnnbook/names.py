"""Display names and colours: the one place the book spells a run, a model or a method.

Keys are the identifiers the library uses (model kinds, run labels, grid columns); values are
what a table or a legend shows. Colours, line styles and markers are fixed per run across the
book: truth black, MLP vermillion dashed, HNN blue solid, HNN + Verlet pink dotted.
"""

from __future__ import annotations

#: Models, short (table rows, titles).
MODEL = {"mlp": "MLP", "hnn": "HNN", "separable_hnn": "separable HNN", "g_sympnet": "G-SympNet",
         "la_sympnet": "LA-SympNet", "lnn": "LNN"}

#: Runs of the main comparison: the paper's roles (Model A, Model B) and the diagnostic.
RUN = {"mlp": "Model A (MLP)", "hnn": "Model B (HNN)", "hnn_verlet": "HNN + Verlet (diagnostic)",
       "rk4_truth": "RK4 truth", "separable_hnn": "separable HNN", "separable_hnn_verlet": "separable HNN + Verlet"}

#: Integrators, by grid column.
METHOD = {"rk4": "RK4", "verlet": "velocity Verlet", "implicit_midpoint": "implicit midpoint",
          "tao": "Tao (doubled space)"}

#: Colours per run (the Okabe-Ito palette, distinct under the common colour-vision deficiencies),
#: with a line style and a marker per run as the second cue.
COLOR = {"rk4_truth": "black", "mlp": "#D55E00", "hnn": "#0072B2", "hnn_verlet": "#CC79A7",
         "separable_hnn": "#009E73", "separable_hnn_verlet": "#56B4E9", "g_sympnet": "#E69F00",
         "la_sympnet": "#999933", "lnn": "#882255"}  # the last two: Paul Tol's olive and wine
LINESTYLE = {"rk4_truth": "-", "mlp": "--", "hnn": "-", "hnn_verlet": ":", "separable_hnn": "-.",
             "separable_hnn_verlet": (0, (6, 1.5, 1, 1.5, 1, 1.5)), "g_sympnet": (0, (5, 2)),
             "la_sympnet": (0, (1, 1)), "lnn": (0, (3, 1, 1, 1))}
MARKER = {"rk4_truth": "x", "mlp": "s", "hnn": "o", "hnn_verlet": "^", "separable_hnn": "D",
          "separable_hnn_verlet": "v", "g_sympnet": "P", "la_sympnet": "X", "lnn": "*"}

#: How each model kind is rolled out in the baselines chapter: the matched RK4, or its own map.
ROLLOUT = {"mlp": "RK4", "hnn": "RK4", "separable_hnn": "RK4", "lnn": "RK4", "g_sympnet": "its learned map",
           "la_sympnet": "its learned map"}
#: The data splits (method chapter).
SPLIT_COLOR = {"train": "#0072B2", "val": "#E69F00", "test": "#D55E00"}
SPLIT_LINESTYLE = {"train": "-", "val": "--", "test": ":"}
#: Integrators' line styles in the grid figure.
METHOD_LINESTYLE = {"rk4": "-", "verlet": "--", "implicit_midpoint": ":", "tao": "-."}


def style(run: str) -> dict:
    """A run's line keywords for matplotlib: colour, line style and label."""
    return {"color": COLOR[run], "ls": LINESTYLE[run], "label": RUN[run]}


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
