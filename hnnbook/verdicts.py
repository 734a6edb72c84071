"""Claim checks: a claim of the paper measured against ours, with a verdict that can go either way.

A :class:`Claim` holds the paper's value, our :class:`Estimate` (with its 95 % interval) and
reaches one of :data:`TIERS`; a :class:`Sanity` check (a property the protocol guarantees, or a
check of our own) is shown apart and never counted. Each renders as HTML (a coloured badge with a
mark, so a verdict never rests on colour alone), Markdown and aligned text (what nbval compares).
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass

from hnnbook.numbers import sci, times

#: The verdicts a claim check can reach, in the order the scorecard counts them.
TIERS = ("reproduced", "same direction, different magnitude", "not reproduced", "not testable here")
#: Each verdict's mark (so a badge never rests on colour alone) and colours (Okabe-Ito: blue,
#: orange, vermillion, grey; safe under the common colour-vision deficiencies).
MARK = {TIERS[0]: "✓", TIERS[1]: "≈", TIERS[2]: "✗", TIERS[3]: "–", "sanity": "✓", "sanity fails": "✗"}
_BADGE = {TIERS[0]: ("#0072B2", "#fff"), TIERS[1]: ("#E69F00", "#000"), TIERS[2]: ("#D55E00", "#fff"),
          TIERS[3]: ("#6b6b6b", "#fff"), "sanity": ("#dcdcdc", "#000"), "sanity fails": ("#D55E00", "#fff")}


def nowrap(text: str) -> str:
    return f'<span style="white-space:nowrap">{html.escape(text)}</span>'


def badge(tier: str, text: str | None = None) -> str:
    """A verdict as an HTML badge: its mark and text on its colour (inline styles, so it reads the
    same in the book and in Jupyter)."""
    bg, fg = _BADGE[tier]
    return (f'<span class="hnn-badge" style="background:{bg};color:{fg};border-radius:0.3em;padding:0.05em 0.45em;'
            f'display:inline-block;font-weight:600">{MARK[tier]} {html.escape(text or tier)}</span>')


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

    def html(self, anchor: str = "") -> str:
        """The check as HTML: its verdict badge, the claim, then what is compared and both values."""
        note = f"; <em>note:</em> {html.escape(self.note)}" if self.note else ""
        ident = f' id="{anchor}"' if anchor else ""
        return (f'<div class="hnn-claim"{ident} style="margin:0.6em 0">{badge(self.tier, self.verdict)} '
                f"{html.escape(self.statement)}<br><small><em>{html.escape(self.quantity)}</em>: "
                f"<em>paper</em> {nowrap(self.paper_text)}; <em>ours (95% interval)</em> {nowrap(self.ours_text)}"
                f"{note}</small></div>")

    def _repr_markdown_(self) -> str:
        mark = MARK[self.tier]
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

    def html(self) -> str:
        tier = "sanity" if self.holds else "sanity fails"
        return (f'<div class="hnn-sanity" style="margin:0.4em 0">{badge(tier, "holds" if self.holds else "FAILS")} '
                f"{html.escape(self.statement)}<br><small><em>test:</em> {html.escape(self.test)}; "
                f"<em>ours:</em> {nowrap(self.ours)}</small></div>")

    def _repr_markdown_(self) -> str:
        return f"{'✓' if self.holds else '✗'} {self.statement}  \n*test:* {self.test}; *ours:* {self.ours}"


@dataclass(frozen=True)
class Claims:
    """The claim checks of one chapter, and its sanity checks apart."""

    items: tuple[Claim, ...]
    sanity: tuple[Sanity, ...] = ()
    #: The chapter's slug (set by :class:`Report`): each check's HTML anchor is ``<slug>-claim-<n>``.
    slug: str = ""

    def anchor(self, n: int) -> str:
        """The HTML id of the ``n``-th check (from 1), which the scorecard links to."""
        return f"{self.slug}-claim-{n}" if self.slug else ""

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

    def _repr_html_(self) -> str:
        counts = " ".join(badge(t, f"{self.count(t)} {t}") for t in TIERS if self.count(t))
        out = [f'<div class="hnn-claims"><p><strong>Claim checks: {len(self.items)}</strong> {counts}</p>']
        out += [c.html(self.anchor(i)) for i, c in enumerate(self.items, 1)]
        if self.sanity:
            out.append("<p><strong>Sanity checks</strong> (not claims of the paper; not counted):</p>")
            out += [x.html() for x in self.sanity]
        return "".join(out) + "</div>"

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
