"""The paper's main pendulum experiment: 5 seeds x {MLP, HNN}, RK4 rollouts, the HNN under the
velocity-Verlet diagnostic, the fit, and the learned Hamiltonian on a grid.

Paper: §4.1 (fit), §4.3 (Tables 2-3), §4.4 (learned H), §4.5 (Table 4), §5 (Verlet column).
"""

from __future__ import annotations

import numpy as np
import torch

from hnnbook import config as C
from hnnbook import integrators, metrics
from hnnbook.experiments.declare import Experiment, register
from hnnbook.experiments.skeleton import STRIDE, HeldOut, by_kind_seed, fit_mse
from hnnbook.training import mse

#: The Hamiltonian grid is GRID x GRID points over the initial-condition box.
GRID = 200


def runs(cfg: C.ExperimentConfig) -> list[tuple[str, str, object]]:
    """``(run, model kind, method)``: each model under RK4, and the HNN under the Verlet diagnostic."""
    kinds = [m.kind for m in cfg.models]
    out = [(k, k, integrators.RK4_METHOD) for k in kinds]
    if "hnn" in kinds:
        out.append(("hnn_verlet", "hnn", integrators.VERLET_DIAGNOSTIC))
    return out


def compute(cfg: C.ExperimentConfig, trained: dict) -> dict:
    """The main pendulum experiment.

    Returns arrays (S seeds, M models, N test trajectories, H horizons):
        ``horizons (H,)``, ``h0 (N,)``, ``ref_drift (N, H)``; per run (:func:`runs`) ``drift``,
        ``mse`` (S, N, H), ``diverged`` (S, N), ``states`` (K, N, 2) of the first seed every
        STRIDE steps, ``energy`` (S, K, N) the true H along every seed's rollout (read them with
        :meth:`Result.rollout`); ``val_mse``, ``test_mse``, ``test_mse_true`` (M, S),
        ``cd_target_mse``, ``history (M, S, epochs, 2)``; ``t_fig (K,)``, ``states_ref (K, N, 2)``;
        and the learned-Hamiltonian grid of :func:`hamiltonian_grid`.
    """
    by = by_kind_seed(trained)
    ts = HeldOut.of(cfg)
    data, system, idx, ref, energy = ts.data, ts.system, ts.idx, ts.ref, ts.energy
    out = {"horizons": np.array(cfg.horizons), "h0": energy(ref[0]),
           "ref_drift": metrics.max_energy_drift(energy(ref), idx), "t_fig": ts.t_fig, "states_ref": ref[::STRIDE]}
    kinds = [m.kind for m in cfg.models]
    for label, kind, method in runs(cfg):
        stacked, scored = ts.score_seeds([by[kind, s].model for s in cfg.seeds], method)
        out |= {f"{n}_{label}": v for n, v in stacked.items()}
        out |= {f"states_{label}": scored[0].traj[::STRIDE],
                f"energy_{label}": np.stack([r.energy[::STRIDE] for r in scored])}
    x_te, y_te = data.pairs("test")
    f_true = system.vector_field(x_te)
    per_kind = {k: [by[k, s] for s in cfg.seeds] for k in kinds}
    out["val_mse"] = np.array([[t.best_val for t in per_kind[k]] for k in kinds])
    out["test_mse"] = np.array([fit_mse([t.model for t in per_kind[k]], x_te, y_te) for k in kinds])
    out["history"] = np.array([[t.history for t in per_kind[k]] for k in kinds])
    # the fit against the *true* field, and the error of the central-difference targets themselves
    out["test_mse_true"] = np.array([fit_mse([t.model for t in per_kind[k]], x_te, f_true) for k in kinds])
    out["cd_target_mse"] = np.array(mse(y_te, f_true))
    if "hnn" in kinds:
        out |= hamiltonian_grid(system, [t.model for t in per_kind["hnn"]], cfg.data.ic.box)
    return out


def hamiltonian_grid(system, hnns, box: float) -> dict:
    """Learned vs true Hamiltonian on a GRID x GRID grid over [-box, box]² (paper §4.4), and the
    mixed derivative ∂²Ĥ/∂q∂p, exactly 0 for the separable true H (the cause in §5).

    Returns: ``grid (G,)``; per seed ``h_rmse, h_linf, grad_err_mean, mixed_abs_mean, mixed_abs_max,
    hqq_abs_mean, hpp_abs_mean`` (S,); ``h_range``, ``grad_norm_mean`` (scalars);
    ``hhat_grid (G, G)`` (first seed, mean-centred, [i, j] = (q_i, p_j)); ``mixed_grid (G, G)``.
    """
    g = np.linspace(-box, box, GRID)
    qq, pp = np.meshgrid(g, g, indexing="ij")
    x = torch.from_numpy(np.stack([qq.ravel(), pp.ravel()], 1))
    h = system.hamiltonian(x).numpy()
    hc = h - h.mean()
    f = system.vector_field(x)
    grad_true = torch.stack([-f[:, 1], f[:, 0]], 1)  # ∇H = (∂H/∂q, ∂H/∂p) = (-ṗ, q̇)
    keys = ("h_rmse", "h_linf", "grad_err_mean", "mixed_abs_mean", "mixed_abs_max", "hqq_abs_mean", "hpp_abs_mean")
    out = {k: [] for k in keys} | {"hhat_grid": [], "mixed_grid": []}
    for m in hnns:
        with torch.no_grad():
            hh = m.hamiltonian(x).numpy()
            gh = m.grad_hamiltonian(x)
        hhc = hh - hh.mean()
        out["h_rmse"].append(np.sqrt(np.mean((hhc - hc) ** 2)))
        out["h_linf"].append(np.abs(hhc - hc).max())
        out["grad_err_mean"].append(float((gh - grad_true).norm(dim=1).mean()))
        with torch.enable_grad():
            xg = x.clone().requires_grad_(True)
            (gr,) = torch.autograd.grad(m.hamiltonian(xg).sum(), xg, create_graph=True)
            hq_row = torch.autograd.grad(gr[:, 0].sum(), xg, retain_graph=True)[0]  # (Ĥ_qq, Ĥ_qp)
            hpp = torch.autograd.grad(gr[:, 1].sum(), xg)[0][:, 1]
        mixed = hq_row[:, 1].detach().numpy()
        out["mixed_abs_mean"].append(np.abs(mixed).mean())
        out["mixed_abs_max"].append(np.abs(mixed).max())
        out["hqq_abs_mean"].append(float(hq_row[:, 0].abs().mean()))
        out["hpp_abs_mean"].append(float(hpp.abs().mean()))
        if not out["hhat_grid"]:  # the first seed's fields, for figures
            out["hhat_grid"].append(hhc.reshape(GRID, GRID))
            out["mixed_grid"].append(mixed.reshape(GRID, GRID))
    res = {k: np.array(v) for k, v in out.items()}
    res["hhat_grid"], res["mixed_grid"] = res["hhat_grid"][0], res["mixed_grid"][0]
    res |= {"grid": g, "h_range": np.array(h.max() - h.min()),
            "grad_norm_mean": np.array(float(grad_true.norm(dim=1).mean()))}
    return res


#: ``energy_<run>`` holds the true H along every seed's rollout.
EXPERIMENT = register(Experiment("pendulum", C.pendulum, compute, layout={"energy_seeds": "energy"},
                                 doc=__doc__))
run, jobs, preset = EXPERIMENT.run, EXPERIMENT.jobs, EXPERIMENT.preset
