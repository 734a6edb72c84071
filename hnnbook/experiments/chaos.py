"""How chaotic the test sets are: the maximal Lyapunov exponent of the true system along every
test orbit of each band (paper §7: chaos measured, not asserted). Nothing is trained."""

from __future__ import annotations

import numpy as np

from hnnbook import config as C
from hnnbook.data import generate
from hnnbook.experiments.declare import Experiment, no_jobs, register
from hnnbook.lyapunov import max_lyapunov


def compute(cfg: C.ChaosConfig, trained: dict) -> dict:
    """Returns arrays, per band label ``b``: ``lyapunov_<b>`` λ(T) and ``half_<b>`` λ(T/2) per
    test orbit ``(N,)``, ``chaotic_<b>`` the classification (:meth:`hnnbook.lyapunov.Lyapunov.chaotic`
    with the config's thresholds), ``h0_<b>`` the orbits' energies; ``labels`` and ``t_max``."""
    out = {"labels": np.array(cfg.labels), "t_max": np.array(cfg.t_max)}
    for label, data_cfg in zip(cfg.labels, cfg.bands, strict=True):
        data = generate(data_cfg)
        x0 = data.initial_conditions("test")
        lyap = max_lyapunov(data.system, x0, t_max=cfg.t_max, dt=data_cfg.dt, renorm=cfg.renorm, d0=cfg.d0,
                            seed=data_cfg.seed)
        out |= {f"lyapunov_{label}": lyap.exponent, f"half_{label}": lyap.half,
                f"chaotic_{label}": lyap.chaotic(cfg.floor, cfg.drift),
                f"h0_{label}": data.system.hamiltonian(x0).numpy()}
    return out


EXPERIMENT = register(Experiment("chaos", C.chaos, compute, no_jobs, doc=__doc__))
run, jobs, preset = EXPERIMENT.run, EXPERIMENT.jobs, EXPERIMENT.preset
