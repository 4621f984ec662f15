"""A persistent (immutable) hash map: a hash array mapped trie (HAMT) over an
optional bulk-built base.

``m.set(k, v)`` and ``m.delete(k)`` return a new map and leave ``m`` unchanged. The new
map shares every node off the path to ``k`` with the old one (path copying), so a
change costs O(log₃₂ n) time and memory — a few small tuples — and values are never
copied. Old maps stay valid for as long as anyone holds them; that is what lets the
planner backtrack through old scene graphs for free.

A map built in bulk (:meth:`PMap.from_items`, how every scene graph starts) keeps
those items in a private dict that nothing ever mutates (or, :meth:`PMap.over`, in a
read-only mapping such as a compiled scene's frame table), shared by every map derived
from it; the trie then holds only the changes made since (a removed base item is a
tombstone leaf). Building costs one dict, O(n) with a small constant, instead of a
trie node per hash prefix; a change costs O(log₃₂ k) for the k keys changed since the
build, never O(n); a lookup is one trie descent (none when nothing changed) and one
dict probe.

Iteration order is not meaningful; callers that need an order keep it themselves (the
scene graph orders frames by its tree).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from typing import Generic, TypeVar, cast, overload

K = TypeVar("K")
V = TypeVar("V")
D = TypeVar("D")

_BITS = 5
_MASK = (1 << _BITS) - 1
_HASH_BITS = 64
_MISSING = object()
_DELETED = object()  # in the trie: the bulk-built item of this key is gone


# A leaf is a plain tuple (hash, key, value): the cheapest object Python makes.
_Leaf = tuple[int, object, object]


class _Collision:
    """Leaves whose keys have the same full hash."""

    __slots__ = ("hash", "leaves")

    def __init__(self, hash_: int, leaves: tuple[_Leaf, ...]) -> None:
        self.hash = hash_
        self.leaves = leaves


class _Branch:
    """An inner node: ``bitmap`` has a bit set for each of the 32 slots in use."""

    __slots__ = ("bitmap", "children")

    def __init__(self, bitmap: int, children: tuple[_Node, ...]) -> None:
        self.bitmap = bitmap
        self.children = children


_Node = _Leaf | _Collision | _Branch
_EMPTY_BRANCH = _Branch(0, ())


# Python's hash is a signed 64-bit value; shifting it right keeps its two's-complement
# bits, so (h >> shift) & _MASK walks all 64 bits of negative hashes too, and two
# different hashes differ within the first 64 bits.
_hash = hash


def _slot(bitmap: int, bit: int) -> int:
    return (bitmap & (bit - 1)).bit_count()


def _node_hash(node: _Leaf | _Collision) -> int:
    return node.hash if isinstance(node, _Collision) else node[0]


def _merge(a: _Leaf | _Collision, b: _Leaf, shift: int) -> _Node:
    """The smallest subtree holding ``a`` and ``b`` (different keys) below ``shift``."""
    ha, hb = _node_hash(a), b[0]
    if ha == hb or shift >= _HASH_BITS:
        leaves = a.leaves if isinstance(a, _Collision) else (a,)
        return _Collision(ha, (*leaves, b))
    ia, ib = (ha >> shift) & _MASK, (hb >> shift) & _MASK
    if ia == ib:
        return _Branch(1 << ia, (_merge(a, b, shift + _BITS),))
    first, second = (a, b) if ia < ib else (b, a)
    return _Branch((1 << ia) | (1 << ib), (first, second))


def _find(node: _Node, h: int, key: object) -> object:
    shift = 0
    while True:
        if isinstance(node, _Branch):
            bit = 1 << ((h >> shift) & _MASK)
            if not node.bitmap & bit:
                return _MISSING
            node = node.children[_slot(node.bitmap, bit)]
            shift += _BITS
        elif isinstance(node, tuple):
            return node[2] if node[0] == h and node[1] == key else _MISSING
        else:
            for leaf in node.leaves:
                if leaf[1] == key:
                    return leaf[2]
            return _MISSING


def _assoc(node: _Node, shift: int, leaf: _Leaf) -> tuple[_Node, bool]:
    """``node`` with ``leaf`` set; and whether the key is new."""
    if isinstance(node, _Branch):
        bit = 1 << ((leaf[0] >> shift) & _MASK)
        index = _slot(node.bitmap, bit)
        children = node.children
        if not node.bitmap & bit:
            return _Branch(node.bitmap | bit, (*children[:index], leaf, *children[index:])), True
        child, added = _assoc(children[index], shift + _BITS, leaf)
        return _Branch(node.bitmap, (*children[:index], child, *children[index + 1 :])), added
    if isinstance(node, tuple):
        if node[0] == leaf[0] and node[1] == leaf[1]:
            return leaf, False
        return _merge(node, leaf, shift), True
    if node.hash == leaf[0]:
        for i, old in enumerate(node.leaves):
            if old[1] == leaf[1]:
                return _Collision(node.hash, (*node.leaves[:i], leaf, *node.leaves[i + 1 :])), False
        return _Collision(node.hash, (*node.leaves, leaf)), True
    return _merge(node, leaf, shift), True


def _dissoc(node: _Node, shift: int, h: int, key: object) -> _Node | None:
    """``node`` without ``key`` (``None`` when nothing is left); ``node`` itself if absent."""
    if isinstance(node, tuple):
        return None if node[0] == h and node[1] == key else node
    if isinstance(node, _Collision):
        leaves = tuple(leaf for leaf in node.leaves if leaf[1] != key)
        if len(leaves) == len(node.leaves):
            return node
        return leaves[0] if len(leaves) == 1 else _Collision(node.hash, leaves)
    bit = 1 << ((h >> shift) & _MASK)
    if not node.bitmap & bit:
        return node
    index = _slot(node.bitmap, bit)
    child = node.children[index]
    new_child = _dissoc(child, shift + _BITS, h, key)
    if new_child is child:
        return node
    children = node.children
    if new_child is None:
        bitmap = node.bitmap & ~bit
        rest = (*children[:index], *children[index + 1 :])
        if not rest:
            return None
        if len(rest) == 1 and not isinstance(rest[0], _Branch):
            return rest[0]  # a lone leaf moves up: the trie stays canonical
        return _Branch(bitmap, rest)
    if len(children) == 1 and not isinstance(new_child, _Branch):
        return new_child
    return _Branch(node.bitmap, (*children[:index], new_child, *children[index + 1 :]))


def _walk(node: _Node | None) -> Iterator[_Leaf]:
    if node is None:
        return
    stack: list[_Node] = [node]
    while stack:
        top = stack.pop()
        if isinstance(top, tuple):
            yield top
        elif isinstance(top, _Collision):
            yield from top.leaves
        else:
            stack.extend(reversed(top.children))


class PMap(Generic[K, V]):
    """An immutable mapping with cheap modified copies (see the module docstring)."""

    __slots__ = ("_base", "_root", "_size")

    def __init__(
        self, _root: _Node | None = None, _size: int = 0, _base: Mapping[K, V] | None = None
    ) -> None:
        self._root = _root  # the trie: every item, or the changes since a bulk build
        self._size = _size
        self._base = _base  # the items of a bulk build; never mutated once here

    @classmethod
    def from_items(cls, items: Iterable[tuple[K, V]]) -> PMap[K, V]:
        """A map of ``items`` (a later duplicate key wins), built in one pass: O(n)."""
        base = dict(items)
        return cls(None, len(base), base) if base else cls()

    @classmethod
    def over(cls, base: Mapping[K, V]) -> PMap[K, V]:
        """A map of the items of ``base``, a mapping nobody changes any more (its
        values may be built on first use, as a compiled scene's frames are): O(1)."""
        return cls(None, len(base), base) if len(base) else cls()

    def _lookup(self, key: object) -> object:
        """The value of ``key``, or ``_MISSING``."""
        root = self._root
        if root is not None:
            value = _find(root, _hash(key), key)
            if value is not _MISSING:
                return _MISSING if value is _DELETED else value
        base = cast("Mapping[object, object] | None", self._base)
        return _MISSING if base is None else base.get(key, _MISSING)

    def _has(self, key: object) -> bool:
        """Whether ``key`` is in the map (without looking at its value)."""
        root = self._root
        if root is not None:
            value = _find(root, _hash(key), key)
            if value is not _MISSING:
                return value is not _DELETED
        return self._base is not None and key in self._base

    def __len__(self) -> int:
        return self._size

    def __contains__(self, key: object) -> bool:
        return self._has(key)

    def __getitem__(self, key: K) -> V:
        value = self._lookup(key)
        if value is _MISSING:
            raise KeyError(key)
        return cast(V, value)

    @overload
    def get(self, key: K) -> V | None: ...
    @overload
    def get(self, key: K, default: D) -> V | D: ...
    def get(self, key: K, default: object = None) -> object:
        value = self._lookup(key)
        return default if value is _MISSING else value

    def set(self, key: K, value: V) -> PMap[K, V]:
        """A map with ``key`` bound to ``value``; this one is unchanged."""
        added = not self._has(key)
        root = self._root if self._root is not None else _EMPTY_BRANCH
        new_root, _ = _assoc(root, 0, (_hash(key), key, value))
        return PMap(new_root, self._size + added, self._base)

    def delete(self, key: K) -> PMap[K, V]:
        """A map without ``key`` (``KeyError`` when it is absent); this one is unchanged."""
        if not self._has(key):
            raise KeyError(key)
        h = _hash(key)
        root = self._root if self._root is not None else _EMPTY_BRANCH
        new_root: _Node | None
        if self._base is not None and key in self._base:  # hide the bulk-built item
            new_root = _assoc(root, 0, (h, key, _DELETED))[0]
        else:  # the key is only in the trie
            new_root = _dissoc(root, 0, h, key)
        return PMap(new_root, self._size - 1, self._base)

    def _leaves(self) -> Iterator[tuple[object, object]]:
        root = self._root
        for leaf in _walk(root):
            if leaf[2] is not _DELETED:
                yield leaf[1], leaf[2]
        if self._base is not None:
            for key, value in self._base.items():
                if root is None or _find(root, _hash(key), key) is _MISSING:
                    yield key, value

    def __iter__(self) -> Iterator[K]:
        root = self._root
        for leaf in _walk(root):
            if leaf[2] is not _DELETED:
                yield cast(K, leaf[1])
        if self._base is not None:
            for key in self._base:
                if root is None or _find(root, _hash(key), key) is _MISSING:
                    yield key

    def keys(self) -> Iterator[K]:
        return iter(self)

    def values(self) -> Iterator[V]:
        for _, value in self._leaves():
            yield cast(V, value)

    def items(self) -> Iterator[tuple[K, V]]:
        return cast(Iterator[tuple[K, V]], self._leaves())

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PMap):
            return NotImplemented
        if self._size != other._size:
            return False
        return all(key in other and other[key] == value for key, value in self.items())

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        shown = ", ".join(f"{k!r}: {v!r}" for k, v in list(self.items())[:5])
        more = ", ..." if self._size > 5 else ""
        return f"PMap({{{shown}{more}}})"
