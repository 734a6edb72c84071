"""hnnbook: the tested library behind the matched-integrator HNN book.

Chapters use it as ``import hnnbook as hb`` and nothing else from the project.
"""

from hnnbook import config, integrators, models, systems

__all__ = ["config", "integrators", "models", "systems"]
