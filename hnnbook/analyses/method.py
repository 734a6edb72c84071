"""Chapter 01: the data and the two models (paper §3.1-§3.2, Table 1), with the protocol checks."""

from __future__ import annotations

from hnnbook import paper
from hnnbook.analyses.tables import kind_index
from hnnbook.book import Claim, Claims, Estimate, Report, Sanity, Table

SLUG = "method"


def report(res) -> Report:
    """``res``: :func:`hnnbook.experiments.protocol.run`."""
    cfg = res.config
    splits = ("train", "val", "test")
    counts = dict(zip(splits, map(int, res["pairs"]), strict=False))
    n_traj = dict(zip(splits, map(int, res["trajectories"]), strict=False))
    rows = tuple((s, str(n_traj[s]), f"{counts[s]:,}", f"{paper.PAIRS[s]:,}",
                  f"[{res['h0_min'][i]:.3f}, {res['h0_max'][i]:.3f}]") for i, s in enumerate(splits))
    data_table = Table(("split", "trajectories", "pairs (ours)", "pairs (paper)", "H0 range (ours)"), rows,
                       "Central-difference pairs and initial energies per split")
    ia, ib = kind_index(cfg, "mlp"), kind_index(cfg, "hnn")
    n_par = {"mlp": int(res["n_parameters"][ia]), "hnn": int(res["n_parameters"][ib])}
    t = cfg.train
    proto = (
        ("Input", "(q, p)", "(q, p)"),
        ("Learned quantity", "vector field", "scalar Hamiltonian Ĥ"),
        ("Vector field", "direct prediction", "J∇Ĥ (closed-form input gradient)"),
        ("Loss target", "central differences", "central differences"),
        ("Architecture", f"{res['widths'][ia]}, tanh", f"{res['widths'][ib]}, tanh"),
        ("Trainable parameters (ours)", f"{n_par['mlp']:,}", f"{n_par['hnn']:,}"),
        ("Trainable parameters (paper)", f"{paper.PARAMETERS['mlp']:,}", f"{paper.PARAMETERS['hnn']:,}"),
        ("Optimiser", f"Adam, η = {t.lr:g}", f"Adam, η = {t.lr:g}"),
        ("Batch / epochs", f"{t.batch_size} / {t.epochs}", f"{t.batch_size} / {t.epochs}"),
        ("Seeds", ", ".join(map(str, cfg.seeds)), ", ".join(map(str, cfg.seeds))),
        ("Inference integrator (main)", f"RK4, Δt = {cfg.data.dt:g}", f"RK4, Δt = {cfg.data.dt:g}"),
        ("Diagnostic integrator", "—", "velocity Verlet"),
    )
    model_table = Table(("Aspect", "Model A (standard NN)", "Model B (HNN)"), proto, "Controlled comparison")
    max_h0 = float(res["h0_max"].max())
    lo, hi = float(res["h0_min"][0]), float(res["h0_max"][0])
    outside = [(split, i, h) for split in ("val", "test") for i, h in enumerate(res[f"h0_{split}"])
               if not lo <= h <= hi]
    out_table = Table(("split", "orbit", "H0", "training range"),
                      tuple((s_, str(i), f"{h:.3f}", f"[{lo:.3f}, {hi:.3f}]") for s_, i, h in outside)
                      or (("—", "—", "none", f"[{lo:.3f}, {hi:.3f}]"),),
                      "Held-out orbits outside the training energy range (the models extrapolate there)")
    ex = Estimate.exact
    built = (("70/15/15 split by trajectory gives 69,930 / 14,985 / 14,985 pairs", "training pairs",
              paper.PAIRS["train"], counts["train"], " / ".join(f"{counts[s]:,}" for s in splits) + " (train / val / test)"),
             ("Model A has 8,642 trainable parameters", "trainable parameters of the MLP", paper.PARAMETERS["mlp"],
              n_par["mlp"], f"{n_par['mlp']:,}"),
             ("Model B has 8,577 trainable parameters", "trainable parameters of the HNN", paper.PARAMETERS["hnn"],
              n_par["hnn"], f"{n_par['hnn']:,}"))
    claims = Claims((
        Claim(f"the test orbits lie in H0 ∈ [{paper.STRATIFIED['Low']['h0_range'][0]:.3f}, "
              f"{paper.STRATIFIED['High']['h0_range'][1]:.3f}] (Table 4), inside the energies the models are trained on",
              "highest test H0", paper.STRATIFIED["High"]["h0_range"][1], ex(float(res["h0_test"].max())),
              kind="plain", margin=1.05,
              note=f"our training split reaches H0 = {hi:.3f}; {len(outside)} held-out orbit(s) lie outside it "
                   "(table above); the draw is ours (DataConfig.seed = 0); the margin is ours: 5 % on an energy "
                   "bound of the draw, not the factor of 2 of a ratio"),
    ), sanity=tuple(
        Sanity(f"(paper) {text}", f"{what} equal the paper's {want:,} (fixed by construction: the split and the "
               "widths are the paper's)", ours, bool(got == want)) for text, what, want, got, ours in built) + (
        Sanity("all initial conditions are librational (H0 < 2)", "max H0 over every split < 2 (the sampler rejects "
               "H0 ≥ 2, so this cannot fail)", f"max H0 = {max_h0:.3f}", bool(max_h0 < 2)),
    ))
    return Report(SLUG, tables={"data": data_table, "models": model_table, "outside": out_table}, claims=claims,
                  values={"lr": t.lr, "beta1": t.beta1, "beta2": t.beta2, "eps": t.eps, "batch": t.batch_size,
                          "epochs": t.epochs, "n_train_pairs": counts["train"], "max_h0": max_h0, "n_outside": len(outside),
                          "train_h0_max": hi})
