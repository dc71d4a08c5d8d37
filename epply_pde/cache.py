"""Caches with a stated owner and lifetime, passed where they are used.

Nothing in the package keeps results at module level: a computation that is worth
keeping for a while (the trained state of a probe that a fit asks for again with
another stress scale, a creep run whose log slope the Jacobian needs) is kept in a
:class:`ResultCache` that its owner creates and hands down. A fit makes one per
call (:func:`epply_pde.fitting.fit`) and drops it when it returns; a long-lived
process (the explorer, a sweep worker) holds none between models.
"""

from __future__ import annotations

import collections
from collections.abc import Callable, Hashable
from typing import Any

__all__ = ["ResultCache"]


class ResultCache:
    """A least-recently-used store of computed results, keyed by their inputs.

    Args:
        size: the entries kept (the oldest goes first); at least 1

    A key must hold everything the result depends on (the material, the protocol,
    the accuracy, the times), so that two models never share a result.
    """

    def __init__(self, size: int = 16):
        if isinstance(size, bool) or not isinstance(size, int) or size < 1:
            raise ValueError(f"size={size!r} must be a whole number >= 1")
        self.size = size
        self._store: collections.OrderedDict = collections.OrderedDict()
        self.hits = 0
        self.misses = 0

    def __len__(self) -> int:
        return len(self._store)

    def get(self, key: Hashable, make: Callable[[], Any]) -> Any:
        """The result for `key`, computed by `make()` the first time."""
        if key in self._store:
            self._store.move_to_end(key)
            self.hits += 1
            return self._store[key]
        self.misses += 1
        value = make()
        self._store[key] = value
        while len(self._store) > self.size:
            self._store.popitem(last=False)
        return value

    def clear(self) -> None:
        """Forget every entry."""
        self._store.clear()


def cached(cache: ResultCache | None, key: Hashable, make: Callable[[], Any]) -> Any:
    """`make()` through `cache` (None: computed afresh every time)."""
    return make() if cache is None else cache.get(key, make)
