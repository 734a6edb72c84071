"""Chapter 13: headline ratios with their uncertainty: the ratio of means (the paper's), per-seed
paired ratios with a 95 % bootstrap CI, and σ/μ across seeds of each model."""

from __future__ import annotations

import numpy as np

from hnnbook import paper
from hnnbook.analyses.tables import (
    boot,
    bootstrap_ratio,
    coverage,
    draw_mean,
    draw_ratio,
    draw_values,
    horizon_index,
    per_seed,
    ratio_est,
    setup_values,
)
from hnnbook.book import Claim, Claims, Report, Table, pm, reported, times
from hnnbook.metrics import cv, mean_std, nanmean

SLUG = "statistics"


def report(pend, kep, draws=None, roundoff=None, kepler_draws=None, *, seed: int = 0, coverage: bool = True) -> Report:
    """``pend``, ``kep``: the pendulum and Kepler results; ``draws``: the data-draw ensemble
    (:mod:`hnnbook.experiments.data_draws`), ``roundoff`` the round-off ensemble
    (:mod:`hnnbook.experiments.roundoff`) and ``kepler_draws`` Kepler's data-draw ensemble, each
    optional; ``seed``: the bootstrap generator's; ``coverage``: with the coverage study's table
    and values (:func:`coverage_table`, most of this report's cost; no claim reads it, so the
    scorecard leaves it out)."""
    rows = []
    ss = pend.config.seeds
    listed = f"{ss[0]}-{ss[-1]}" if list(ss) == list(range(ss[0], ss[-1] + 1)) else ", ".join(map(str, ss))
    paired = (f"the same training seeds {listed} on both systems, resampled together" if ss == kep.config.seeds
              else "each system's own training seeds, resampled together in pairs")
    ip, ik = len(pend["horizons"]) - 1, len(kep["horizons"]) - 1
    pa, pb = pend.rollout("mlp"), pend.rollout("hnn")
    ka, kb = kep.rollout("mlp"), kep.rollout("hnn")
    items = [("pendulum", f"T = {pend['horizons'][ip]:g}", "energy drift", per_seed(pa.drift)[:, ip],
              per_seed(pb.drift)[:, ip], times(paper.DRIFT["ratio_100"])),
             ("pendulum", f"T = {pend['horizons'][ip]:g}", "trajectory MSE", per_seed(pa.mse)[:, ip],
              per_seed(pb.mse)[:, ip], times(paper.TRAJ_MSE["ratio"][-1]))]
    for m, label in (("drift", "energy drift"), ("dL", "ang. mom. drift"), ("mse", "trajectory MSE")):
        p = paper.KEPLER[m][-1][2]
        items.append(("Kepler", f"T = {kep['horizons'][ik]:g}", label, per_seed(getattr(ka, m))[:, ik],
                      per_seed(getattr(kb, m))[:, ik], f"{p[0]:.1f} ± {p[1]:.1f}"))
    for sysname, t, label, a, b, paper_v in items:
        mean_r, lo, hi = bootstrap_ratio(a, b, seed=seed)
        rows.append((sysname, t, label, times(a.mean() / b.mean()), f"{mean_r:.3g}", f"[{lo:.3g}, {hi:.3g}]",
                     f"{cv(a):.0%}", f"{cv(b):.0%}", paper_v))
    table = Table(("system", "horizon", "metric", "ratio of means", "mean per-seed ratio", "95% bootstrap CI",
                   "σ/μ MLP", "σ/μ HNN", "paper"), tuple(rows),
                  f"Headline ratios A/B with uncertainty over the {len(items[0][3])} seeds")
    kd_a, kd_b = items[2][3], items[2][4]
    pd_a, pd_b = items[0][3], items[0][4]
    claims = Claims((
        Claim("on Kepler the HNN's drift advantage is 'slightly smaller' than on the pendulum",
              "Kepler's mean per-seed drift ratio over the pendulum's ratio of mean drift at the last horizons",
              paper.KEPLER["drift"][-1][2][0] / paper.DRIFT["ratio_100"],
              boot(lambda ka_, kb_, pa_, pb_: (ka_ / kb_).mean() / (pa_.mean() / pb_.mean()), kd_a, kd_b, pd_a, pd_b),
              null=1.0, kind="ratio", note=paired),
    ))
    tables = {"stats": table}
    values = {"seeds": len(pend.config.seeds)}
    if draws is not None:
        tables["draws"], tables["spread"], more = draws_tables(draws)
        values |= more
        dc = draws.config
        values |= {f"draw_{k}": v for k, v in setup_values(dc.experiment).items()}
        values |= {"data_seeds": ", ".join(map(str, dc.data_seeds)), "fresh": f"{dc.fresh:,}", "fresh_seed": dc.fresh_seed,
                   "outside_first_draw": int((~draws["in_range"][0]).sum())}
        tables["fit_draws"], more = fit_table(draws)
        values |= more
    if kepler_draws is not None:
        kh = float(kepler_draws["horizons"][-1])
        # the paper's ratio of means (its A over its B): what these tables compute per draw
        at = paper.KEPLER_HORIZONS.index(kh) if kh in paper.KEPLER_HORIZONS else None
        heads = tuple((m, kh, paper.KEPLER[m][at][0][0] / paper.KEPLER[m][at][1][0] if at is not None else float("nan"))
                      for m in ("drift", "dL", "mse"))
        tables["kepler_draws"], tables["kepler_spread"], more = draws_tables(kepler_draws, headlines=heads)
        values |= {f"kepler_{k}": v for k, v in more.items()}
        kc = kepler_draws.config
        values |= {"kepler_data_seeds": ", ".join(map(str, kc.data_seeds)), "kepler_fresh": f"{kc.fresh:,}",
                   "kepler_test_orbits": int(kepler_draws["in_range"].shape[1]),
                   "kepler_outside": int((~kepler_draws["in_range"]).sum()),
                   "kepler_fresh_diverged": int(kepler_draws["fresh_diverged"].sum()),
                   "kepler_fresh_scored": int(np.prod(kepler_draws["fresh_diverged"].shape)) * kc.fresh}
    if roundoff is not None:
        tables["roundoff"], tables["roundoff_spread"], more = draws_tables(roundoff, member="engines")
        values |= {f"roundoff_{k}": v for k, v in more.items()}
    if coverage:
        tables["coverage"], more = coverage_table(len(pend.config.seeds))
        values |= more
    return Report(SLUG, tables=tables, claims=claims, values=values)


#: The seed spreads (σ/μ) the coverage table simulates: the HNN's and the MLP's at T = 100 in the
#: paper (42 %, 85 %), and a heavier tail (130 %).
COVERAGE_CVS = (0.42, 0.85, 1.3)


def coverage_table(n_seeds: int):
    """How often a nominal 95 % interval covers the truth at ``n_seeds`` seeds, simulated
    (:func:`hnnbook.analyses.tables.coverage`, 2,000 experiments each): the book's log-t intervals
    against the percentile bootstrap it used before, for a mean and for a ratio of means."""
    rows, values = [], {}
    cases = (("mean", "mean", 0.0), ("ratio of means, independent seeds", "ratio", 0.0),
             ("ratio of means, seeds correlated (ρ = 0.7)", "ratio", 0.7))
    for label, which, rho in cases:
        for spread in COVERAGE_CVS:
            got = {m: coverage(spread, which=which, method=m, n=n_seeds, rho=rho) for m in ("log-t", "percentile")}
            rows.append((label, f"{spread:.0%}", f"{got['log-t']:.1%}", f"{got['percentile']:.1%}"))
            values[f"cov_{which}_{int(rho * 10)}_{int(spread * 100)}"] = got["log-t"]
            values[f"pct_{which}_{int(rho * 10)}_{int(spread * 100)}"] = got["percentile"]
    for name, prefix in (("cov", "cov_"), ("pct", "pct_")):
        got = [v for k, v in values.items() if k.startswith(prefix)]
        values[f"{name}_min"], values[f"{name}_max"] = min(got), max(got)
    return Table(("estimate", "seed spread σ/μ", "log-t (the book's)", "percentile bootstrap (before)"), tuple(rows),
                 f"Coverage of a nominal 95% interval at {n_seeds} seeds, simulated: 2,000 experiments of lognormal "
                 "seeds each (simulation standard error about 0.5 percentage points)"), values


#: The headline ratios the data-draw tables follow: (metric, horizon, the paper's value).
HEADLINES = (("drift", 100.0, paper.DRIFT["ratio_100"]), ("mse", 100.0, paper.TRAJ_MSE["ratio"][-1]))


#: How the tables name a metric.
SHORT = {"drift": "drift", "mse": "traj. MSE", "dL": "ang. mom. drift"}


def draws_tables(draws, member: str = "data_seeds", headlines=HEADLINES):
    """Per member of an ensemble (a draw of the data, or an engine): the ``headlines`` ratios
    ((metric, horizon, the paper's value)) on its test orbits and on its fresh set, with intervals
    over training seeds; across members: their spread against the spread over training seeds."""
    kinds = list(draws["kinds"])
    ia, ib = kinds.index("mlp"), kinds.index("hnn")
    hs = [float(h) for h in draws["horizons"]]
    rows, spread, values = [], [], {}
    per = {}
    for d, ds in enumerate(draws[member]):
        cells = []
        for metric, h, _ in headlines:
            j = horizon_index(draws, h)
            test = draws[f"test_{metric}"][d, :, :, :, j]  # (M, S, N)
            for where, a, b in (("test", np.nanmean(test[ia], 1), np.nanmean(test[ib], 1)),
                                ("fresh", draws[f"fresh_{metric}"][d, ia, :, j], draws[f"fresh_{metric}"][d, ib, :, j])):
                e = ratio_est(a, b)
                per.setdefault((metric, where), []).append(e)
                cells.append(e.text("ratio"))
        n_out = int((~draws["in_range"][d]).sum())
        rows.append((str(ds), f"{n_out} of {draws['in_range'].shape[1]}", *cells))
    what = "data draw" if member == "data_seeds" else "engine"
    heads = ("data seed" if member == "data_seeds" else "engine", "test orbits outside training H0")
    heads += tuple(f"{SHORT[m]} A/B, {w}" for m, _, _ in headlines for w in ("test", "fresh"))
    t_draws = Table(heads, tuple(rows), f"Headline ratios of means at T = {hs[-1]:g} per {what} (95% interval over "
                    f"training seeds): on the {draws['in_range'].shape[1]} test orbits and on a fresh set of initial "
                    "conditions within the training energies")
    for (metric, where), ests in per.items():
        v = np.array([e.value for e in ests])
        within = np.median([np.log10(e.hi / e.lo) for e in ests])
        p = dict((m, pv) for m, _, pv in headlines)[metric]
        inside = sum(e.lo <= p <= e.hi for e in ests)
        spread.append((f"{SHORT[metric]} A/B, {where}", f"{v.min():.3g}× – {v.max():.3g}×",
                       f"{np.log10(v.max() / v.min()):.2f}", f"{within:.2f}", times(p), f"{inside} of {len(ests)}"))
        values[f"{metric}_{where}_min"], values[f"{metric}_{where}_max"] = float(v.min()), float(v.max())
    t_spread = Table(("headline ratio", f"range over {what}s", f"decades spanned by the {what}s",
                      f"median decades of one {what}'s seed interval", "paper",
                      f"{what}s whose interval holds the paper's"),
                     tuple(spread), f"What moves a headline ratio: the {what} against the training seed "
                     f"({len(draws[member])} {what}s × {draws['fit_test_mse'].shape[2]} seeds)")
    values["n_draws"] = len(draws[member])
    return t_draws, t_spread, values


def fit_table(draws):
    """The fit (paper §4.1) on every data draw: each model's test and best-validation derivative
    MSE, mean ± std over its seeds, on the draw's own test split, with the ratio of means; then the
    pooled estimate over the draws (:func:`hnnbook.analyses.tables.draw_mean`, ``draw_ratio``) and
    the paper's values."""
    rows = []
    for d, ds in enumerate(draws["data_seeds"]):
        cells = []
        for name in ("fit_test_mse", "val_mse"):
            a, b = (draw_values(draws, name, k)[d] for k in ("mlp", "hnn"))
            cells += [pm(*mean_std(a)), pm(*mean_std(b)), ratio_est(a, b).text("ratio")]
        rows.append((str(ds), *cells))
    pooled = []
    for name in ("fit_test_mse", "val_mse"):
        pooled += [draw_mean(draws, name, "mlp").text(), draw_mean(draws, name, "hnn").text(),
                   draw_ratio(draws, name).text("ratio")]
    rows.append(("all draws (95% interval over draws)", *pooled))
    F = paper.FIT
    rows.append(("paper (one draw)", reported(*F["test"]["mlp"]), reported(*F["test"]["hnn"]),
                 times(F["test"]["mlp"][0] / F["test"]["hnn"][0]), reported(*F["val"]["mlp"]), reported(*F["val"]["hnn"]),
                 times(F["val"]["mlp"][0] / F["val"]["hnn"][0])))
    test_a = nanmean(draw_values(draws, "fit_test_mse", "mlp"), 1)
    values = {"fit_mlp_min": float(test_a.min()), "fit_mlp_max": float(test_a.max()),
              "fit_mlp_worst_draw": str(draws["data_seeds"][int(np.argmax(test_a))])}
    return Table(("data seed", "A test", "B test", "A/B test", "A best val.", "B best val.", "A/B best val."), tuple(rows),
                 "Derivative MSE per data draw, mean ± std over seeds on the draw's own test split (ratio of means "
                 "with its 95% interval over seeds)"), values
