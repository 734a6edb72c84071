"""Measurements the book reads beside its experiments: the studies that chose a setting, committed
in the store's ``studies/`` folder (``data/studies``) and read here, so no analysis reads a file.

- ``lnn_guard*.json``: ``tools/lnn_guard.py``, the LNN's singular-Hessian guard (and, on Kepler,
  Adam's rate) scanned over 15 epochs of the seed-42 network, validation data only.
- ``lnn_init.json``: ``tools/lnn_init.py``, larger initial weights for the Kepler LNN.
- ``compute_cost.npz`` and ``.json``: ``tools/compute_cost.py``, chapter 07's timings of every
  inference path and the conditions they were measured under (CPU, cores, load, date, commit).

They are measurements, read as they are: nothing here trains. ``python tools/lnn_guard.py --help``
says how each was made.
"""

from __future__ import annotations

import json
from pathlib import Path

from hnnbook import store

#: The LNN scans, in the order chapter 15's table shows them.
LNN_SCANS = ("lnn_guard.json", "lnn_guard_kepler.json", "lnn_guard_kepler_lr.json", "lnn_init.json")
#: The committed studies (the full profile's store is ``data/``; every profile reads these).
FOLDER = store.REPO / "data" / "studies"


def lnn_scans(folder: Path | None = None) -> dict[str, dict]:
    """The LNN scans (:data:`LNN_SCANS`) by file name, each its JSON as written.

    Raises:
        FileNotFoundError: naming the missing file and the command that writes it.
    """
    folder = folder or FOLDER
    out = {}
    for name in LNN_SCANS:
        path = folder / name
        if not path.exists():
            tool = "lnn_init.py" if name.startswith("lnn_init") else "lnn_guard.py"
            raise FileNotFoundError(f"{path} is missing: `python tools/{tool} --help` says how to write it")
        out[name] = json.loads(path.read_text())
    return out


def compute_cost(folder: Path | None = None) -> tuple[dict, dict]:
    """Chapter 07's committed timings: the arrays of
    :func:`hnnbook.experiments.compute_cost.run` and the conditions they were measured under.

    Raises:
        FileNotFoundError: naming the missing file and the command that writes it.
    """
    folder = folder or FOLDER
    arrays, conditions = folder / "compute_cost.npz", folder / "compute_cost.json"
    for path in (arrays, conditions):
        if not path.exists():
            raise FileNotFoundError(f"{path} is missing: `python tools/compute_cost.py --help` says how to write it")
    return store.read_arrays(arrays), json.loads(conditions.read_text())
