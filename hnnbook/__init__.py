"""hnnbook: the tested library behind the matched-integrator HNN book.

Chapters use it as ``import hnnbook as hb`` and nothing else from the project.
"""

# MKL's vector maths (torch's sin/cos) on one code path whatever the CPU, before any torch maths runs.
from hnnbook import host

host.pin()

from hnnbook import analysis, book, config, data, experiments, integrators, metrics, models, paper, plotting, store, systems, training

__all__ = ["analysis", "book", "config", "data", "experiments", "host", "integrators", "metrics", "models", "paper",
           "plotting", "store", "systems", "training"]
