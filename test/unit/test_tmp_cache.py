"""The refinement cache: what is put is got back under its prefix, least recently used
entries go first beyond the capacity, and a prefix is evicted with its extensions."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st
from test_tmp_fixtures import scara_scene

from tmkit.semantics import Fragment
from tmkit.task.plans import Operator
from tmkit.tmp import TmpError
from tmkit.tmp.cache import RefinementCache, prefix_key

SCENE = scara_scene({})
FRAGMENT = Fragment.at(SCENE, SCENE.variables.default())
OPS = [
    Operator("PICK-UP", ("a", "t__0__0")),
    Operator("STACK", ("a", "b")),
    Operator("UNSTACK", ("b", "c")),
    Operator("PUT-DOWN", ("b", "t__1__1")),
]


def test_keys_are_case_insensitive_operator_sequences() -> None:
    assert prefix_key([Operator("Pick-Up", ("A", "T__0__0"))]) == (("pick-up", "a", "t__0__0"),)
    assert prefix_key(OPS[:2]) != prefix_key(OPS[1::-1])


@given(st.lists(st.lists(st.integers(0, 3), min_size=1, max_size=4), min_size=1, max_size=30))
def test_the_latest_entries_stay_within_the_capacity(prefixes: list[list[int]]) -> None:
    cache = RefinementCache(capacity=5)
    keys = [prefix_key([OPS[i] for i in p]) for p in prefixes]
    for key in keys:
        cache.put(key, FRAGMENT)
    assert len(cache) == min(5, len(set(keys)))
    recent: list = []
    for key in reversed(keys):
        if key not in recent:
            recent.append(key)
    for key in recent[:5]:
        assert cache.get(key) is FRAGMENT
    for key in recent[5:]:
        assert cache.get(key) is None


def test_get_counts_hits_and_misses_and_refreshes_the_entry() -> None:
    cache = RefinementCache(capacity=2)
    first, second, third = (prefix_key(OPS[:n]) for n in (1, 2, 3))
    cache.put(first, FRAGMENT)
    cache.put(second, FRAGMENT)
    assert cache.get(first) is FRAGMENT  # now the most recent
    cache.put(third, FRAGMENT)
    assert second not in cache and first in cache and third in cache
    assert cache.get(second) is None
    assert (cache.hits, cache.misses) == (1, 1)


def test_a_prefix_is_evicted_with_its_extensions() -> None:
    cache = RefinementCache()
    for n in range(1, 5):
        cache.put(prefix_key(OPS[:n]), FRAGMENT)
    cache.put(prefix_key([OPS[1]]), FRAGMENT)
    assert cache.evict_from(prefix_key(OPS[:2])) == 3
    assert prefix_key(OPS[:1]) in cache and prefix_key([OPS[1]]) in cache
    assert all(prefix_key(OPS[:n]) not in cache for n in (2, 3, 4))
    cache.clear()
    assert len(cache) == 0


def test_the_capacity_must_be_positive() -> None:
    with pytest.raises(TmpError, match="capacity"):
        RefinementCache(capacity=0)
