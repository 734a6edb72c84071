"""Claim checks: a claim of the paper measured against ours, with a verdict that can go either way.

A :class:`Claim` holds the paper's value, our :class:`Estimate` (with its 95 % interval) and
reaches one of :data:`TIERS`; a check of our own (a hypothesis beyond the paper: no paper value,
an expected side of a null) reaches one of :data:`HYPOTHESIS_TIERS`. A :class:`Sanity` check (a
property the protocol guarantees or a count fixed by construction) is shown apart and never
counted. Each renders as HTML (a coloured badge with a mark, so a verdict never rests on colour
alone), Markdown and aligned text (what nbval compares).

The rule, stated once (:attr:`Claim.tier`). A claim of the paper with value ``p`` and a margin
``m`` (:data:`MARGIN`, by kind: a factor of 2 for a ratio or a magnitude, exact for a count) has
the *equivalence band* ``[p / (m·u), p·m·u]``, where ``u = exp(t · (s/p) / √n)`` widens it by the
uncertainty of the paper's mean when the paper states a seed spread ``s`` over ``n`` =
:data:`PAPER_SEEDS` seeds (``t`` the 97.5 % point of Student's t with ``n − 1`` degrees of
freedom; ``u = 1`` without a spread). Then:

- **reproduced**: our 95 % interval lies inside the band (a departure by the margin would have
  been detected, and there is none);
- **same direction, different magnitude**: our interval lies wholly outside the band but wholly on
  the paper's side of the claim's null (the effect is there, at another size);
- **not reproduced**: our interval lies wholly outside the band, and, for a directional claim,
  wholly on the other side of its null;
- **inconclusive**: anything else: our interval overlaps the band without lying inside it (too
  wide to decide), or spans the null of a directional claim;
- **not testable here**: no paper value, or nothing we can measure.

A hypothesis of our own (no paper value; ``expects`` says on which side of ``null`` it puts the
quantity) is **supported** when our interval lies wholly on that side, **contradicted** when it
lies wholly on the other, and **inconclusive** when it spans the null. An equivalence hypothesis
(``expects="="``: "A matches B") is **supported** when our interval lies inside the band
``[null / m, null · m]`` of the margin ``m``, **contradicted** when it lies wholly outside it, and
**inconclusive** when it overlaps it.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass

from hnnbook.numbers import sci, times

#: The verdicts a claim of the paper can reach, in the order the scorecard counts them.
TIERS = ("reproduced", "same direction, different magnitude", "inconclusive", "not reproduced", "not testable here")
#: The verdicts a hypothesis of our own can reach.
HYPOTHESIS_TIERS = ("supported", "contradicted", "inconclusive")
#: Equivalence margin by kind of claim: "reproduced" needs our interval inside a factor of this
#: around the paper's value (our choice; a factor of 2 is the smallest change of a ratio of means
#: the paper's own conclusions would notice, and a count must match exactly).
MARGIN = {"ratio": 2.0, "sci": 2.0, "plain": 2.0, "count": 1.0}
#: The evidence a check is judged on: the paper's design (one data draw, its test orbits, five
#: seeds), or the ensemble (five data draws × five seeds, scored on a fresh set of orbits per draw,
#: the interval over the draws); a headline claim judged on both shows the two verdicts side by side.
DESIGNS = ("paper", "ensemble")
#: Training seeds behind each of the paper's means (§3.3), for the uncertainty of its mean.
PAPER_SEEDS = 5
_VERMILLION = "#B84F00"
#: Each verdict's mark (so a badge never rests on colour alone) and colours (Okabe-Ito: blue,
#: orange, sky blue, vermillion, grey; safe under the common colour-vision deficiencies). The
#: vermillion behind white text is darkened from #D55E00 (3.9:1) to #B84F00 (5.0:1), so every
#: badge reads at WCAG AA's 4.5:1 (a test computes each).
MARK = {TIERS[0]: "✓", TIERS[1]: "≈", TIERS[2]: "?", TIERS[3]: "✗", TIERS[4]: "–", "supported": "✓",
        "contradicted": "✗", "sanity": "✓", "sanity fails": "✗"}
_BADGE = {TIERS[0]: ("#0072B2", "#fff"), TIERS[1]: ("#E69F00", "#000"), TIERS[2]: ("#56B4E9", "#000"),
          TIERS[3]: (_VERMILLION, "#fff"), TIERS[4]: ("#6b6b6b", "#fff"), "supported": ("#0072B2", "#fff"),
          "contradicted": (_VERMILLION, "#fff"), "sanity": ("#dcdcdc", "#000"), "sanity fails": (_VERMILLION, "#fff")}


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
    if kind == "ratio":
        return times(x)
    if kind == "sci" or (x != 0 and math.isfinite(x) and not 1e-2 <= abs(x) < 1e4):
        return sci(x)  # a plain value outside [0.01, 10⁴) too: no e-notation anywhere
    return f"{x:.3g}"


@dataclass(frozen=True)
class Claim:
    """One claim of the paper (or a hypothesis of our own), measured: its value, ours with an
    interval, and a verdict that can come out either way (the rule: the module docstring).

    Attributes:
        statement: the claim, as the paper makes it (or as we state our hypothesis).
        quantity: what is compared (``"ratio of mean drift A/B at T = 100"``).
        paper: the paper's value (None: it gives none; a hypothesis of ours, or not testable here).
        ours: our estimate (None: not measurable on this protocol).
        spread: the paper's stated ± (its std over seeds), where it gives one.
        null: where the claim's direction flips (1 for "A is worse than B" as a ratio A/B); None
            for a claim of magnitude alone.
        kind: ``"ratio"``, ``"sci"``, ``"count"`` or ``"plain"``: how the values are written, and
            the margin (:data:`MARGIN`).
        note: what a reader should know to judge the check (a convention, a subset).
        expects: for a hypothesis of ours (``paper`` None): ``">"`` or ``"<"``, the side of
            ``null`` it predicts, or ``"="``: within the margin of ``null`` (an equivalence).
        margin: the equivalence factor, where not the kind's (:data:`MARGIN`).
        headline: for one of the paper's headline claims, a short label ("pendulum: drift ratio
            MLP/HNN at T = 100"): the front page's bottom line lists these.
        key: an identifier the front page's prose glues this check's verdict under
            (``intro.verdict_<key>``), for a check of ours it cites.
        design: the evidence it is judged on, one of :data:`DESIGNS`.
    """

    statement: str
    quantity: str
    paper: float | None
    ours: Estimate | None
    spread: float | None = None
    null: float | None = None
    kind: str = "sci"
    note: str = ""
    expects: str | None = None
    margin: float | None = None
    headline: str = ""
    key: str = ""
    design: str = DESIGNS[0]

    def __post_init__(self):
        if self.design not in DESIGNS:
            raise ValueError(f"Claim.design={self.design!r} is invalid: allowed one of {DESIGNS}")
        if self.kind not in MARGIN:
            raise ValueError(f"Claim.kind={self.kind!r} is invalid: allowed one of {tuple(MARGIN)}")
        if self.expects not in (None, ">", "<", "=") or (self.expects is not None and (
                self.null is None or self.paper is not None)):
            raise ValueError(f"Claim.expects={self.expects!r} is invalid: allowed '>', '<' or '=' with a null and "
                             "no paper value (a hypothesis of ours), else None")
        if self.margin is not None and not self.margin >= 1:
            raise ValueError(f"Claim.margin={self.margin!r} is invalid: allowed a factor >= 1")

    @property
    def hypothesis(self) -> bool:
        """A check of our own, judged supported / contradicted / inconclusive."""
        return self.expects is not None

    @property
    def band(self) -> tuple[float, float] | None:
        """The paper's value widened by the margin and the uncertainty of its mean (None without a
        paper value)."""
        if self.expects == "=":  # an equivalence of ours: the margin around the null
            m = self.margin or MARGIN[self.kind]
            return (self.null / m, self.null * m) if self.null > 0 else (self.null * m, self.null / m)
        if self.paper is None:
            return None
        p, m = self.paper, self.margin or MARGIN[self.kind]
        u = 1.0
        if self.spread is not None and p > 0:
            from scipy import stats

            u = math.exp(stats.t.ppf(0.975, PAPER_SEEDS - 1) * (self.spread / p) / math.sqrt(PAPER_SEEDS))
        f = m * u
        return (p / f, p * f) if p > 0 else (p * f, p / f) if p < 0 else (0.0, 0.0)

    @property
    def tier(self) -> str:
        e = self.ours
        if e is None or not math.isfinite(e.value) or not (math.isfinite(e.lo) and math.isfinite(e.hi)):
            return HYPOTHESIS_TIERS[2] if self.hypothesis and e is not None and math.isfinite(e.value) else TIERS[4]
        if self.expects == "=":
            lo, hi = self.band
            if lo <= e.lo and e.hi <= hi:
                return HYPOTHESIS_TIERS[0]
            return HYPOTHESIS_TIERS[1] if e.hi < lo or e.lo > hi else HYPOTHESIS_TIERS[2]
        if self.hypothesis:
            above, below = e.lo > self.null, e.hi < self.null
            if (above and self.expects == ">") or (below and self.expects == "<"):
                return HYPOTHESIS_TIERS[0]
            return HYPOTHESIS_TIERS[1] if above or below else HYPOTHESIS_TIERS[2]
        if self.paper is None:
            return TIERS[4]
        lo, hi = self.band
        if lo <= e.lo and e.hi <= hi:
            return TIERS[0]
        outside = e.hi < lo or e.lo > hi
        if self.null is not None and self.paper != self.null:
            paper_side = (e.lo > self.null) if self.paper > self.null else (e.hi < self.null)
            other_side = (e.hi < self.null) if self.paper > self.null else (e.lo > self.null)
            if outside and paper_side:
                return TIERS[1]
            return TIERS[3] if outside and other_side else TIERS[2]
        return TIERS[3] if outside else TIERS[2]

    @property
    def holds(self) -> bool:
        """Reproduced, or (a hypothesis) supported."""
        return self.tier in (TIERS[0], HYPOTHESIS_TIERS[0])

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
        """The paper's value (and ±), or for a hypothesis of ours what it expects."""
        if self.expects == "=":
            return f"(ours) expects within {self.margin or MARGIN[self.kind]:g}× of {_fmt(self.null, self.kind)}"
        if self.hypothesis:
            return f"(ours) expects {self.expects} {_fmt(self.null, self.kind)}"
        if self.paper is None:
            return "not reported"
        return _fmt(self.paper, self.kind) + (f" ± {_fmt(self.spread, self.kind)}" if self.spread is not None else "")

    @property
    def band_label(self) -> str:
        """What the band is for: "reproduced needs", or an equivalence hypothesis's "supported needs"."""
        return "supported needs" if self.expects == "=" else "reproduced needs"

    @property
    def band_text(self) -> str:
        """The equivalence band "reproduced" needs, as text ("" without a paper value)."""
        band = self.band
        return "" if band is None else f"[{_fmt(band[0], self.kind)}, {_fmt(band[1], self.kind)}]"

    @property
    def ours_text(self) -> str:
        return "not measured" if self.ours is None else self.ours.text(self.kind)

    def html(self, anchor: str = "") -> str:
        """The check as HTML: its verdict badge, the claim, then what is compared and both values."""
        note = f"; <em>note:</em> {html.escape(self.note)}" if self.note else ""
        ident = f' id="{anchor}"' if anchor else ""
        band = f"; <em>{self.band_label}</em> {nowrap(self.band_text)}" if self.band_text else ""
        return (f'<div class="hnn-claim"{ident} style="margin:0.6em 0">{badge(self.tier, self.verdict)} '
                f"{html.escape(self.statement)}<br><small><em>{html.escape(self.quantity)}</em>: "
                f"<em>paper</em> {nowrap(self.paper_text)}; <em>ours (95% interval)</em> {nowrap(self.ours_text)}"
                f"{band}{note}</small></div>")

    def _repr_markdown_(self) -> str:
        mark = MARK[self.tier]
        note = f"; *note:* {self.note}" if self.note else ""
        band = f"; *{self.band_label}:* {self.band_text}" if self.band_text else ""
        return (f"{mark} **{self.verdict}**: {self.statement}  \n"
                f"*{self.quantity}* — *paper:* {self.paper_text}; *ours (95% interval):* {self.ours_text}{band}{note}")

    def __repr__(self) -> str:
        note = f" | note: {self.note}" if self.note else ""
        band = f" | {self.band_label}: {self.band_text}" if self.band_text else ""
        return (f"[{self.verdict}] {self.statement} | {self.quantity} | paper: {self.paper_text} | "
                f"ours: {self.ours_text}{band}{note}")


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

    def count(self, tier: str, hypotheses: bool = False) -> int:
        """Checks at ``tier`` among the paper's claims (or, with ``hypotheses``, among ours)."""
        return sum(c.tier == tier for c in self.items if c.hypothesis == hypotheses)

    @property
    def n_hold(self) -> int:
        """Claims of the paper reproduced."""
        return self.count(TIERS[0])

    def _groups(self):
        """``(heading, tiers, [(anchor number, claim)])`` for the paper's claims, then ours."""
        numbered = list(enumerate(self.items, 1))
        paper = [(n, c) for n, c in numbered if not c.hypothesis]
        ours = [(n, c) for n, c in numbered if c.hypothesis]
        return [g for g in (("Claims of the paper", TIERS, paper, False),
                            ("Hypotheses of ours (beyond the paper)", HYPOTHESIS_TIERS, ours, True)) if g[2]]

    def _counts(self, tiers, hypotheses: bool) -> str:
        return ", ".join(f"{self.count(t, hypotheses)} {t}" for t in tiers if self.count(t, hypotheses))

    @property
    def summary(self) -> str:
        parts = [f"{head.split(' (')[0].lower()}: {sum(1 for _ in group)} ({self._counts(tiers, hyp)})"
                 for head, tiers, group, hyp in self._groups()]
        return f"Claim checks: {len(self.items)}" + (f"; {'; '.join(parts)}" if parts else " (none)")

    def _repr_html_(self) -> str:
        out = [f'<div class="hnn-claims"><p><strong>Claim checks: {len(self.items)}</strong></p>']
        for head, tiers, group, hyp in self._groups():
            counts = " ".join(badge(t, f"{self.count(t, hyp)} {t}") for t in tiers if self.count(t, hyp))
            out.append(f"<p><strong>{html.escape(head)}: {len(group)}</strong> {counts}</p>")
            out += [c.html(self.anchor(n)) for n, c in group]
        if self.sanity:
            out.append("<p><strong>Sanity checks</strong> (properties the protocol guarantees, counts fixed by "
                       "construction; not counted):</p>")
            out += [x.html() for x in self.sanity]
        return "".join(out) + "</div>"

    def _repr_markdown_(self) -> str:
        out = f"**{self.summary}.**"
        for head, _, group, _ in self._groups():
            out += f"\n\n*{head}:*\n\n" + "\n\n".join(c._repr_markdown_() for _, c in group)
        if self.sanity:
            out += "\n\n**Sanity checks (not claims of the paper; not counted):**\n\n"
            out += "\n\n".join(s._repr_markdown_() for s in self.sanity)
        return out

    def __repr__(self) -> str:
        lines = [self.summary + "."] + [repr(c) for _, _, group, _ in self._groups() for _, c in group]
        if self.sanity:
            lines += ["Sanity checks (not counted):"] + [repr(s) for s in self.sanity]
        return "\n".join(lines)
