"""Display names and colours: the one place the book spells a run, a model or a method.

Keys are the identifiers the library uses (model kinds, run labels, grid columns); values are
what a table or a legend shows. Colours are fixed per run across the book: truth black, MLP
orange, HNN green, HNN + Verlet purple (the paper's figures use the same roles).
"""

from __future__ import annotations

#: Models, short (table rows, titles).
MODEL = {"mlp": "MLP", "hnn": "HNN", "separable_hnn": "separable HNN"}

#: Runs of the main comparison: the paper's roles (Model A, Model B) and the diagnostic.
RUN = {"mlp": "Model A (MLP)", "hnn": "Model B (HNN)", "hnn_verlet": "HNN + Verlet (diagnostic)",
       "rk4_truth": "RK4 truth", "separable_hnn": "separable HNN", "separable_hnn_verlet": "separable HNN + Verlet"}

#: Integrators, by grid column.
METHOD = {"rk4": "RK4", "verlet": "velocity Verlet", "implicit_midpoint": "implicit midpoint",
          "tao": "Tao (doubled space)"}

COLOR = {"rk4_truth": "black", "mlp": "tab:orange", "hnn": "tab:green", "hnn_verlet": "tab:purple",
         "separable_hnn": "tab:blue", "separable_hnn_verlet": "tab:cyan"}


def run_with_method(run: str) -> str:
    """``"hnn"`` -> ``"HNN + RK4"``, ``"separable_hnn_verlet"`` -> ``"separable HNN + Verlet ✓"``
    (✓: a symplectic map of the model's Ĥ)."""
    if run.endswith("_verlet"):
        kind = run[: -len("_verlet")]
        return f"{MODEL[kind]} + Verlet" + (" ✓" if kind == "separable_hnn" else " (diagnostic)")
    return f"{MODEL[run]} + RK4"
