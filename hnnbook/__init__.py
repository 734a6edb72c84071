"""hnnbook: the tested library behind the matched-integrator HNN book.

Chapters use it as ``import hnnbook as hb`` and nothing else from the project. Its modules are
imported when first used (``hb.config``, ``from hnnbook import experiments``), so that what needs
none of them (``python -m hnnbook --help``) starts at once.
"""

import importlib
import os

# MKL's vector maths (torch's sin/cos) on one code path whatever the CPU: MKL reads MKL_CBWR at its
# first call, so setting it here, before any torch maths runs, pins the branch (hnnbook.host.pin
# sets it through MKL's own entry point too, and hnnbook.host.describe records what is in force).
os.environ["MKL_CBWR"] = "COMPATIBLE"

__all__ = ["analyses", "book", "config", "data", "experiments", "host", "integrators", "metrics", "models", "names",
           "paper", "plotting", "scorecard", "store", "studies", "systems", "training"]


def __getattr__(name: str):
    """``hb.<module>``: the module, imported on first use (MKL pinned first)."""
    if name not in __all__:
        raise AttributeError(f"module 'hnnbook' has no attribute {name!r}")
    module = importlib.import_module(f"hnnbook.{name}")
    globals()[name] = module
    return module


def __dir__():
    return sorted(set(globals()) | set(__all__))
