"""hnnbook: the tested library behind the matched-integrator HNN book.

Chapters use it as ``import hnnbook as hb`` and nothing else from the project.
"""

# MKL's vector maths (torch's sin/cos) on one code path whatever the CPU, before any torch maths runs.
from hnnbook import host

host.pin()

from hnnbook import (  # noqa: E402 (after the MKL pin)
    analyses,
    book,
    config,
    data,
    experiments,
    integrators,
    metrics,
    models,
    names,
    paper,
    plotting,
    scorecard,
    store,
    studies,
    systems,
    training,
)

__all__ = ["analyses", "book", "config", "data", "experiments", "host", "integrators", "metrics", "models", "names",
           "paper", "plotting", "scorecard", "store", "studies", "systems", "training"]
