"""Chapter 15: the baselines the paper names (§7, limitation (ii)), SympNets and a Lagrangian network,
beside the MLP, the HNN and the separable HNN under one protocol."""

from __future__ import annotations

import numpy as np

from hnnbook import config as C
from hnnbook import names, systems
from hnnbook.analyses.tables import describe_model, per_seed, ratio_est, setup_values
from hnnbook.book import Claim, Claims, Report, Sanity, Table, pm, sci
from hnnbook.metrics import mean_std

SLUG = "baselines"
#: The baselines the paper names, in the order the chapter discusses them.
BASELINES = ("g_sympnet", "la_sympnet", "lnn")
#: Largest |JᵀΩJ − Ω| a trained SympNet map may show and still be symplectic to round-off.
ROUNDOFF = 1e-10
#: The largest fraction of an LNN's rollout states at which its guard may act (our threshold).
GUARDED_LIMIT = 0.01


def guard_scans(scans: dict[str, dict]) -> Table:
    """The LNN's guard, learning-rate and initialisation scans (``scans``: file name -> its JSON, as
    :func:`hnnbook.studies.lnn_scans` reads them): per run the system, Adam's rate, the initial weights' scale (first
    layer a, hidden layers h; ``default`` is PyTorch's), the guard, the validation loss after the
    first epoch and at its best, the fraction of validation states where the guard set the field and
    the median smallest |eigenvalue| of ∂²L̂/∂q̇² there, and where M is definite at initialisation
    (a scan that did not record a column shows —). The initialisation scan's unscaled runs repeat
    the guard scan's (the same numbers: a check of the scan)."""
    rows, epochs = [], set()
    for d in scans.values():
        epochs.add(d["epochs"])
        system = d.get("system", "pendulum")
        for r in d["rows"]:
            eig = r.get("median_min_eig")
            init = f"a = {r['a']:g}, h = {r['h']:g}" if "a" in r else "default"
            rows.append((system, f"{r.get('lr', d.get('book_lr', C.TrainConfig().lr)):g}", init, f"{r['guard']:g}",
                         sci(r['val_first']), sci(r['val_min']), f"{r['guard_active']:.0%}",
                         "—" if eig is None else sci(eig, 2),
                         f"{r['init']['definite']:.0%}" if "init" in r else "—"))
    return Table(("system", "learning rate", "initial weights", "guard g", "val. loss, epoch 1", "best val. loss", "guard active",
                  "median min |eig M|", "M definite at init"), tuple(rows),
                 f"The LNN's guard, learning-rate and initialisation scans (tools/lnn_guard.py and "
                 f"lnn_init.py: seed 42, "
                 f"{', '.join(map(str, sorted(epochs)))} epochs, validation data only; files {', '.join(scans)} in "
                 "data/studies): the book's protocol is learning rate 0.001, the default initialisation "
                 "and guard 0.01")


def _side(e) -> str:
    """Where a ratio's 95 % interval lies against 1, in words for the chapter's prose."""
    if e.lo > 1.0:
        return "above one"
    if e.hi < 1.0:
        return "below one"
    return "across one"


def _part(res, system: str):
    """Tables, checks, sanity checks and glued values of one system's baselines result (``system``
    names it in the text: ``"pendulum"``, ``"kepler"``, ``"double pendulum, regular band"``)."""
    cfg = res.config
    dim = systems.get(cfg.data.system).dim
    title = system[0].upper() + system[1:]
    kinds = [str(k) for k in res["kinds"]]
    base = tuple(k for k in BASELINES if k in kinds)
    hs = [float(h) for h in res["horizons"]]
    i = len(hs) - 1
    drift = {k: per_seed(res[f"drift_{k}"]) for k in kinds}     # (S, H)
    mse = {k: per_seed(res[f"mse_{k}"]) for k in kinds}
    valid = {k: res[f"valid_{k}"].mean(1) for k in kinds}       # (S,)
    secs = {k: res[f"train_seconds_{k}"] for k in kinds}
    name = names.MODEL

    models = Table(
        ("model", "architecture", "parameters", "rolled out by", "evaluations / step", "best val. loss",
         "training time / model", "trained on"),
        tuple((name[k], describe_model(k, cfg, dim), f"{int(res[f'n_parameters_{k}']):,}", names.ROLLOUT[k],
               f"{float(res[f'evals_{k}']):g}", pm(*mean_std(res[f"best_val_{k}"])),
               f"{np.median(secs[k]) / 60:.1f} min", ", ".join(str(c) for c in res[f"cpu_{k}"])) for k in kinds),
        f"{title}: the models, their parameters, rollout, best validation loss (mean ± std over seeds; the "
        "SympNets' is the forward-difference loss of their map, the others' the central-difference loss of "
        "their field), the median training time per model on one core and the CPU it ran on (from each "
        "model's sidecar)")
    cols = tuple(f"T = {h:g}" for h in hs)
    drift_table = Table(("model", *cols), tuple((name[k], *(pm(*mean_std(drift[k][:, j])) for j in range(len(hs))))
                                               for k in kinds),
                        f"{title}: maximum energy drift in the true H up to each horizon, mean ± std over seeds "
                        f"(RK4 on the true field: {sci(res['ref_drift'].mean(0)[i])} at T = {hs[i]:g})")
    mse_table = Table(("model", *cols), tuple((name[k], *(pm(*mean_std(mse[k][:, j])) for j in range(len(hs))))
                                             for k in kinds),
                      f"{title}: trajectory MSE against the RK4 reference at each horizon, mean ± std over seeds")
    n_total = res[f"diverged_{kinds[0]}"].size
    valid_table = Table(("model", "valid-prediction time", "rollouts diverged"),
                        tuple((name[k], pm(*mean_std(valid[k])),
                               f"{int(np.isfinite(res[f'diverged_{k}']).sum())} of {n_total}") for k in kinds),
                        f"{title}: valid-prediction time (first ‖x̂ − x‖ > 0.1; the whole span T = "
                        f"{hs[i]:g} if never), mean ± std over seeds, and rollouts that diverged")

    oq = "the paper names these baselines (§7 (ii)) and reports no number for them"
    at = f"at T = {hs[i]:g}, {system}"
    claims = []  # the paper's headline (MLP over HNN) is judged in chapters 03 and 09, not counted twice here
    d_est = {k: ratio_est(drift[k][:, i], drift["hnn"][:, i]) for k in ("separable_hnn", *base)}
    m_est = {k: ratio_est(mse[k][:, i], mse["hnn"][:, i]) for k in base}
    for k in ("separable_hnn", *base):
        claims.append(Claim(f"the HNN's energy advantage holds against the {name[k]} ({system})",
                            f"ratio of mean drift {name[k]}/HNN {at}", None, d_est[k], null=1.0, kind="ratio",
                            note=oq, expects=">"))
    for k in base:
        claims.append(Claim(f"the HNN's trajectory accuracy holds against the {name[k]} ({system})",
                            f"ratio of mean trajectory MSE {name[k]}/HNN {at}", None, m_est[k], null=1.0,
                            kind="ratio", note=oq, expects=">"))

    defects = {k: float(res[f"symplectic_{k}"].max()) for k in base if f"symplectic_{k}" in res}
    counts = {k: int(res[f"n_parameters_{k}"]) for k in kinds}
    matched = [(b, a) for b, a in (("g_sympnet", "mlp"), ("lnn", "hnn")) if b in kinds]
    sanity = [
        Sanity(f"(ours, {system}) every trained SympNet map is symplectic to round-off at the test initial "
               "conditions (a property of the architecture: it cannot fail, so it checks the code)",
               f"max |JᵀΩJ − Ω| ≤ {ROUNDOFF:g}", ", ".join(f"{name[k]} {sci(v, 2)}" for k, v in defects.items()),
               all(v <= ROUNDOFF for v in defects.values())),
        Sanity(f"(ours, {system}) the {' and the '.join(name[b] for b, _ in matched)} "
               f"{'is' if len(matched) == 1 else 'are'} parameter-matched to the "
               f"{' and the '.join(name[a] for _, a in matched)} within 1 %",
               "|count − matched count| / matched count",
               "; ".join(f"{name[b]} {counts[b]:,} vs {name[a]} {counts[a]:,}" for b, a in matched),
               all(abs(counts[b] - counts[a]) <= 0.01 * counts[a] for b, a in matched)),
    ]
    m = {k: float(drift[k][:, i].mean()) for k in kinds}
    values = {f"{k}_over_hnn": m[k] / m["hnn"] for k in kinds}
    values |= {f"mse_{k}_over_hnn": float(mse[k][:, i].mean() / mse["hnn"][:, i].mean()) for k in kinds}
    values |= {f"valid_{k}": float(valid[k].mean()) for k in kinds}
    values |= {f"minutes_{k}": float(np.median(secs[k]) / 60) for k in kinds}
    values |= {f"params_{k}": counts[k] for k in kinds}
    values |= {f"drift_{k}": m[k] for k in kinds}
    values |= {f"diverged_{k}": int(np.isfinite(res[f"diverged_{k}"]).sum()) for k in kinds}
    values |= {f"best_val_{k}": float(np.mean(res[f"best_val_{k}"])) for k in kinds}
    values["rollouts"] = n_total
    values["train_pairs"] = cfg.data.split_counts[0] * (cfg.data.n_steps - 1)
    hidden = {m.kind: m.sizes for m in cfg.models}
    la = hidden["la_sympnet"]
    values["la_per_layer"] = la[0] * dim * dim + 3 * dim    # one layer: m sublayers of d² and 3d more
    values["la_layers_to_match"] = round(counts["mlp"] / values["la_per_layer"])
    values["h0_min"], values["h0_max"] = float(np.min(res["h0"])), float(np.max(res["h0"]))
    # the protocol and architectures the prose names, from the config (so a changed setting changes the text)
    widths = {k: "/".join(str(n) for n in dict.fromkeys(h)) for k, h in hidden.items()}
    values |= {k: v for k, v in setup_values(cfg).items() if k not in values}  # params_<kind> from the result
    values |= {"g_modules": len(hidden["g_sympnet"]), "g_width": widths["g_sympnet"], "la_layers": len(la),
               "la_sublayers": widths["la_sympnet"]}
    for what, est in (("drift", d_est), ("mse", m_est)):
        for k, e in est.items():
            values[f"{what}_{k}_vs_hnn"] = e.text("ratio")
            values[f"{what}_{k}_side"] = _side(e)
    values["test_orbits"] = int(res[f"diverged_{kinds[0]}"].shape[1])
    if "lnn" in kinds:
        guarded = res["guarded_lnn"]
        sanity.append(Sanity(
            f"(ours, {system}) the LNN is a Lagrangian model along its rollouts: its field there is the "
            "Euler–Lagrange solution, not the singular-Hessian guard's (this one can fail: it checks our guard)",
            f"guard active at under {GUARDED_LIMIT:.0%} of the rollout states, every seed",
            f"active at {guarded.mean():.1%} of them (per seed {', '.join(f'{g:.0%}' for g in guarded)}); "
            f"median smallest |∂²L̂/∂q̇²| {sci(float(np.median(res['hessian_lnn'])), 2)} against the guard "
            f"{float(res['lnn_guard']):g}", bool((guarded < GUARDED_LIMIT).all())))
        values["lnn_guard"] = float(res["lnn_guard"])
        values["lnn_guarded"] = float(guarded.mean())
        values["lnn_hessian"] = float(np.median(res["hessian_lnn"]))
        values["lnn_is_lagrangian"] = "holds" if (guarded < GUARDED_LIMIT).all() else "fails"
    best = min(kinds, key=m.get)
    values["best_drift"] = name[best]
    values["best_drift_valid"] = float(valid[best].mean())   # whether the lowest drift came with a fit
    values["best_valid"] = name[max(kinds, key=lambda k: valid[k].mean())]
    tables = {"models": models, "drift": drift_table, "mse": mse_table, "valid": valid_table}
    return tables, claims, sanity, values


def report(pendulum, kepler=None, double_pendulum=None) -> Report:
    """The chapter's report: the pendulum's tables and checks, then Kepler's (tables
    ``kepler_<name>``, values ``kepler_<key>``) and the double pendulum's per band ``b``
    (``double_pendulum`` a dict band -> result; tables and values ``dp_<b>_<name>``), each when its
    result is given."""
    tables, claims, sanity, values = _part(pendulum, "pendulum")
    others = [("kepler", "kepler", kepler)] if kepler is not None else []
    others += [(f"dp_{b}", f"double pendulum, {b} band", r) for b, r in (double_pendulum or {}).items()]
    for prefix, system, res in others:
        kt, kc, ks, kv = _part(res, system)
        tables |= {f"{prefix}_{k}": v for k, v in kt.items()}
        claims, sanity = claims + kc, sanity + ks
        values |= {f"{prefix}_{k}": v for k, v in kv.items()}
    return Report(SLUG, tables=tables, claims=Claims(tuple(claims), sanity=tuple(sanity)), values=values)
