"""Validation helpers every config and every system's initial-condition settings share: each
failure names the class, the field, the value given and what is allowed.

This module imports nothing of the package: the systems (which declare their settings) and the
configs (which hold them) both read it."""

from __future__ import annotations

import math


def fail(cls: str, name: str, value, allowed: str):
    raise ValueError(f"{cls}.{name}={value!r} is invalid: allowed {allowed}")


def positive_int(cls, name, value):
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        fail(cls, name, value, "an integer >= 1")


def positive_float(cls, name, value):
    if not finite(value) or value <= 0:
        fail(cls, name, value, "a finite number > 0")


def finite(value) -> bool:
    """A real, finite number (bools are not numbers here)."""
    return not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)


#: Seeds reach NumPy's and torch's generators, which take at most 64 bits.
SEED_LIMIT = 2 ** 64


def seed(cls, name, value):
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < SEED_LIMIT:
        fail(cls, name, value, "an integer in [0, 2**64)")


def tuple_of(cls, name, value, what: str):
    """Tuples, not lists: configs are hashable values (use ``tuple(...)``)."""
    if not isinstance(value, tuple):
        fail(cls, name, value, f"a tuple of {what} (configs are hashable values: pass tuple(...))")


def instance(cls, name, value, kind):
    if not isinstance(value, kind):
        fail(cls, name, value, f"a {kind.__name__}")



def fresh_set(cls, cfg) -> None:
    """``cfg.fresh`` (a size >= 1) and ``cfg.fresh_seed`` of an ensemble's fresh evaluation set."""
    positive_int(cls, "fresh", cfg.fresh)
    seed(cls, "fresh_seed", cfg.fresh_seed)
