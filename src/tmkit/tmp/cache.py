"""The refinement cache: refinements of plan prefixes, reused by later task plans.

Alternate task plans often share their first operators. The refinement of operator
``k`` depends only on the scene and configuration where operator ``k - 1``'s refinement
ended, so it is cached under the sequence of operators up to and including ``k`` (all
from the same start). The cached value is the operator's
:class:`~tmkit.semantics.fragment.Fragment`, which holds the scene graph and
configuration after the prefix: cheap to keep, since scene graphs are persistent (a
fragment shares every unchanged frame with the graph it came from).

Entries are dropped least recently used beyond ``capacity``; the loop drops a
refinement that failed plan verification with every extension
(:meth:`RefinementCache.evict_from`), and clears the cache when the horizon grows, so
that every refinement is sampled afresh at each horizon (see docs/completeness.md).
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Sequence

from tmkit.semantics.fragment import Fragment
from tmkit.task.plans import Operator
from tmkit.tmp.errors import TmpError

OperatorKey = tuple[str, ...]
PrefixKey = tuple[OperatorKey, ...]


def prefix_key(operators: Sequence[Operator]) -> PrefixKey:
    """The cache key of a sequence of operators (case-insensitive names)."""
    return tuple(op.key for op in operators)


class RefinementCache:
    """Fragments by plan prefix (see the module docstring). One per planning run."""

    def __init__(self, capacity: int = 4096) -> None:
        if capacity < 1:
            raise TmpError(f"cache capacity is {capacity}", expected="an integer ≥ 1")
        self.capacity = capacity
        self._entries: OrderedDict[PrefixKey, Fragment] = OrderedDict()
        self.hits = 0
        self.misses = 0

    def __len__(self) -> int:
        return len(self._entries)

    def __contains__(self, key: object) -> bool:
        return key in self._entries

    def get(self, key: PrefixKey) -> Fragment | None:
        found = self._entries.get(key)
        if found is None:
            self.misses += 1
            return None
        self._entries.move_to_end(key)
        self.hits += 1
        return found

    def put(self, key: PrefixKey, fragment: Fragment) -> None:
        self._entries[key] = fragment
        self._entries.move_to_end(key)
        while len(self._entries) > self.capacity:
            self._entries.popitem(last=False)

    def evict_from(self, key: PrefixKey) -> int:
        """Drop ``key`` and every entry that extends it; how many were dropped."""
        n = len(key)
        doomed = [k for k in self._entries if len(k) >= n and k[:n] == key]
        for k in doomed:
            del self._entries[k]
        return len(doomed)

    def clear(self) -> None:
        self._entries.clear()
