"""The stored experiments, by name: what ``reproduce``, ``verify`` and the scorecard read.

Each entry is a module (or, for another experiment sharing a module's evaluation, an object in it)
that declares ``WHAT`` (its result's name in the store), ``preset()``
(its config under the active profile), ``jobs(cfg)`` (its trainings) and ``run(cfg)``. The
registry stands above the experiments; the skeleton they share stands below them.
"""

from __future__ import annotations

from pathlib import Path

from hnnbook import config as C
from hnnbook.experiments import (
    baselines,
    chaos,
    data_draws,
    double_pendulum,
    henon_heiles,
    integrator_grid,
    kepler,
    pendulum,
    roundoff,
    sample_efficiency,
    separable,
)
from hnnbook.experiments.skeleton import result_location

#: Stored experiments in the order ``reproduce`` lists them.
EXPERIMENTS = {m.WHAT: m for m in (pendulum, sample_efficiency, kepler, separable, henon_heiles, integrator_grid,
                                   data_draws, roundoff, double_pendulum, chaos, baselines,
                                   baselines.KEPLER, *baselines.DOUBLE_PENDULUM.values())}


def get(name: str):
    """The experiment module called ``name``.

    Raises:
        KeyError: naming the allowed experiments.
    """
    if name not in EXPERIMENTS:
        raise KeyError(f"experiment={name!r} is invalid: allowed {', '.join(EXPERIMENTS)}")
    return EXPERIMENTS[name]


def expected_artifacts(names=None, root: Path | None = None) -> list[tuple[str, str, Path, str]]:
    """Every artifact the named experiments (default: all) need now: ``(experiment, label, path, key)``.

    Keys are computed from configs alone, so this trains nothing.
    """
    out, seen = [], set()
    for name in names or EXPERIMENTS:
        exp = get(name)
        cfg = exp.preset()
        keys = []
        for j in exp.jobs(cfg):
            path, key = j.location(root)
            if path not in seen:
                seen.add(path)
                out.append((name, j.label, path, key))
            keys.append(key)
        path, key = result_location(name, C.to_json(cfg), keys, root)
        out.append((name, f"{name} results", path, key))
    return out
