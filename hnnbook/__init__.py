"""hnnbook: the tested library behind the matched-integrator HNN book.

Chapters use it as ``import hnnbook as hb`` and nothing else from the project.
"""

from hnnbook import analysis, book, config, data, experiments, integrators, metrics, models, paper, plotting, store, systems, training

__all__ = ["analysis", "book", "config", "data", "experiments", "integrators", "metrics", "models", "paper",
           "plotting", "store", "systems", "training"]
