"""What one browser session holds: its settings, its data, and its caches.

The caches are the session's own objects, made with it and dropped with it; no
result is kept at module level, in the server or in a worker, so two sessions
(or two materials in one session) never share a result by accident:

- :attr:`SessionState.results`: every result the session has shown, keyed by
  what it depends on (:func:`.compute.reading_key` etc.), so that a slider moved
  back, or a change of units or of the physical scales, shows a result at once;
- :attr:`SessionState.probe_states`: the trained states at the step
  (a :class:`~epply_pde.cache.ResultCache`), handed to the reading job and back,
  so that another step strain or reading window costs only the survivor sum.
"""

from __future__ import annotations

import collections
import dataclasses
from collections.abc import Hashable
from typing import Any

from ..cache import ResultCache
from . import compute as C

__all__ = ["PROBE_STATES_KEPT", "RESULTS_KEPT", "Recent", "SessionState"]

#: results a session keeps (a reading is ~10 kB, P(l) and the kymograph ~300 kB)
RESULTS_KEPT = 48
#: trained states a session keeps (a few kB each)
PROBE_STATES_KEPT = 8


class Recent:
    """The results a session computed last, keyed by what each depends on.

    Args:
        size: the entries kept (the least recently used goes first); >= 1
    """

    def __init__(self, size: int = RESULTS_KEPT):
        if isinstance(size, bool) or not isinstance(size, int) or size < 1:
            raise ValueError(f"size={size!r} must be a whole number >= 1")
        self.size = size
        self._store: collections.OrderedDict = collections.OrderedDict()

    def __len__(self) -> int:
        return len(self._store)

    def __contains__(self, key: Hashable) -> bool:
        return key in self._store

    def get(self, key: Hashable) -> Any:
        """The result kept for `key` (None: none)."""
        if key not in self._store:
            return None
        self._store.move_to_end(key)
        return self._store[key]

    def put(self, key: Hashable, value: Any) -> None:
        """Keep `value` for `key`, dropping the oldest entries beyond the size."""
        self._store[key] = value
        self._store.move_to_end(key)
        while len(self._store) > self.size:
            self._store.popitem(last=False)


@dataclasses.dataclass
class SessionState:
    """One browser session's state.

    Attributes:
        settings: what every view is a function of (model units)
        units: "physical" or "model": how the views show the numbers
        data: the measured curves dropped on the page, by kind ("reading",
            "flow"), and `data_ids` their serial numbers (a new file, a new id)
        last_field, last_step: the control changed last (a message that names
            no control goes beside it), and the step it was
        results, probe_states: the session's caches (see the module)
    """

    settings: C.Settings = dataclasses.field(default_factory=C.default_settings)
    units: str = "physical"
    data: dict[str, C.Measured] = dataclasses.field(default_factory=dict)
    data_ids: dict[str, int] = dataclasses.field(default_factory=dict)
    last_field: str | None = None
    last_step: int = 0
    results: Recent = dataclasses.field(default_factory=Recent)
    probe_states: ResultCache = dataclasses.field(
        default_factory=lambda: ResultCache(PROBE_STATES_KEPT)
    )

    def value(self, name: str) -> float:
        """The value of a numeric control: a material parameter or a setting."""
        s = self.settings
        return s.params[name] if name in s.params else getattr(s, name)

    def unit_factors(self, s: C.Settings | None = None) -> C.Units:
        """The factors and labels of the units shown, for settings `s`."""
        return C.units(self.settings if s is None else s, self.units)

    def set_data(self, kind: str, d: C.Measured | None) -> None:
        """Keep (or, with None, drop) the measured curve of `kind`."""
        if d is None:
            self.data.pop(kind, None)
            return
        self.data[kind] = d
        self.data_ids[kind] = self.data_ids.get(kind, 0) + 1
