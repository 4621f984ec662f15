"""The persistent hash map behaves like a dict, never changes, and shares structure."""

from __future__ import annotations

import tracemalloc

from hypothesis import given, settings
from hypothesis import strategies as st

from tmkit.scene.pmap import PMap

keys = st.one_of(st.text(max_size=6), st.integers(-50, 50))
operations = st.lists(
    st.tuples(st.sampled_from(["set", "delete"]), keys, st.integers()), max_size=200
)


class CollidingKey:
    """Keys whose hashes collide completely (exercises the collision nodes)."""

    def __init__(self, name: str) -> None:
        self.name = name

    def __hash__(self) -> int:
        return 42

    def __eq__(self, other: object) -> bool:
        return isinstance(other, CollidingKey) and other.name == self.name


@settings(max_examples=200, deadline=None)
@given(operations)
def test_behaves_like_a_dict_and_old_versions_never_change(ops) -> None:
    model: dict[object, int] = {}
    current: PMap[object, int] = PMap()
    history: list[tuple[PMap[object, int], dict[object, int]]] = [(current, {})]
    for op, key, value in ops:
        if op == "set":
            current = current.set(key, value)
            model[key] = value
        elif key in model:
            current = current.delete(key)
            del model[key]
        history.append((current, dict(model)))
    for version, expected in history:
        assert len(version) == len(expected)
        assert dict(version.items()) == expected
        for key, value in expected.items():
            assert key in version and version[key] == value
    assert PMap.from_items(model.items()) == current


@settings(max_examples=200, deadline=None)
@given(st.dictionaries(keys, st.integers(), max_size=40), operations)
def test_a_bulk_built_map_and_its_changes_behave_like_dicts(initial, ops) -> None:
    """Changes to a map built by from_items (removing, re-adding and rebinding its
    bulk-built keys) leave it and every earlier version as the dicts say."""
    current = PMap.from_items(initial.items())
    model = dict(initial)
    history = [(current, dict(model))]
    for op, key, value in ops:
        if op == "set":
            current = current.set(key, value)
            model[key] = value
        elif key in model:
            current = current.delete(key)
            del model[key]
        else:
            try:
                current.delete(key)
            except KeyError:
                pass
            else:
                raise AssertionError(f"delete of missing {key!r} must raise")
        history.append((current, dict(model)))
    for version, expected in history:
        assert len(version) == len(expected)
        assert sorted(map(repr, version)) == sorted(map(repr, expected))
        assert dict(version.items()) == expected
        for key in [*initial, *expected]:
            assert (key in version) == (key in expected)
            assert version.get(key, "absent") == expected.get(key, "absent")
    assert PMap.from_items(model.items()) == current == PMap.from_items(current.items())


def test_full_hash_collisions_are_kept_apart() -> None:
    a, b, c = CollidingKey("a"), CollidingKey("b"), CollidingKey("c")
    m = PMap().set(a, 1).set(b, 2).set(c, 3)
    assert (m[a], m[b], m[c]) == (1, 2, 3)
    m2 = m.delete(b)
    assert b not in m2 and m2[a] == 1 and m2[c] == 3 and len(m2) == 2
    assert m[b] == 2
    assert PMap.from_items([(a, 1), (b, 2)]) == PMap().set(b, 2).set(a, 1)


def test_delete_of_a_missing_key_raises_and_get_defaults() -> None:
    m = PMap.from_items([("x", 1)])
    try:
        m.delete("y")
    except KeyError:
        pass
    else:
        raise AssertionError("delete of a missing key must raise")
    assert m.get("y") is None and m.get("y", 7) == 7


def test_a_change_shares_all_values_and_costs_memory_independent_of_size() -> None:
    def bytes_for_one_set(n: int) -> int:
        m = PMap.from_items((f"frame_{i}", object()) for i in range(n))
        tracemalloc.start()
        before = tracemalloc.get_traced_memory()[0]
        m2 = m.set("frame_7", object())
        after = tracemalloc.get_traced_memory()[0]
        tracemalloc.stop()
        for i in range(n):
            if i != 7:
                assert m2[f"frame_{i}"] is m[f"frame_{i}"]
        return after - before

    small, large = bytes_for_one_set(100), bytes_for_one_set(20000)
    # O(log32 n): one more trie level at most, never proportional to n.
    assert large < 3 * small + 2000
    assert large < 20000
