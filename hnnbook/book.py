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
        def row(cells):  # a cell's own "|" (as in |∂²H/∂q∂p|) must not end the cell
            return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"

        lines = [row(self.headers), "|" + "---|" * len(self.headers)]
        lines += [row(r) for r in self.rows]
        if self.caption:
            lines = [f"**{self.caption}**", ""] + lines
        return "\n".join(lines)

    def __repr__(self) -> str:
        cols = list(zip(self.headers, *self.rows, strict=False))
        w = [max(len(c) for c in col) for col in cols]
        fmt = lambda r: "  ".join(c.ljust(n) for c, n in zip(r, w, strict=False))  # noqa: E731
        out = [self.caption] if self.caption else []
        return "\n".join(out + [fmt(self.headers), "  ".join("-" * n for n in w)] + [fmt(r) for r in self.rows])


#: The verdicts a claim check can reach, in the order the scorecard counts them.
TIERS = ("reproduced", "same direction, different magnitude", "not reproduced", "not testable here")


@dataclass(frozen=True)
class Estimate:
    """Our value of a quantity with its 95 % interval (``lo == hi == value``: exact, no spread)."""

    value: float
    lo: float
    hi: float

    @classmethod
    def exact(cls, value: float) -> "Estimate":
        return cls(float(value), float(value), float(value))

    def text(self, kind: str = "sci") -> str:
        """``7.82× [3.92×, 23.3×]`` (the value alone where it is exact)."""
        if self.lo == self.hi:
            return _fmt(self.value, kind)
        return f"{_fmt(self.value, kind)} [{_fmt(self.lo, kind)}, {_fmt(self.hi, kind)}]"


def _fmt(x: float, kind: str) -> str:
    if kind == "count":
        return f"{x:,.0f}"
    return times(x) if kind == "ratio" else sci(x) if kind == "sci" else f"{x:.3g}"


@dataclass(frozen=True)
class Claim:
    """One claim of the paper, measured: its value, ours with an interval, and a verdict that can
    come out either way.

    Attributes:
        statement: the claim, as the paper makes it.
        quantity: what is compared (``"ratio of mean drift A/B at T = 100"``).
        paper: the paper's value (None: it gives none, so the claim is not testable here).
        ours: our estimate (None: not measurable on this protocol).
        spread: the paper's stated ± (its std over seeds), where it gives one.
        null: where the claim's direction flips (1 for "A is worse than B" as a ratio A/B); None
            for a claim of magnitude alone.
        kind: ``"ratio"``, ``"sci"``, ``"count"`` or ``"plain"``: how the values are written.
        note: what a reader should know to judge the check (a convention, a subset).

    The verdict (:attr:`tier`): *reproduced* when the paper's value lies in our interval or our
    value within the paper's ± ; else *same direction, different magnitude* when our interval lies
    wholly on the paper's side of ``null``; else *not reproduced*; *not testable here* without a
    paper value or an estimate.
    """

    statement: str
    quantity: str
    paper: float | None
    ours: Estimate | None
    spread: float | None = None
    null: float | None = None
    kind: str = "sci"
    note: str = ""

    @property
    def tier(self) -> str:
        if self.paper is None or self.ours is None or not math.isfinite(self.ours.value):
            return TIERS[3]
        p, e = self.paper, self.ours
        if e.lo <= p <= e.hi or (self.spread is not None and abs(e.value - p) <= self.spread):
            return TIERS[0]
        if self.null is not None and p != self.null:
            side = p > self.null
            if (e.lo > self.null) if side else (e.hi < self.null):
                return TIERS[1]
        return TIERS[2]

    @property
    def holds(self) -> bool:
        """Reproduced (the tier the scorecard's first column counts)."""
        return self.tier == TIERS[0]

    @property
    def factor(self) -> float:
        """Our value over the paper's."""
        return self.ours.value / self.paper if self.paper and self.ours is not None else math.nan

    @property
    def verdict(self) -> str:
        t = self.tier
        return f"{t} ({times(self.factor)} the paper's)" if t == TIERS[1] else t

    @property
    def paper_text(self) -> str:
        if self.paper is None:
            return "not reported"
        return _fmt(self.paper, self.kind) + (f" ± {_fmt(self.spread, self.kind)}" if self.spread is not None else "")

    @property
    def ours_text(self) -> str:
        return "not measured" if self.ours is None else self.ours.text(self.kind)

    def _repr_markdown_(self) -> str:
        mark = {TIERS[0]: "✓", TIERS[1]: "≈", TIERS[2]: "✗", TIERS[3]: "–"}[self.tier]
        note = f"; *note:* {self.note}" if self.note else ""
        return (f"{mark} **{self.verdict}**: {self.statement}  \n"
                f"*{self.quantity}* — *paper:* {self.paper_text}; *ours (95% interval):* {self.ours_text}{note}")

    def __repr__(self) -> str:
        note = f" | note: {self.note}" if self.note else ""
        return (f"[{self.verdict}] {self.statement} | {self.quantity} | paper: {self.paper_text} | "
                f"ours: {self.ours_text}{note}")


@dataclass(frozen=True)
class Sanity:
    """A property the protocol guarantees or a check of our own, not a claim of the paper: shown
    apart, never counted among the claims."""

    statement: str
    test: str
    ours: str
    holds: bool

    def __repr__(self) -> str:
        return f"[{'ok' if self.holds else 'FAILS'}] {self.statement} | test: {self.test} | ours: {self.ours}"

    def _repr_markdown_(self) -> str:
        return f"{'✓' if self.holds else '✗'} {self.statement}  \n*test:* {self.test}; *ours:* {self.ours}"


@dataclass(frozen=True)
class Claims:
    """The claim checks of one chapter, and its sanity checks apart."""

    items: tuple[Claim, ...]
    sanity: tuple[Sanity, ...] = ()

    def __iter__(self):
        return iter(self.items)

    def count(self, tier: str) -> int:
        return sum(c.tier == tier for c in self.items)

    @property
    def n_hold(self) -> int:
        """Claims reproduced."""
        return self.count(TIERS[0])

    @property
    def summary(self) -> str:
        counts = ", ".join(f"{self.count(t)} {t}" for t in TIERS if self.count(t))
        return f"Claim checks: {len(self.items)} ({counts or 'none'})"

    def _repr_markdown_(self) -> str:
        out = f"**{self.summary}.**\n\n" + "\n\n".join(c._repr_markdown_() for c in self.items)
        if self.sanity:
            out += "\n\n**Sanity checks (not claims of the paper; not counted):**\n\n"
            out += "\n\n".join(s._repr_markdown_() for s in self.sanity)
        return out

    def __repr__(self) -> str:
        lines = [self.summary + "."] + [repr(c) for c in self.items]
        if self.sanity:
            lines += ["Sanity checks (not counted):"] + [repr(s) for s in self.sanity]
        return "\n".join(lines)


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
