"""A computation's revisions that are all still runnable: which one runs now, and how to run an older one.

A rewrite that moves a kernel's or a field's arithmetic only within round-off gets a new
revision, not a new cache key (:data:`hnnbook.store.NUMERICS`). Where the older revisions stay
runnable, a stored artifact keeps its bit check: it is computed again at the revision that
computed it (its sidecar records it) inside :meth:`Revisions.at`. The inference field
(:data:`hnnbook.models.inference.FIELD`) and the MLP-shaped training kernels
(:data:`hnnbook.models.npkernels.KERNEL`) are two such computations; each revision names how it
evaluates ``tanh`` (:data:`hnnbook.models.npkernels.TANH`).
"""

from __future__ import annotations

import contextlib
import contextvars


class Revisions:
    """The runnable revisions ``ways`` (revision -> ``tanh`` way) of the computation recorded under
    ``field`` in a sidecar; ``current`` is the one that runs unless :meth:`at` says otherwise."""

    def __init__(self, field: str, ways: dict[int, str], current: int):
        if current not in ways:
            raise ValueError(f"current={current!r} is invalid: allowed one of {sorted(ways)}")
        self.field, self.ways, self.latest = field, dict(ways), current
        self._now = contextvars.ContextVar(field, default=current)

    def current(self) -> int:
        """The revision a computation started now runs at: :attr:`latest`, or :meth:`at`'s."""
        return self._now.get()

    def check(self, value) -> int:
        """``value`` when it names a runnable revision; else a ``ValueError`` naming the field and them."""
        if isinstance(value, bool) or not isinstance(value, int) or value not in self.ways:
            raise ValueError(f"{self.field}={value!r} is invalid: allowed one of {sorted(self.ways)}")
        return value

    def stored(self, meta: dict):
        """The revision a sidecar ``meta`` records: 1 where it has none (everything computed before
        revisions were recorded). Not checked (:meth:`check` is)."""
        return meta.get(self.field, 1)

    def way(self, revision: int | None = None) -> str:
        """How ``revision`` (default: :meth:`current`) evaluates ``tanh``."""
        return self.ways[self.check(self.current() if revision is None else revision)]

    @contextlib.contextmanager
    def at(self, value: int):
        """Inside the block, what is built runs at revision ``value`` (to compute a stored artifact
        again as it was computed)."""
        token = self._now.set(self.check(value))
        try:
            yield
        finally:
            self._now.reset(token)
