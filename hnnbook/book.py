"""What a chapter displays: tables, a chapter's report and glue, the banner, notebook setup.

Contract: nothing here computes a result. Tables, claims and banners are plain values with an
HTML rendering (``_repr_html_``, which Jupyter Book and Jupyter show), a Markdown one and an
aligned text rendering (``__repr__``, which nbval compares), so a stored notebook output
changes exactly when a number does. Nothing prints: objects are displayed by the notebook.
Number formatting is :mod:`hnnbook.numbers`, claim checks :mod:`hnnbook.verdicts`; both are
re-exported here, where the analyses import them.
"""

from __future__ import annotations

import dataclasses
import html
import re
from dataclasses import dataclass, field

import torch

from hnnbook.numbers import pm, reported, sci, times  # noqa: F401  (the chapters' analyses format with these)
from hnnbook.verdicts import (  # noqa: F401
    HYPOTHESIS_TIERS,
    MARK,
    TIERS,
    Claim,
    Claims,
    Estimate,
    Sanity,
    badge,
    nowrap,
)


def setup() -> None:
    """Notebook setup: one torch thread (results are bit-reproducible) and the book's figure style:
    figures drawn at twice the screen's resolution (``retina``: a PNG of 2× the pixels shown at
    the page's width), 10-point text, a grid."""
    import matplotlib

    torch.set_num_threads(1)
    matplotlib.rcParams.update({"figure.dpi": 96, "savefig.dpi": 192, "figure.figsize": (7.2, 3.4),
                                "axes.grid": True, "grid.alpha": 0.3, "font.size": 10, "legend.fontsize": 9,
                                "axes.titlesize": 10, "savefig.bbox": "tight"})
    try:
        from matplotlib_inline.backend_inline import set_matplotlib_formats
    except ImportError:  # no IPython here: nothing to configure
        return
    set_matplotlib_formats("retina")



#: A cell this short that holds a digit and no word of four letters or more is a number: it never
#: wraps (the others may).
_NUMBER_CELL = 40
_WORD = re.compile(r"[^\W\d_]{4,}")


def _is_number(text: str) -> bool:
    return len(text) <= _NUMBER_CELL and any(ch.isdigit() for ch in text) and not _WORD.search(text)


def _tier(text: str) -> str | None:
    return next((t for t in (*TIERS, *HYPOTHESIS_TIERS) if text.startswith(t)), None)


def _cell_html(text: str) -> str:
    """One cell: escaped; a verdict as its badge; a number kept on one line; a line break where
    the text has one."""
    tier = _tier(text)
    if tier is not None:  # the verdict as its badge; what follows it ("(4.35× the paper's)") beneath
        rest = text[len(tier):].strip().strip("()")
        return badge(tier) + "".join(f"<br><small>{nowrap(line)}</small>" for line in rest.split("\n") if line)
    if "\n" in text:
        return "<br>".join(_cell_html(line) for line in text.split("\n"))
    body = html.escape(text)
    if _is_number(text):
        return f'<span style="white-space:nowrap">{body}</span>'
    return body


def _unbreakable(text: str) -> int:
    """The longest run of a cell that cannot wrap, in characters: a number whole, a verdict's
    badge (its mark and its name's longest word) and each line beneath it, else the longest word."""
    tier = _tier(text)
    if tier is not None:
        return max([max(map(len, tier.split())) + 2,
                    *(len(line) for line in text[len(tier):].strip().strip("()").split("\n"))])
    return max(len(line) if _is_number(line) else max(map(len, line.split()), default=0)
               for line in text.split("\n"))


#: Pixels per character and per column (padding) of a table's text, set generously: the estimate
#: must not fall short of what the browser draws (it is 1.05–1.3× the min-content width Chromium
#: measured for the book's 120 tables at 1280 px).
_PX_CHAR, _PX_COLUMN = 7.6, 22
#: Above this narrowest width (px) a table is shown as cards at every width: it is wider than a
#: cell output of the book at 1280 px (688 px), less a margin.
_CARDS_ALWAYS = 680
#: Below it, as cards only where its box is narrower than the first of these (px) that holds it
#: (``hnn-stack-<px>``, container queries in ``_static/hnnbook.css``): a phone's 358 px column, a
#: tablet's. Jupyter, without the book's stylesheet, shows the plain table (scrolling in its box).
_STACK_BELOW = (340, 400, 560, _CARDS_ALWAYS)


#: The card layout's rules (each row a box whose first cell heads it, its other cells "header /
#: value" pairs flowing in as many columns as fit), written once here and set out by
#: :func:`card_css` for each class that draws cards.
_CARD_RULES = (
    ":is(table.hnn, tbody) { display: block; }",
    "thead { display: none; }",
    "tr {\n  display: grid; grid-template-columns: repeat(auto-fill, minmax(min(var(--hnn-cell), 100%), 1fr));\n"
    "  column-gap: 1.2em; row-gap: 0.2em; padding: 0.45em 0.3em; border-bottom: 1px solid #b0b0b0;\n}",
    "td { display: block; border: none; padding: 0.05em 0; }",
    "td::before { content: attr(data-label); display: block; font-size: 0.85em; opacity: 0.72; }",
    "td:first-child { grid-column: 1 / -1; font-weight: 600; }",
    'td:first-child::before { display: inline; content: attr(data-label) ": "; font-weight: 400; }',
)


def card_css() -> str:
    """The card rules of ``_static/hnnbook.css``: for ``hnn-cards`` at every width, and for each
    ``hnn-stack-<px>`` of :data:`_STACK_BELOW` inside a container query narrower than ``<px>`` (a
    container query cannot add a class, so the rules stand once per class; a test holds the
    stylesheet to this text, so the breakpoints live here alone)."""
    def rules(cls: str, indent: str) -> str:
        return "\n".join(indent + f"div.{cls} {r}".replace("\n", "\n" + indent) for r in _CARD_RULES)

    blocks = [rules("hnn-cards", "")]
    blocks += [f"@container (max-width: {px}px) {{\n{rules(f'hnn-stack-{px}', '  ')}\n}}"
               for px in sorted(_STACK_BELOW[1:], reverse=True)]
    return "\n\n".join(blocks) + "\n"


def layout(headers, rows) -> tuple[str, int]:
    """How a table is drawn, from its shape: ``(kind, px)``, where ``px`` estimates the narrowest
    width (min-content) its columns can be drawn in, from their unbreakable runs, and ``kind`` is
    ``"plain"`` (a table at every width: it fits a phone), ``"stack-400"``, ``"stack-560"``,
    ``"stack-680"`` (a table where its box is wider than that, cards below) or ``"cards"``.
    Cards put each row in a box of ``header: value`` pairs, flowing in as many columns as fit, so
    no table scrolls sideways at 1280 px or at 390 px (the browser test measures both)."""
    widths = [max(_unbreakable(c) for c in col) for col in zip(headers, *rows, strict=True)]
    px = int(sum(w * _PX_CHAR + _PX_COLUMN for w in widths))
    if px <= _STACK_BELOW[0]:
        return "plain", px
    if px > _CARDS_ALWAYS:
        return "cards", px
    return f"stack-{next(b for b in _STACK_BELOW[1:] if px <= b)}", px


@dataclass(frozen=True)
class Table:
    """A table of strings with a caption; renders as HTML (the book and Jupyter), Markdown and
    aligned text (what nbval compares).

    ``links``, where given, holds one address per row (``""`` for none): the row's first cell
    links there. In HTML every cell is escaped, a number never wraps, a verdict is a coloured
    badge; :func:`layout` decides from the table's shape whether the book shows it as a table or
    as cards (a box of ``header: value`` pairs per row), so it never scrolls sideways in the book
    (in Jupyter, which lacks the book's stylesheet, a wide table scrolls inside its own box).
    """

    headers: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    caption: str = ""
    links: tuple[str, ...] = ()

    def __post_init__(self):
        for r in self.rows:
            if len(r) != len(self.headers):
                raise ValueError(f"row {r!r} has {len(r)} cells, the header has {len(self.headers)}")
        if self.links and len(self.links) != len(self.rows):
            raise ValueError(f"links has {len(self.links)} entries, the table {len(self.rows)} rows")

    def _repr_html_(self) -> str:
        kind, _ = layout(self.headers, self.rows)
        head = "".join(f'<th style="text-align:left;vertical-align:bottom">{html.escape(h)}</th>'
                       for h in self.headers)
        labels = [html.escape(h, quote=True) for h in self.headers]
        # a card's pair is as wide as the table's widest unbreakable value, and its label (up to 20
        # characters) on one line; capped at the box
        cell = max([_unbreakable(c) for r in self.rows for c in r[1:]] + [min(len(h), 20) for h in self.headers[1:]],
                   default=10)
        body = []
        for i, r in enumerate(self.rows):
            cells = [_cell_html(c) for c in r]
            if self.links and self.links[i]:
                cells[0] = f'<a href="{html.escape(self.links[i])}">{cells[0]}</a>'
            body.append("<tr>" + "".join(f'<td data-label="{lab}" style="vertical-align:top">{c}</td>'
                                         for lab, c in zip(labels, cells, strict=True)) + "</tr>")
        # the caption above the scrolling box, so it wraps at the text column's width
        caption = (f'<p class="hnn-caption" style="font-weight:600;font-size:0.88em;margin:0.6em 0 0.2em">'
                   f"{html.escape(self.caption)}</p>") if self.caption else ""
        return (f'{caption}<div class="hnn-tablebox" style="container-type:inline-size">'
                f'<div class="hnn-table hnn-{kind}" style="overflow-x:auto;max-width:100%;'
                f'--hnn-cell:{max(cell, 8) * 0.62:.1f}em">'
                '<table class="hnn" style="font-size:0.82em;border-collapse:collapse;margin:0">'
                f"<thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table></div></div>")

    def _repr_markdown_(self) -> str:
        def row(cells):  # a cell's own "|" (as in |∂²H/∂q∂p|) must not end the cell, nor its line break the row
            return "| " + " | ".join(c.replace("|", "\\|").replace("\n", " ") for c in cells) + " |"

        lines = [row(self.headers), "|" + "---|" * len(self.headers)]
        lines += [row(r) for r in self.rows]
        if self.caption:
            lines = [f"**{self.caption}**", ""] + lines
        return "\n".join(lines)

    def __repr__(self) -> str:
        rows = tuple(tuple(c.replace("\n", " ") for c in r) for r in self.rows)
        cols = list(zip(self.headers, *rows, strict=False))
        w = [max(len(c) for c in col) for col in cols]
        fmt = lambda r: "  ".join(c.ljust(n) for c, n in zip(r, w, strict=False))  # noqa: E731
        out = [self.caption] if self.caption else []
        return "\n".join(out + [fmt(self.headers), "  ".join("-" * n for n in w)] + [fmt(r) for r in rows])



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

    def __post_init__(self):
        if self.claims.slug != self.slug:
            object.__setattr__(self, "claims", dataclasses.replace(self.claims, slug=self.slug))

    @property
    def glued(self) -> dict:
        """What :meth:`glue` glues: the values, and the claim checks' count per verdict
        (of the paper's claims ``claims_total``, ``claims_reproduced``, ``claims_direction``,
        ``claims_inconclusive``, ``claims_not_reproduced``, ``claims_untestable``; of our hypotheses
        ``hypotheses_total``, ``hypotheses_supported``, ``hypotheses_contradicted``,
        ``hypotheses_inconclusive``); and each check's verdict with a
        :attr:`~hnnbook.verdicts.Claim.key` as ``verdict_<key>``, for the prose that names it."""
        c = self.claims
        counts = dict(zip(("claims_reproduced", "claims_direction", "claims_inconclusive", "claims_not_reproduced",
                           "claims_untestable"), (c.count(t) for t in TIERS), strict=True))
        ours = {f"hypotheses_{t}": c.count(t, hypotheses=True) for t in HYPOTHESIS_TIERS}
        verdicts = {f"verdict_{x.key}": x.tier for x in c if x.key}
        return {"claims_total": sum(counts.values()), **counts, "hypotheses_total": sum(ours.values()), **ours,
                **verdicts, **self.values}

    @property
    def glue_names(self) -> list[str]:
        return [f"{self.slug}.{k}" for k in self.glued]

    def glue(self) -> None:
        """Glue every value of :attr:`glued` for ``{glue:text}`` references in the chapter's prose."""
        from myst_nb import glue

        for name, v in zip(self.glue_names, self.glued.values(), strict=True):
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


def _experiments(cfg) -> list:
    """The experiment configs inside ``cfg`` (itself, or those a sweep, a grid, a tuple or a dict
    of configs wraps)."""
    from hnnbook.config import ExperimentConfig

    if isinstance(cfg, ExperimentConfig):
        return [cfg]
    if dataclasses.is_dataclass(cfg):
        return [e for f in dataclasses.fields(cfg) for e in _experiments(getattr(cfg, f.name))]
    if isinstance(cfg, tuple | list | dict):
        return [e for c in (cfg.values() if isinstance(cfg, dict) else cfg) for e in _experiments(c)]
    return []


#: The paper's protocol (§3.3): what the banner compares a chapter's settings against.
PAPER_PROTOCOL = {"seeds": 5, "epochs": 300}


@dataclass(frozen=True)
class Banner:
    """What a chapter ran under: the profile, each experiment's seeds, epochs and horizons, where
    its results come from, and a warning wherever that is not the paper's protocol."""

    profile: str
    lines: tuple[str, ...]
    warnings: tuple[str, ...]

    def __repr__(self) -> str:
        return "\n".join([f"Profile: {self.profile}", *self.lines, *(f"WARNING: {w}" for w in self.warnings)])

    def _repr_html_(self) -> str:
        bg, edge = ("#fdf0e6", "#D55E00") if self.warnings else ("#eaf2f8", "#0072B2")
        items = "".join(f"<li>{html.escape(x)}</li>" for x in self.lines)
        warn = "".join(f"<li><strong>⚠ {html.escape(w)}</strong></li>" for w in self.warnings)
        return (f'<div class="hnn-banner" style="border-left:4px solid {edge};background:{bg};padding:0.4em 0.8em;'
                f'margin:0.4em 0;font-size:0.9em"><strong>Ran under the <code>{html.escape(self.profile)}</code> '
                f"profile</strong><ul style=\"margin:0.2em 0\">{warn}{items}</ul></div>")


def banner(*cfgs) -> Banner:
    """The banner of a chapter whose settings are ``cfgs`` (any configs; their experiments are
    read, each distinct one listed once)."""
    from hnnbook import store
    from hnnbook.config import profile

    prof = profile()
    lines, warnings = [], []
    if prof != "full":
        warnings.append(f"the {prof} profile shrinks data, epochs, seeds and horizons: a smoke test whose numbers "
                        "are not the paper's protocol and must not be compared with the paper's values")
    exps = []
    for e in (e for c in cfgs for e in _experiments(c)):
        if e not in exps:
            exps.append(e)
    for e in exps:
        seeds = ", ".join(map(str, e.seeds))
        lines.append(f"{e.name}: {len(e.seeds)} seeds ({seeds}), {e.train.epochs} epochs, float64, "
                     f"{e.data.n_trajectories} trajectories of T = {e.data.t_end:g}, rollouts to T = {e.t_max:g}")
        off = [f"{k} = {v}" for k, v in (("seeds", len(e.seeds)), ("epochs", e.train.epochs))
               if v != PAPER_PROTOCOL[k]]
        if off and prof == "full":
            paper_ = ", ".join(f"{v} {k}" for k, v in PAPER_PROTOCOL.items())
            warnings.append(f"{e.name} differs from the paper's protocol ({', '.join(off)}; the paper: {paper_})")
    def shown(p):  # relative to the checkout, so the output is the same in every clone
        p = p.resolve()
        return f"{p.relative_to(store.REPO.resolve())}/" if p.is_relative_to(store.REPO.resolve()) else str(p)

    root = store.root()
    where = "the committed store data/" if root.resolve() == store.COMMITTED.resolve() else f"the store {shown(root)}"
    lines.append(f"results: read from {where}; anything it lacks is computed (with a progress bar) and written to "
                 f"{shown(store.write_target(root / 'x').parent)}")
    return Banner(prof, tuple(lines), tuple(warnings))
