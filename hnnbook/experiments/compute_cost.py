"""Per-step wall-clock cost of each inference path (paper §4.7, Table 6), measured now, never cached."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from hnnbook import config as C
from hnnbook import timing
from hnnbook.data import generate
from hnnbook.experiments.skeleton import Result
from hnnbook.experiments.trained import Job

preset = C.pendulum


def run(cfg: C.ExperimentConfig | None = None, *, calls: int = 10_000, warmup: int = 1_000,
        batched_calls: int = 1_000, root: Path | None = None) -> Result:
    """One trajectory (batch 1) for ``calls`` steps after ``warmup``, the paper's protocol, and all
    test trajectories in one batch for ``batched_calls`` steps. Uses the first seed's models.

    Returns arrays: ``keys``, ``names``, ``evals (P,)``, ``paper_us (P,)`` (NaN: not in the paper),
    ``single_s (P, calls)``, ``batched_s (P, batched_calls)``, ``batch (1,)``.
    """
    cfg = cfg or preset()
    seed = cfg.seeds[0]
    mlp, hnn = (Job(cfg.data, m, dataclasses.replace(cfg.train, seed=seed)).run(root).model for m in cfg.models)
    data = generate(cfg.data)
    x0 = data.initial_conditions("test")
    ps = list(timing.paths(data.system, mlp, hnn).values())
    single = [timing.per_step(p, x0[:1], dt=cfg.data.dt, calls=calls, warmup=warmup) for p in ps]
    batched = [timing.per_step(p, x0, dt=cfg.data.dt, calls=batched_calls, warmup=warmup // 10) for p in ps]
    return Result(config=cfg, arrays={
        "keys": np.array(timing.PATHS), "names": np.array([p.name for p in ps]),
        "evals": np.array([p.evals_per_step for p in ps]),
        "paper_us": np.array([np.nan if p.paper_us is None else p.paper_us for p in ps]),
        "single_s": np.stack(single), "batched_s": np.stack(batched), "batch": np.array([len(x0)])})
