"""What a chapter displays: number formatting, tables, claim checks, glue, notebook setup.

Contract: nothing here computes a result. Tables and claims are plain values with a Markdown
rendering (``_repr_markdown_``, which Jupyter Book renders) and an aligned text rendering
(``__repr__``, which nbval compares), so a stored notebook output changes exactly when a
number does. Nothing prints: objects are displayed by the notebook.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import torch

_SUP = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def setup() -> None:
    """Notebook setup: one torch thread (results are bit-reproducible) and small figures."""
    import matplotlib

    torch.set_num_threads(1)
    matplotlib.rcParams.update({"figure.dpi": 80, "savefig.dpi": 80, "figure.figsize": (7.5, 3.6),
                                "axes.grid": True, "grid.alpha": 0.3, "font.size": 9})


def _exp(x: float) -> int:
    return int(math.floor(math.log10(abs(x)))) if x != 0 and math.isfinite(x) else 0


def sci(x: float, digits: int = 3) -> str:
    """``2.75 × 10⁻⁴`` with ``digits`` significant digits."""
    if not math.isfinite(x):
        return str(x)
    e = _exp(x)
    if -2 <= e <= 3:
        return f"{x:.{max(digits - 1 - e, 0)}f}"
    return f"{x / 10 ** e:.{digits - 1}f} × 10{str(e).translate(_SUP)}"


def pm(mean: float, std: float, digits: int = 3) -> str:
    """``(2.75 ± 1.20) × 10⁻⁴``: mean and std on the mean's exponent."""
    if not (math.isfinite(mean) and math.isfinite(std)):
        return f"{mean} ± {std}"
    e = _exp(mean)
    if -2 <= e <= 3:
        d = max(digits - 1 - e, 0)
        return f"{mean:.{d}f} ± {std:.{d}f}"
    s = 10.0 ** e
    return f"({mean / s:.{digits - 1}f} ± {std / s:.{digits - 1}f}) × 10{str(e).translate(_SUP)}"


def times(x: float) -> str:
    """A ratio: ``15.8×``."""
    return f"{x:.3g}×" if math.isfinite(x) else str(x)


@dataclass(frozen=True)
class Table:
    """A table of strings with a caption; renders as Markdown and as aligned text."""

    headers: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    caption: str = ""

    def __post_init__(self):
        for r in self.rows:
            if len(r) != len(self.headers):
                raise ValueError(f"row {r!r} has {len(r)} cells, the header has {len(self.headers)}")

    def _repr_markdown_(self) -> str:
        lines = ["| " + " | ".join(self.headers) + " |", "|" + "---|" * len(self.headers)]
        lines += ["| " + " | ".join(r) + " |" for r in self.rows]
        if self.caption:
            lines = [f"**{self.caption}**", ""] + lines
        return "\n".join(lines)

    def __repr__(self) -> str:
        cols = list(zip(self.headers, *self.rows, strict=False))
        w = [max(len(c) for c in col) for col in cols]
        fmt = lambda r: "  ".join(c.ljust(n) for c, n in zip(r, w, strict=False))  # noqa: E731
        out = [self.caption] if self.caption else []
        return "\n".join(out + [fmt(self.headers), "  ".join("-" * n for n in w)] + [fmt(r) for r in self.rows])


@dataclass(frozen=True)
class Claim:
    """One executable check of a paper claim against our numbers.

    Attributes:
        statement: the claim, as the paper makes it.
        test: the criterion we apply, stated so a reader can judge it.
        paper: the paper's value(s), formatted.
        ours: our value(s), formatted.
        holds: whether the criterion is met by our numbers.
    """

    statement: str
    test: str
    paper: str
    ours: str
    holds: bool

    @property
    def verdict(self) -> str:
        return "holds" if self.holds else "does not hold"

    def _repr_markdown_(self) -> str:
        mark = "✓" if self.holds else "✗"
        return (f"{mark} **{self.verdict}**: {self.statement}  \n"
                f"*test:* {self.test}; *paper:* {self.paper}; *ours:* {self.ours}")

    def __repr__(self) -> str:
        return f"[{self.verdict}] {self.statement} | test: {self.test} | paper: {self.paper} | ours: {self.ours}"


@dataclass(frozen=True)
class Claims:
    """The claim checks of one chapter."""

    items: tuple[Claim, ...]

    def __iter__(self):
        return iter(self.items)

    @property
    def n_hold(self) -> int:
        return sum(c.holds for c in self.items)

    def _repr_markdown_(self) -> str:
        head = f"**Claim checks: {self.n_hold} of {len(self.items)} hold.**\n\n"
        return head + "\n\n".join(c._repr_markdown_() for c in self.items)

    def __repr__(self) -> str:
        return "\n".join([f"Claim checks: {self.n_hold} of {len(self.items)} hold."] + [repr(c) for c in self.items])


@dataclass(frozen=True)
class Report:
    """A chapter's results: named tables, claims and glue values.

    ``slug`` is the chapter's name without its number (``long_horizon`` for
    ``03_long_horizon.md``); every value is glued as ``<slug>.<key>``.
    """

    slug: str
    tables: dict = field(default_factory=dict)
    claims: Claims = Claims(())
    values: dict = field(default_factory=dict)

    @property
    def glue_names(self) -> list[str]:
        return [f"{self.slug}.{k}" for k in self.values]

    def glue(self) -> None:
        """Glue every value for ``{glue:text}`` references in the chapter's prose."""
        from myst_nb import glue

        for name, v in zip(self.glue_names, self.values.values(), strict=False):
            glue(name, v.item() if hasattr(v, "item") else v, display=False)  # numpy scalars as Python numbers


def environment() -> Table:
    """The software and machine a chapter ran on, and the active profile."""
    import platform

    import matplotlib
    import numpy

    from hnnbook.config import profile

    rows = (("profile", profile()), ("python", platform.python_version()), ("torch", torch.__version__),
            ("numpy", numpy.__version__), ("matplotlib", matplotlib.__version__))
    return Table(("what", "version"), rows, "Environment")
