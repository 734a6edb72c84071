"""A catalogue of things registered by name: the model kinds, the systems and the experiments
each keep one, so all three refuse a second holder of a name and name the registered ones in the
same words.

This module imports nothing of the package (the kinds, at the bottom of the import graph, use it).
"""

from __future__ import annotations


class Catalog(dict):
    """Registered things by name, in the order of registration (a ``dict``; add with :meth:`add`).

    Args:
        noun: what a name names in an error (``"kind"``: ``kind='x' is invalid: ...``).
        missing: the exception :meth:`find` raises for an unknown name.
    """

    def __init__(self, noun: str, missing: type[Exception] = ValueError):
        super().__init__()
        self.noun, self.missing = noun, missing

    def add(self, name: str, item, owner: str):
        """Register ``item`` under ``name`` and return it (again for the same item is a no-op).

        Raises:
            ValueError: another item holds ``name``, worded as a bad ``<owner>.name``.
        """
        if self.get(name, item) is not item:
            raise ValueError(f"{owner}.name={name!r} is invalid: already registered; allowed a name not in "
                             f"{', '.join(self)}")
        self[name] = item
        return item

    def find(self, name: str):
        """The item registered under ``name``.

        Raises:
            :attr:`missing`: naming the registered ones.
        """
        if name not in self:
            raise self.missing(f"{self.noun}={name!r} is invalid: allowed one of {tuple(self)}")
        return self[name]
