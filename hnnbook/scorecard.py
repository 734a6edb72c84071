"""The book's scorecard: every executable claim check in one table, driven by the chapter registry.

It stands above the experiments and the analyses: :data:`CHAPTERS` registers every chapter once,
its file, title, part of the book, analysis and the stored results it reads; the scorecard, the
links to each check, the table-of-contents test and the chapter tests' lists are derived from it.
The compute-cost chapter's timing claims are judged on its committed timings
(:func:`hnnbook.studies.compute_cost`), never on a live measurement. Loading trains nothing that
is stored.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from hnnbook import analyses as A
from hnnbook import config as C
from hnnbook import experiments as E
from hnnbook import studies
from hnnbook.book import HYPOTHESIS_TIERS, TIERS, Claims, Report, Table
from hnnbook.verdicts import DESIGNS

#: The parts of the book, in ``_toc.yml``'s order: the root page, then each part's caption.
PARTS = {"root": None, "paper": "The paper, reproduced", "beyond": "Beyond the paper"}


@dataclass(frozen=True)
class Chapter:
    """One chapter, registered once.

    Attributes:
        stem: its file in ``chapters/`` without the suffix (``"03_long_horizon"``).
        title: the scorecard's name for it.
        part: a key of :data:`PARTS`.
        analysis: its analysis module (``report(*inputs())``), None where its checks are not in the
            scorecard (the introduction).
        inputs: the arguments of ``analysis.report``, read from the store.
        hypotheses: its checks are hypotheses of ours (the paper proposes these and reports no
            numbers, so no table has paper values); otherwise it shows the paper's values beside ours.
        claims_only: keywords of ``analysis.report`` that leave out what no claim reads, as
            ``(name, value)`` pairs: the scorecard passes them (its claims are the chapter's).
    """

    stem: str
    title: str
    part: str
    analysis: object = None
    inputs: Callable[[], tuple] | None = None
    hypotheses: bool = False
    claims_only: tuple[tuple[str, object], ...] = ()

    def __post_init__(self):
        if self.part not in PARTS:
            raise ValueError(f"Chapter.part={self.part!r} is invalid: allowed {', '.join(PARTS)}")
        if (self.analysis is None) != (self.inputs is None):
            raise ValueError(f"Chapter.inputs={self.inputs!r} is invalid: allowed a function exactly where "
                             "an analysis is given")
        if self.claims_only:
            import inspect

            params = inspect.signature(self.analysis.report).parameters if self.analysis is not None else {}
            allowed = [k for k, p in params.items() if p.kind is inspect.Parameter.KEYWORD_ONLY]
            if not all(isinstance(pair, tuple) and len(pair) == 2 and pair[0] in allowed for pair in self.claims_only):
                raise ValueError(f"Chapter.claims_only={self.claims_only!r} is invalid: allowed (name, value) pairs "
                                 f"naming keyword-only parameters of its analysis' report ({', '.join(allowed) or 'none'})")

    @property
    def page(self) -> str:
        """Its page, relative to a chapter page."""
        return f"{self.stem}.html"


def _pendulum():
    return E.pendulum.run(C.pendulum())


def _draws():
    return E.data_draws.run(C.data_draws())


def _kepler_draws():
    return E.data_draws.KEPLER.run(C.kepler_draws())


#: Every chapter in book order (``_toc.yml`` holds the same, a test says so).
CHAPTERS = (
    Chapter("00_intro", "Introduction", "root"),
    Chapter("01_method", "Method", "paper", A.method, lambda: (E.protocol.run(C.pendulum()),)),
    Chapter("02_fit_quality", "Fit quality", "paper", A.fit_quality,
            lambda: (_pendulum(), E.protocol.cd_floor(C.pendulum().data, A.fit_quality.CD_STEPS), _draws())),
    Chapter("03_long_horizon", "Long horizon", "paper", A.long_horizon,
            lambda: (_pendulum(), E.protocol.run(C.pendulum()), _draws())),
    Chapter("04_learned_hamiltonian", "Learned Hamiltonian", "paper", A.learned_hamiltonian, lambda: (_pendulum(),)),
    Chapter("05_energy_stratified", "Energy-stratified", "paper", A.energy_stratified, lambda: (_pendulum(),)),
    Chapter("06_sample_efficiency", "Sample efficiency", "paper", A.sample_efficiency,
            lambda: (E.sample_efficiency.run(C.sample_efficiency()),)),
    Chapter("07_compute_cost", "Compute cost", "paper", A.compute_cost, lambda: studies.compute_cost()),
    Chapter("08_verlet_diagnostic", "Verlet diagnostic", "paper", A.verlet_diagnostic, lambda: (_pendulum(),)),
    Chapter("09_kepler", "Kepler 3D", "paper", A.kepler,
            lambda: (E.kepler.run(C.kepler()), E.protocol.run(C.kepler()), _kepler_draws())),
    Chapter("10_remedies", "Remedies (beyond)", "beyond", A.remedies,
            lambda: (E.integrator_grid.run(C.integrator_grid()),), hypotheses=True),
    Chapter("11_exact_references", "Exact references (beyond)", "beyond", A.exact_references,
            lambda: (E.exact_reference.run(C.pendulum(), C.kepler()),), hypotheses=True),
    Chapter("12_henon_heiles", "Hénon-Heiles (beyond)", "beyond", A.henon_heiles,
            lambda: (E.henon_heiles.run(C.henon_heiles()),), hypotheses=True),
    Chapter("13_statistics", "Statistics (beyond)", "beyond", A.statistics,
            lambda: (_pendulum(), E.kepler.run(C.kepler()), _draws(), E.roundoff.run(C.roundoff()),
                     _kepler_draws()), claims_only=(("coverage", False),)),
    Chapter("14_double_pendulum", "Double pendulum (beyond)", "beyond", A.double_pendulum,
            lambda: (E.double_pendulum.run(C.double_pendulum_bands()), E.chaos.run(C.chaos())), hypotheses=True),
    Chapter("15_baselines", "Baselines (beyond)", "beyond", A.baselines,
            lambda: (E.baselines.run(C.baselines_pendulum()), E.baselines.KEPLER.run(C.baselines_kepler()),
                     {b: E.baselines.DOUBLE_PENDULUM[b].run() for b in C.DOUBLE_PENDULUM_BANDS}), hypotheses=True),
    Chapter("16_ladder", "Which structure does the work (beyond)", "beyond", A.ladder,
            lambda: ({s: E.baselines.LADDER[s].run() for s in C.LADDER_WIDTHS},), hypotheses=True),
)
#: The chapters whose checks the scorecard collects, in book order.
SCORED = tuple(c for c in CHAPTERS if c.analysis is not None)


def collect() -> list[tuple[str, Claims]]:
    """Each scored chapter's title and claim checks (every analysis of :data:`SCORED` run once,
    without what its claims do not read: :attr:`Chapter.claims_only`)."""
    return [(c.title, c.analysis.report(*c.inputs(), **dict(c.claims_only)).claims) for c in SCORED]


def _page(slug: str) -> str:
    """The page of the chapter whose analysis has ``slug`` (``03_long_horizon.html``).

    Raises:
        KeyError: naming the slugs that are registered.
    """
    pages = {c.analysis.SLUG: c.page for c in SCORED}
    if slug not in pages:
        raise KeyError(f"slug={slug!r} is invalid: allowed {', '.join(pages)}")
    return pages[slug]


#: The columns of a list of checks: three, so that the verdict and both values are in view at 1280 px.
CHECK_COLUMNS = ("chapter: claim", "verdict", "paper, then ours (95% interval)")


def _check_row(title: str, c, compared: bool = False) -> tuple[str, str, str]:
    """A check as a row of :data:`CHECK_COLUMNS` (with ``compared``: what is compared, beneath the claim)."""
    claim = f"{title}: {c.statement}" + (f"\ncompared: {c.quantity}" if compared else "")
    return claim, c.verdict, f"{c.paper_text}\n{c.ours_text}"


def scorecard(collected: list[tuple[str, Claims]] | None = None) -> Table:
    """Every claim check of :data:`SCORED` (or of ``collected``, from :func:`collect`) in
    :data:`CHECK_COLUMNS`, what is compared beneath the claim; the caption counts each tier, and
    each row's first cell links to the check on its chapter's page."""
    claims = [(title, cl, n, c) for title, cl in (collect() if collected is None else collected) for n, c in enumerate(cl, 1)]
    rows = tuple(_check_row(title, c, compared=True) for title, _, _, c in claims)
    links = tuple(f"{_page(cl.slug)}#{cl.anchor(n)}" if cl.slug else "" for _, cl, n, _ in claims)
    counts = "; ".join(f"{sum(c.tier == t and not c.hypothesis for *_, c in claims)} {t}" for t in TIERS)
    ours = "; ".join(f"{sum(c.tier == t and c.hypothesis for *_, c in claims)} {t}" for t in HYPOTHESIS_TIERS)
    n_ours = sum(c.hypothesis for *_, c in claims)
    return Table(CHECK_COLUMNS, rows,
                 f"Scorecard of {len(rows)} checks: {len(rows) - n_ours} claims of the paper ({counts}); {n_ours} "
                 f"hypotheses of ours ({ours})", links=links)


def _headlines(collected) -> dict:
    """Each headline label -> {design: (claim, link)}: the paper's design and the ensemble."""
    out = {}
    for _, cl in collected:
        for n, c in enumerate(cl, 1):
            if c.headline:
                out.setdefault(c.headline, {})[c.design] = (c, f"{_page(cl.slug)}#{cl.anchor(n)}" if cl.slug else "")
    return out


def _best(by: dict) -> tuple:
    """A headline's ``(check, link)`` on the best evidence: over the ensemble where it was run,
    else on the paper's design (``by``: an entry of :func:`_headlines`)."""
    return by.get(DESIGNS[1], by[DESIGNS[0]])


def bottom_line(collected: list[tuple[str, Claims]] | None = None) -> Table:
    """The paper's headline claims (those with a :attr:`~hnnbook.verdicts.Claim.headline` label),
    three columns so that every verdict is in view on a 1280 px page: the claim with the paper's
    value, linked to its check on the best evidence; the verdict with our value and interval on the
    ensemble (the data draws, fresh orbits: the best evidence); and the same on the paper's design
    (one draw, its test orbits)."""
    def cell(c):  # the verdict, then our value and its interval (beneath it, where long)
        if c is None:
            return "not run"
        text = c.ours_text
        return f"{c.tier} {text if len(text) <= SHORT_VALUE else text.replace(' [', chr(10) + '[', 1)}"

    rows, links = [], []
    for label, by in _headlines(collect() if collected is None else collected).items():
        best, link = _best(by)
        rows.append((f"{label} (paper: {best.paper_text})", cell(by.get(DESIGNS[1], (None,))[0]),
                     cell(by.get(DESIGNS[0], (None,))[0])))
        links.append(link)
    return Table(("headline claim (the paper's value)", "ours: data draws", "ours: paper's design"), tuple(rows),
                 "Headline claims over the data draws (the verdict counted) and on the paper's design",
                 links=tuple(links))


#: A value with its interval up to this long stays on one line in the bottom line.
SHORT_VALUE = 22


def headline_claims(collected) -> Claims:
    """The headline claims as judged on the best evidence: each one's ensemble check where it has
    one, else its check on the paper's design."""
    return Claims(tuple(_best(by)[0] for by in _headlines(collected).values()))


def disagreements(collected: list[tuple[str, Claims]] | None = None) -> Table:
    """Every claim of the paper our numbers do not reproduce (another magnitude, or not
    reproduced), and every hypothesis of ours they contradict, linked to its check."""
    rows, links = [], []
    for title, cl in (collect() if collected is None else collected):
        for n, c in enumerate(cl, 1):
            if c.tier in (TIERS[1], TIERS[3], HYPOTHESIS_TIERS[1]):
                rows.append(_check_row(title, c))
                links.append(f"{_page(cl.slug)}#{cl.anchor(n)}" if cl.slug else "")
    return Table(CHECK_COLUMNS, tuple(rows),
                 f"Where our numbers disagree: {len(rows)} checks", links=tuple(links))


def tiers(collected: list[tuple[str, Claims]] | None = None) -> Table:
    """The scorecard's tier counts per chapter (of ``collected``, from :func:`collect`, if given)."""
    rows = tuple((title, *(str(cl.count(t)) for t in TIERS), *(str(cl.count(t, hypotheses=True)) for t in HYPOTHESIS_TIERS),
                  str(len(cl.sanity))) for title, cl in (collect() if collected is None else collected))
    return Table(("chapter", *(f"paper: {t}" for t in TIERS), *(f"ours: {t}" for t in HYPOTHESIS_TIERS),
                  "sanity checks (not counted)"), rows, "Verdicts by chapter: the paper's claims, then our hypotheses")


def front_page(collected: list[tuple[str, Claims]] | None = None) -> Report:
    """The front page's bottom line as a report (slug ``intro``): the tables :func:`bottom_line`,
    :func:`disagreements`, :func:`tiers` and :func:`scorecard`; the headline claims as its claim
    checks (so their counts per verdict are glued as ``intro.claims_*``); the counts of every
    check by verdict (``paper_<verdict>``, ``ours_<verdict>``, spaces as underscores); and the
    verdict of each check with a :attr:`~hnnbook.verdicts.Claim.key` (``verdict_<key>``)."""
    collected = collect() if collected is None else collected
    heads = headline_claims(collected)
    every = [c for _, cl in collected for c in cl]
    values = {f"paper_{t.replace(' ', '_').replace(',', '')}": sum(c.tier == t and not c.hypothesis for c in every)
              for t in TIERS}
    values |= {f"ours_{t}": sum(c.tier == t and c.hypothesis for c in every) for t in HYPOTHESIS_TIERS}
    values |= {"n_checks": len(every), "n_paper": sum(not c.hypothesis for c in every),
               "n_ours": sum(c.hypothesis for c in every), "n_sanity": sum(len(cl.sanity) for _, cl in collected)}
    keys = [c.key for c in every if c.key]
    if len(set(keys)) != len(keys):
        twice = sorted({k for k in keys if keys.count(k) > 1})
        raise ValueError(f"Claim.key={twice[0]!r} is invalid: allowed a key no other check of the book uses "
                         f"(used more than once: {', '.join(twice)})")
    values |= {f"verdict_{c.key}": c.tier for c in every if c.key}
    pend, kep, protocol = C.data_draws(), C.kepler_draws(), C.pendulum()
    seeds = protocol.seeds
    values |= {"protocol": f"{protocol.data.n_trajectories} trajectories, {protocol.train.epochs} epochs, batch "
                           f"{protocol.train.batch_size}, Adam, float64, seeds "
                           + (f"{seeds[0]}–{seeds[-1]}" if seeds == tuple(range(seeds[0], seeds[-1] + 1))
                              else ", ".join(map(str, seeds)))}
    values |= {"n_draws": len(pend.data_seeds), "seeds": len(pend.experiment.seeds), "fresh": f"{pend.fresh:,}", "kepler_n_draws": len(kep.data_seeds),
               "kepler_fresh": f"{kep.fresh:,}",
               "designs_differ": sum(len({c.tier for c, _ in by.values()}) > 1 for by in _headlines(collected).values())}
    return Report("intro", tables={"bottom_line": bottom_line(collected), "disagreements": disagreements(collected),
                                   "tiers": tiers(collected), "scorecard": scorecard(collected)},
                  claims=heads, values=values)


#: How the ledger's interval of a check on each design is made.
INTERVAL = {DESIGNS[0]: "95 % over seeds: log-t for a mean or a ratio of means (hnnbook.analyses.tables.mean_est, "
                        "ratio_est), else a percentile bootstrap (boot)",
            DESIGNS[1]: "95 % over data draws: log-t on each draw's mean over its seeds (hnnbook.analyses.tables."
                        "draw_ratio, draw_mean, draw_seed_ratio)"}


def ledger(collected: list[tuple[str, Claims]] | None = None) -> list[dict]:
    """Every check of :data:`SCORED` as a record: chapter, anchor, statement, what is compared,
    whether it is a claim of the paper or a hypothesis of ours, the paper's value (or what the
    hypothesis expects), ours with its interval, the band "reproduced" needs, and the verdict.
    ``tests/claims_ledger.json`` is the committed copy a test holds this against, so a verdict that
    moves fails naming its claim."""
    out = []
    for title, cl in collect() if collected is None else collected:
        for n, c in enumerate(cl, 1):
            e = c.ours
            out.append({"chapter": title, "anchor": cl.anchor(n) or f"{title}-{n}", "statement": c.statement,
                        "quantity": c.quantity, "check": "hypothesis of ours" if c.hypothesis else "claim of the paper",
                        "paper": c.paper, "spread": c.spread, "expects": c.expects, "null": c.null,
                        "ours": None if e is None else [e.value, e.lo, e.hi], "band": c.band,
                        "design": c.design, "interval": INTERVAL[c.design], "verdict": c.tier})
    return out
