"""An experiment as one value: its name, its config, its trainings, the step that scores them,
the layout of its arrays and the version of that step.

Every stored experiment is an :class:`Experiment` made in its own module and registered there
(:func:`register`): ``reproduce``, ``verify``, ``list`` and the scorecard read :data:`REGISTERED`
(through :mod:`hnnbook.experiments.registry`, which imports the modules in the order ``reproduce``
lists them), so adding an experiment touches its module and that import alone.

The result key is (name, config, trained-model keys, :attr:`Experiment.version`, the store's
schema and numerics versions): a compute step that changes what it returns (an added array, a
metric computed otherwise) bumps its experiment's ``version``, and that experiment alone is
evaluated again, from its stored models, while every other result and every training is kept.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from hnnbook import config as C
from hnnbook.catalog import Catalog
from hnnbook.experiments.skeleton import Result, evaluate, result_location, train_all
from hnnbook.experiments.trained import Job, experiment_jobs

_NAME = re.compile(r"[a-z][a-z0-9_]*")


@dataclass(frozen=True, eq=False)
class Experiment:
    """One stored experiment.

    Attributes:
        name: its result's name in the store (lower case, digits, underscores).
        preset: its config under the active profile (a function of nothing).
        compute: ``compute(cfg, trained) -> dict`` of arrays, ``trained`` the models of
            ``jobs(cfg)`` by :class:`~hnnbook.experiments.trained.Job`; run on one thread.
        jobs: the trainings of a config (default: every model x seed of an experiment config).
        layout: :class:`~hnnbook.experiments.skeleton.Rollouts` fields stored under another prefix.
        version: of ``compute``; bump it when the arrays it returns change.
        doc: one line for ``python -m hnnbook list``.
        priority: ``reproduce`` and ``verify --reevaluate --jobs N`` evaluate a higher priority
            first: a rank of how long its evaluation takes, longest first, so that the workers
            finish together (0: in registration order, after them). Each experiment's module
            declares its rank from the times measured on 2 cores
            (``benchmarks/speed/results/amd_epyc_2026-12-25/``).
        fresh_axis: the seed axis of its fresh sets' per-seed arrays
            (:func:`~hnnbook.experiments.skeleton.fresh_arrays`), those ``verify --reevaluate
            --fresh-seeds K`` scores and compares for the first K seeds alone; None: it scores no
            fresh set.
    """

    name: str
    preset: Callable[[], object]
    compute: Callable[[object, dict], dict]
    jobs: Callable[[object], list[Job]] = experiment_jobs
    layout: Mapping[str, str] = field(default_factory=dict)
    version: int = 1
    doc: str = ""
    priority: int = 0
    fresh_axis: int | None = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not _NAME.fullmatch(self.name):
            raise ValueError(f"Experiment.name={self.name!r} is invalid: allowed lower-case letters, digits and "
                             "underscores, starting with a letter")
        for f in ("preset", "compute", "jobs"):
            if not callable(getattr(self, f)):
                raise ValueError(f"Experiment.{f}={getattr(self, f)!r} is invalid: allowed a callable")
        if isinstance(self.version, bool) or not isinstance(self.version, int) or self.version < 1:
            raise ValueError(f"Experiment.version={self.version!r} is invalid: allowed an integer >= 1")
        if isinstance(self.priority, bool) or not isinstance(self.priority, int) or self.priority < 0:
            raise ValueError(f"Experiment.priority={self.priority!r} is invalid: allowed an integer >= 0")
        if self.fresh_axis is not None and (isinstance(self.fresh_axis, bool) or not isinstance(self.fresh_axis, int)
                                            or self.fresh_axis < 0):
            raise ValueError(f"Experiment.fresh_axis={self.fresh_axis!r} is invalid: allowed None or an integer >= 0")
        object.__setattr__(self, "layout", dict(self.layout))

    @property
    def summary(self) -> str:
        """The first sentence of :attr:`doc`, on one line (what ``python -m hnnbook list`` prints)."""
        text = " ".join(self.doc.split())
        end = re.search(r"(?<=[.!?])\s", text)
        return text[:end.start()] if end else text

    def run(self, cfg=None, *, root: Path | None = None, progress=None) -> Result:
        """The stored result for ``cfg`` (default: :attr:`preset`), training what the store lacks
        (``progress``: see :func:`~hnnbook.experiments.skeleton.train_all`)."""
        cfg = self.preset() if cfg is None else cfg
        trained = train_all(self.jobs(cfg), root, progress)
        return evaluate(self.name, cfg, trained, lambda: self.compute(cfg, trained), root, self.layout,
                        version=self.version)

    def location(self, cfg=None, root: Path | None = None, jobs: list[Job] | None = None) -> tuple[Path, str]:
        """Path and key of the result for ``cfg`` (default: :attr:`preset`), from configs alone
        (``jobs``: its trainings, where the caller has them already)."""
        cfg = self.preset() if cfg is None else cfg
        keys = [j.location(root)[1] for j in (self.jobs(cfg) if jobs is None else jobs)]
        return result_location(self.name, C.to_json(cfg), keys, root, self.version)


def no_jobs(cfg) -> list[Job]:
    """The trainings of an experiment that trains nothing."""
    return []


#: Every registered experiment by name, in the order of registration.
REGISTERED: Catalog = Catalog("experiment", missing=KeyError)


def register(exp: Experiment) -> Experiment:
    """Add ``exp`` to :data:`REGISTERED` and return it.

    Raises:
        ValueError: another experiment holds its name.
    """
    if not isinstance(exp, Experiment):
        raise ValueError(f"register({exp!r}) is invalid: allowed an Experiment")
    return REGISTERED.add(exp.name, exp, "Experiment")
