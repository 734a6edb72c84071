"""The stored experiments, by name: what ``reproduce``, ``verify`` and the scorecard read.

Each experiment registers itself where it is defined (:func:`hnnbook.experiments.declare.register`);
this module imports every module of the package (so a new experiment module needs no list edited
anywhere), and so registers them all, module by module in alphabetical order, each module's
experiments in the order it defines them. The registry stands above the experiments; the skeleton
they share stands below them.
"""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

from hnnbook.experiments.declare import REGISTERED, Experiment

for _m in pkgutil.iter_modules([str(Path(__file__).parent)]):
    importlib.import_module(f"hnnbook.experiments.{_m.name}")

#: Stored experiments in the order ``reproduce`` lists them (the order they registered in).
EXPERIMENTS = REGISTERED


def get(name: str) -> Experiment:
    """The experiment called ``name``.

    Raises:
        KeyError: naming the allowed experiments.
    """
    return EXPERIMENTS.find(name)


def expected_artifacts(names=None, root: Path | None = None) -> list[tuple[str, str, Path, str]]:
    """Every artifact the named experiments (default: all) need now: ``(experiment, label, path, key)``,
    each once. A training several experiments share is listed under the one with the fewest
    trainings (the cheapest ``reproduce`` that makes it; the first registered on a tie).

    Keys are computed from configs alone, so this trains nothing.
    """
    names = list(names or EXPERIMENTS)
    cfgs = {n: get(n).preset() for n in names}
    jobs = {n: get(n).jobs(cfgs[n]) for n in names}
    owner = {}
    for n in sorted(names, key=lambda n: len(jobs[n])):  # stable: registration order on a tie
        for j in jobs[n]:
            owner.setdefault(j.location(root)[0], n)
    out = []
    for n in names:
        for j in jobs[n]:
            path, key = j.location(root)
            if owner.get(path) == n:
                del owner[path]
                out.append((n, j.label, path, key))
        path, key = get(n).location(cfgs[n], root, jobs[n])
        out.append((n, f"{n} results", path, key))
    return out
