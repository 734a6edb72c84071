"""Chapter 14: the non-separable, chaotic double pendulum, and the Lyapunov exponent of every test
orbit of the book's chaotic systems (paper §7, future work (c)-(d))."""

from __future__ import annotations

import numpy as np

from hnnbook import names
from hnnbook.analyses.tables import per_seed, ratio_est, setup_values
from hnnbook.book import Claim, Claims, Report, Sanity, Table, pm
from hnnbook.metrics import mean_std

SLUG = "double_pendulum"
BAND = names.BAND
run_name = names.model_with_method


def chaos_tables(chaos) -> tuple[Table, Table]:
    """Per band: energies, λ and the chaotic fraction; and each test orbit's λ(T), band by band."""
    labels = [str(x) for x in chaos["labels"]]
    t = float(chaos["t_max"])
    rows = []
    for b in labels:
        lam, ch, h0 = chaos[f"lyapunov_{b}"], chaos[f"chaotic_{b}"], chaos[f"h0_{b}"]
        rows.append((BAND[b], f"[{h0.min():.3f}, {h0.max():.3f}]", str(len(lam)), f"{np.median(lam):.3f}",
                     f"[{lam.min():.3f}, {lam.max():.3f}]", f"{int(ch.sum())} of {len(ch)} ({ch.mean():.0%})"))
    summary = Table(("band", "test-orbit H0", "orbits", "median λ", "range of λ", "chaotic"), tuple(rows),
                    f"Maximal Lyapunov exponent λ of the true system over T = {t:g}, per band (chaotic: λ(T) > "
                    "0.02 and within 25 % of λ(T/2), our classification)")
    n = max(len(chaos[f"lyapunov_{b}"]) for b in labels)
    per = []
    for i in range(n):
        cells = []
        for b in labels:
            lam, half, ch = chaos[f"lyapunov_{b}"], chaos[f"half_{b}"], chaos[f"chaotic_{b}"]
            cells.append(f"{lam[i]:.3f} ({half[i]:.3f}){' ✓' if ch[i] else ''}" if i < len(lam) else "—")
        per.append((str(i + 1), *cells))
    orbits = Table(("test orbit", *(BAND[b] for b in labels)), tuple(per),
                   f"Each test orbit's λ(T = {t:g}), with λ(T/2) in brackets; ✓: chaotic")
    return summary, orbits


def report(res, chaos) -> Report:
    """``res``: the double-pendulum result; ``chaos``: the Lyapunov exponents (both bands are among its labels)."""
    hs = [float(h) for h in res["horizons"]]
    i = len(hs) - 1
    runs = [str(r) for r in res["runs"]]
    summary, orbits = chaos_tables(chaos)
    tables = {"chaos": summary, "orbits": orbits}
    claims, values = [], {}
    oq = "open question of the paper (§7 (c)-(d)), which reports no number"
    for band in (str(b) for b in res["labels"]):
        p = f"{band}__"
        drift = {r: per_seed(res[f"{p}drift_{r}"])[:, i] for r in runs}  # (S,) at the last horizon
        mse10 = {r: per_seed(res[f"{p}mse_{r}"])[:, hs.index(10.0) if 10.0 in hs else i] for r in runs}
        valid = {r: res[f"{p}valid_{r}"].mean(1) for r in runs}
        lam = chaos[f"lyapunov_double_pendulum_{band}"]
        t_lyap = float(np.median(1.0 / lam))
        rows = [(run_name(r), pm(*mean_std(drift[r])), pm(*mean_std(mse10[r])), pm(*mean_std(valid[r])),
                 f"{valid[r].mean() / t_lyap:.2g}", f"{float(res[f'{p}evals_{r}']):.3g}") for r in runs]
        tables[band] = Table(("model + integrator", f"energy drift, T = {hs[i]:g}", "trajectory MSE, T = 10",
                              "valid-prediction time", "in Lyapunov times", "field evals / step"), tuple(rows),
                             f"Double pendulum, {band} band: mean ± std over seeds (valid: ‖x̂ − x‖ ≤ 0.1; the "
                             f"median Lyapunov time 1/λ of its test orbits is {t_lyap:.3g}; the true system from a "
                             f"10⁻⁸ perturbed start stays valid {res[f'{p}valid_true'].mean():.3g})")
        claims += [
            Claim(f"({band} band) a separable architecture misfits a non-separable H: the separable HNN drifts "
                  "more than the generic HNN", f"separable HNN over HNN drift at T = {hs[i]:g}, both RK4", None,
                  ratio_est(drift["separable_hnn_rk4"], drift["hnn_rk4"]), null=1.0, kind="ratio", note=oq,
                  expects=">", key=f"dp_separable_{band}"),
            Claim(f"({band} band) a symplectic method for general H beats RK4 on the generic HNN: implicit midpoint",
                  f"HNN drift at T = {hs[i]:g}: implicit midpoint over RK4", None,
                  ratio_est(drift["hnn_implicit_midpoint"], drift["hnn_rk4"]), null=1.0, kind="ratio", note=oq,
                  expects="<", key=f"dp_imr_{band}"),
            Claim(f"({band} band) a symplectic method for general H beats RK4 on the generic HNN: Tao",
                  f"HNN drift at T = {hs[i]:g}: Tao over RK4", None,
                  ratio_est(drift["hnn_tao"], drift["hnn_rk4"]), null=1.0, kind="ratio", note=oq, expects="<",
                  key=f"dp_tao_{band}"),
            Claim(f"({band} band) the HNN's bounded-drift advantage over the MLP survives", 
                  f"ratio of mean drift MLP/HNN at T = {hs[i]:g}, both RK4", None,
                  ratio_est(drift["mlp_rk4"], drift["hnn_rk4"]), null=1.0, kind="ratio", note=oq, expects=">",
                  key=f"dp_advantage_{band}"),
        ]
        values |= {f"{band}_sep_over_hnn": float(drift["separable_hnn_rk4"].mean() / drift["hnn_rk4"].mean()),
                   f"{band}_imr_over_rk4": float(drift["hnn_implicit_midpoint"].mean() / drift["hnn_rk4"].mean()),
                   f"{band}_tao_over_rk4": float(drift["hnn_tao"].mean() / drift["hnn_rk4"].mean()),
                   f"{band}_mlp_over_hnn": float(drift["mlp_rk4"].mean() / drift["hnn_rk4"].mean()),
                   f"{band}_valid_hnn": float(valid["hnn_rk4"].mean()), f"{band}_t_lyap": t_lyap,
                   f"{band}_valid_sep": float(valid["separable_hnn_rk4"].mean()),
                   f"{band}_valid_mlp": float(valid["mlp_rk4"].mean()),
                   f"{band}_valid_true": float(res[f"{p}valid_true"].mean()),
                   f"{band}_hnn_drift": float(drift["hnn_rk4"].mean()), f"{band}_mlp_drift": float(drift["mlp_rk4"].mean()),
                   f"{band}_sep_drift": float(drift["separable_hnn_rk4"].mean()),
                   f"{band}_chaotic": float(chaos[f"chaotic_double_pendulum_{band}"].mean())}
        band_cfg = dict(zip(res.config.labels, res.config.bands, strict=True))[band]
        values |= {f"{band}_{k}": v for k, v in setup_values(band_cfg).items()}
    labels = [str(x) for x in chaos["labels"]]
    values |= {f"chaotic_{b}": float(chaos[f"chaotic_{b}"].mean()) for b in labels}
    reg, cha = chaos["chaotic_double_pendulum_regular"], chaos["chaotic_double_pendulum_chaotic"]
    sanity = (Sanity("(ours) the bands are what their names say: the regular band's test orbits are mostly regular "
                     "and the chaotic band's mostly chaotic", "chaotic fraction < 1/2 in the regular band and > 1/2 "
                     "in the chaotic band", f"{reg.mean():.0%} and {cha.mean():.0%}",
                     bool(reg.mean() < 0.5 < cha.mean())),)
    return Report(SLUG, tables=tables, claims=Claims(tuple(claims), sanity=sanity), values=values)
