"""The paper's §6 Kepler experiment: 5 seeds x {MLP, HNN}, RK4 rollouts to T = 10 (Table 7, Figure 9)."""

from __future__ import annotations

import numpy as np
import torch

from hnnbook import config as C
from hnnbook import metrics
from hnnbook.experiments.declare import Experiment, register
from hnnbook.experiments.skeleton import STRIDE, HeldOut, by_kind_seed, fit_mse


def compute(cfg: C.ExperimentConfig, trained: dict) -> dict:
    """Both models under RK4 on the Kepler test orbits.

    Returns arrays (S seeds, N test trajectories, H horizons): ``horizons``; ``ref_drift``,
    ``ref_dL`` (N, H) for RK4 on the true field; per model ``k``: ``mse``, ``drift``, ``dL``
    (S, N, H), NaN where that rollout had diverged by then, ``diverged`` (S, N), the time of
    divergence (inf: never), ``states`` (K, N, 6) and ``energy``, ``L`` along the first seed's
    rollout (read them with :meth:`Result.rollout`); ``test_mse`` (M, S); ``t_fig``,
    ``states_ref``, ``energy_ref``, ``L_ref``. A rollout has diverged where it leaves the bounds of
    :func:`hnnbook.metrics.divergence_index` or comes closer to the origin than the system's
    ``divergence_radius``.
    """
    by = by_kind_seed(trained)
    ts = HeldOut.of(cfg)
    data, system, idx, ref, energy = ts.data, ts.system, ts.idx, ts.ref, ts.energy

    def ang(s):
        return system.angular_momentum(torch.from_numpy(s)).numpy()

    out = {"horizons": np.array(cfg.horizons), "ref_drift": metrics.max_energy_drift(energy(ref), idx),
           "ref_dL": metrics.max_vector_drift(ang(ref), idx), "t_fig": ts.t_fig,
           "states_ref": ref[::STRIDE], "energy_ref": energy(ref)[::STRIDE], "L_ref": ang(ref)[::STRIDE]}
    x_te, y_te = data.pairs("test")
    for m in cfg.models:
        k = m.kind
        stacked, scored = ts.score_seeds([by[k, s].model for s in cfg.seeds])
        stacked["dL"] = np.stack([ts.angular_drift(r) for r in scored])
        with np.errstate(all="ignore"):
            first_L = ang(scored[0].traj)
        out |= {f"states_{k}": scored[0].traj[::STRIDE], f"energy_{k}": scored[0].energy[::STRIDE],
                f"L_{k}": first_L[::STRIDE]}
        out |= {f"{n}_{k}": v for n, v in stacked.items()}
    out["test_mse"] = np.array([fit_mse([by[m.kind, s].model for s in cfg.seeds], x_te, y_te) for m in cfg.models])
    return out


#: ``energy_<run>`` holds the true H along the first seed's rollout, ``L_<run>`` its angular momentum.
EXPERIMENT = register(Experiment("kepler", C.kepler, compute,
                                 layout={"energy": "energy", "angular_momentum": "L", "dL": "dL"}, doc=__doc__))
run, jobs, preset = EXPERIMENT.run, EXPERIMENT.jobs, EXPERIMENT.preset
