"""Shared fixtures: a quick dataset and an isolated store per test; nbval's comparison of the
chapters' stored outputs made tolerant of another CPU's round-off (:func:`numbers_agree`)."""

import copy
import math
import re

import pytest
import torch

from hnnbook import config as C
from hnnbook.data import generate


@pytest.fixture
def small_data():
    """20 pendulum trajectories of T = 2 (14 / 3 / 3 split)."""
    return generate(C.DataConfig(n_trajectories=20, t_end=2.0))


@pytest.fixture
def store_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("HNNBOOK_STORE", str(tmp_path / "store"))
    return tmp_path / "store"


@pytest.fixture(autouse=True)
def _one_thread():
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(old)


#: The test files that take minutes (the book build, the retraining, the clusters, the CLIs in
#: subprocesses), collected first: ``tests/run.sh`` runs the files on two or more workers
#: (pytest-xdist, ``--dist loadfile``), which take files in collection order, so the longest start
#: at once and the rest fill in around them (the book build collected late made the suite 10 min on
#: 2 cores instead of 8).
LONGEST_FIRST = ("test_book.py", "test_reproduction.py", "test_cluster.py", "test_cli.py", "test_analyses.py")


def pytest_collection_modifyitems(config, items):
    """The chapters' nbval cells are slow (they execute the book's notebooks, 1-20 s a chapter):
    left out of the fast subset (``-m "not slow"``), run by the full suite. Files of
    :data:`LONGEST_FIRST` are collected first, each file's tests in their own order."""
    for item in items:
        if item.path.suffix == ".ipynb":
            item.add_marker(pytest.mark.slow)
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: the rest keep their order


#: How far a number in a chapter's stored output may lie from the one this machine computes:
#: relative, and absolute below :data:`NBVAL_ATOL`. The chapters were executed on one CPU; another
#: CPU's SIMD (NumPy's AVX2 against its AVX-512 loops, OpenBLAS's kernels, libm) moves the analyses'
#: last digits: 1e-8 relative seen between an AMD EPYC without AVX-512 and an Intel Xeon (chapter 11's
#: Kepler state error, a difference of near-equal numbers). 1e-6 sits far above that and far below
#: the four significant digits the book prints; a change of the arithmetic beyond round-off is
#: caught by ``tests/test_numerics.py`` and ``verify --reevaluate``.
NBVAL_RTOL = 1e-6
#: Below this a number is a count of float64 ulps on quantities of order one (chapter 11's exact
#: solution's own energy drift: 5.55e-16 on one CPU, 4.44e-16 on another), which no CPU promises another.
NBVAL_ATOL = 1e-13
_SUPERSCRIPT = str.maketrans("⁻⁺⁰¹²³⁴⁵⁶⁷⁸⁹", "-+0123456789")
#: a decimal number with a point or an exponent, or one the book prints as ``5.55 × 10⁻¹⁶``
_NUMBER = re.compile(r"[-+−]?\d+(?:\.\d+)? × 10[⁻⁺]?[⁰¹²³⁴⁵⁶⁷⁸⁹]+"
                     r"|[-+]?(?:\d+\.\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?\d+[eE][-+]?\d+")


def _value(token: str) -> float:
    if " × 10" in token:
        mantissa, power = token.replace("−", "-").split(" × 10")
        return float(mantissa) * 10.0 ** int(power.translate(_SUPERSCRIPT))
    return float(token)


def numbers_agree(ref: str, test: str, rtol: float = NBVAL_RTOL, atol: float = NBVAL_ATOL) -> bool:
    """Whether two output texts are the same but for their decimal numbers, which agree to ``rtol``
    relative or ``atol`` absolute (an integer, a word or a number's count must match exactly)."""
    if ref == test:
        return True
    if _NUMBER.split(ref) != _NUMBER.split(test):
        return False
    return all(math.isclose(_value(a), _value(b), rel_tol=rtol, abs_tol=atol)
               for a, b in zip(_NUMBER.findall(ref), _NUMBER.findall(test), strict=True))


def _tolerant_nbval():
    """Wrap nbval's comparison: where a stored output's text and the new one's agree by
    :func:`numbers_agree`, the stored text stands for the new one; everything else is compared as
    nbval compares it (exactly)."""
    try:
        from nbval import plugin
    except ImportError:  # nbval is a test dependency; without it there is nothing to wrap
        return
    original = plugin.IPyNbCell.compare_outputs
    if getattr(original, "tolerant", False):
        return

    def compare_outputs(self, test, ref, skip_compare=None):
        # pair the i-th stored value of each MIME type with the i-th new one, as nbval flattens them
        test = [copy.copy(t) for t in test]  # NotebookNodes stay NotebookNodes (nbval reads attributes)
        for t in test:
            if isinstance(t.get("data"), dict):
                t["data"] = dict(t["data"])

        def values(outputs):
            by = {}
            for o in outputs:
                for k, v in (o.get("data") or {}).items():
                    by.setdefault(k, []).append((o["data"], v))
            return by

        stored = values(ref)
        for k, new in values(test).items():
            for (data, v), (_, r) in zip(new, stored.get(k, []), strict=False):
                if isinstance(v, str) and isinstance(r, str) and numbers_agree(r, v):
                    data[k] = r
        return original(self, test, ref, skip_compare)

    compare_outputs.tolerant = True
    plugin.IPyNbCell.compare_outputs = compare_outputs


_tolerant_nbval()
