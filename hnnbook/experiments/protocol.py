"""What the protocol itself measures before any training: split sizes, parameter counts, the
energy range of each split, and the error of the central-difference targets (paper §3.1-§3.3)."""

from __future__ import annotations

import dataclasses

import numpy as np

from hnnbook import config as C
from hnnbook import models
from hnnbook.data import generate
from hnnbook.experiments.skeleton import Result

SPLITS = ("train", "val", "test")


def run(cfg: C.ExperimentConfig | None = None) -> Result:
    """Returns arrays: ``pairs`` and ``trajectories`` (3,) per split (train, val, test);
    ``h0_min``, ``h0_max`` (3,) the range of initial energies per split, ``h0_val`` and ``h0_test``
    those of each validation and test orbit; ``kinds``, ``n_parameters``
    and ``widths`` (as text) of each model (single-network models: the MLP and the HNN)."""
    cfg = cfg or C.pendulum()
    data = generate(cfg.data)
    built = [models.build(m, data.system.dim, dt=cfg.data.dt) for m in cfg.models]
    h0 = [data.system.hamiltonian(data.initial_conditions(s)).numpy() for s in SPLITS]
    return Result(config=cfg, arrays={
        "pairs": np.array([data.pairs(s)[0].shape[0] for s in SPLITS]),
        "trajectories": np.array([len(data.split[s]) for s in SPLITS]),
        "h0_min": np.array([h.min() for h in h0]), "h0_max": np.array([h.max() for h in h0]),
        "h0_test": h0[2], "h0_val": h0[1],
        "kinds": np.array([m.kind for m in cfg.models]),
        "n_parameters": np.array([models.count_parameters(m) for m in built]),
        "widths": np.array([" → ".join(map(str, models.widths(m.net))) for m in built])})


def cd_floor(data_cfg: C.DataConfig, steps) -> Result:
    """Mean squared error of central-difference targets against the true field on the test
    split, for reference trajectories sampled at each step in ``steps`` (same ICs).

    Returns arrays: ``steps`` and ``mse`` (len(steps),).
    """
    out = []
    for dt in steps:
        d = generate(dataclasses.replace(data_cfg, dt=dt))
        x, y = d.pairs("test")
        r = (y - d.system.vector_field(x)).numpy()
        out.append(float((r ** 2).sum(1).mean()))
    return Result(config=data_cfg, arrays={"steps": np.array(steps), "mse": np.array(out)})
