"""The persistent indexes a scene graph is made of, and how they are built and changed.

A graph holds two persistent maps (:mod:`tmkit.scene.pmap`): frame name → frame, and
parent name → children. A parent's children are a tuple while there are few (copying
a short tuple is cheaper than any tree) and a persistent map child → stamp once there
are many, so moving one child of a parent with thousands of children still costs
O(log n); the stamps keep the order in which children came.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass

from tmkit.errors import one_of
from tmkit.scene.errors import SceneError
from tmkit.scene.frame import Frame
from tmkit.scene.pmap import PMap

Kids = tuple[str, ...] | PMap[str, int]
Children = PMap[str, Kids]
SMALL_DEGREE = 32


@dataclass(frozen=True)
class GraphIndex:
    frames: PMap[str, Frame]
    children: Children
    allowed: frozenset[tuple[str, str]]
    stamp: int


def index_frames(
    frames: Iterable[Frame], root: str, allowed: Iterable[tuple[str, str]]
) -> GraphIndex:
    """The indexes of ``frames`` (any order). Checks unique names, known parents, no
    cycles and that allowed pairs name frames; raises :class:`SceneError` otherwise."""
    frame_list = list(frames)
    by_name: dict[str, Frame] = {}
    children: dict[str, list[str]] = {}
    parents_first = True  # then no cycle is possible: no reachability search needed
    for frame in frame_list:
        name, parent = frame.name, frame.parent
        if name == root or name in by_name:
            raise _duplicate(frame, by_name.get(name), root)
        if parent != root and parent not in by_name:
            parents_first = False
        by_name[name] = frame
        siblings = children.get(parent)
        if siblings is None:
            children[parent] = [name]
        else:
            siblings.append(name)
    if not parents_first:
        for frame in frame_list:
            if frame.parent != root and frame.parent not in by_name:
                raise SceneError(
                    f"unknown parent frame '{frame.parent}' of frame '{frame.name}'",
                    location=frame.origin,
                    expected=one_of(n for n in [root, *by_name] if n != frame.name),
                )
        reachable = set(_reachable(root, children))
        if len(reachable) != len(frame_list):
            looped = sorted(set(by_name) - reachable)
            raise SceneError(
                f"frames form a cycle and never reach the root '{root}': " + ", ".join(looped),
                location=by_name[looped[0]].origin,
                expected="every frame's chain of parents to end at the root",
            )
    allowed_pairs = frozenset((a, b) if a <= b else (b, a) for a, b in allowed)
    named = {a for a, _ in allowed_pairs} | {b for _, b in allowed_pairs}
    unknown = named - by_name.keys()
    if unknown:
        raise SceneError(
            f"allowed collision names unknown frame '{min(unknown)}'",
            expected=one_of(by_name),
        )
    return GraphIndex(
        PMap.from_items(by_name.items()),
        _children([frame.name for frame in frame_list], children),
        allowed_pairs,
        len(frame_list),
    )


def index_tree(
    frames: Mapping[str, Frame],
    names: Sequence[str],
    parents: Sequence[str],
    allowed: frozenset[tuple[str, str]],
) -> GraphIndex:
    """The indexes of ``frames`` (named ``names`` in order, with ``parents``) known to
    form a tree already: names unique (none the root's), every parent the root or an
    earlier frame, and ``allowed`` pairs (a, b) with a <= b naming frames. Nothing is
    checked and no frame is looked at (a compiled scene's reader proves these from its
    tables, vectorized, and builds its frames on first use); use :func:`index_frames`
    for anything else."""
    children: dict[str, list[str]] = {}
    for name, parent in zip(names, parents, strict=True):
        siblings = children.get(parent)
        if siblings is None:
            children[parent] = [name]
        else:
            siblings.append(name)
    return GraphIndex(PMap.over(frames), _children(names, children), allowed, len(names))


def _children(names: Sequence[str], children: dict[str, list[str]]) -> Children:
    """The children map of parents whose ``children`` came in the order of ``names``
    (stamped with their position there, for parents of many children)."""
    stamps: dict[str, int] = {}
    if any(len(kids) > SMALL_DEGREE for kids in children.values()):
        stamps = {name: i for i, name in enumerate(names)}
    return PMap.from_items(
        (
            parent,
            tuple(kids)
            if len(kids) <= SMALL_DEGREE
            else PMap.from_items((c, stamps[c]) for c in kids),
        )
        for parent, kids in children.items()
    )


def kids_of(children: Children, name: str) -> tuple[str, ...]:
    """The children of ``name`` in the order they came."""
    kids = children.get(name)
    if kids is None:
        return ()
    if isinstance(kids, tuple):
        return kids
    return tuple(sorted(kids, key=kids.__getitem__))


def add_child(children: Children, parent: str, child: str, stamp: int) -> Children:
    """``children`` with ``child`` added last under ``parent`` (``stamp`` orders it)."""
    kids = children.get(parent, ())
    if isinstance(kids, tuple) and len(kids) < SMALL_DEGREE:
        return children.set(parent, (*kids, child))
    if isinstance(kids, tuple):  # grown past small: stamps in the tuple's order
        kids = PMap.from_items((c, i) for i, c in enumerate(kids))
    return children.set(parent, kids.set(child, stamp))


def remove_child(children: Children, parent: str, child: str) -> Children:
    """``children`` without ``child`` under ``parent``."""
    kids = children[parent]
    rest: Kids = (
        tuple(c for c in kids if c != child) if isinstance(kids, tuple) else kids.delete(child)
    )
    return children.set(parent, rest) if len(rest) else children.delete(parent)


def _duplicate(frame: Frame, first: Frame | None, root: str) -> SceneError:
    if first is None:
        return SceneError(
            f"frame '{frame.name}' has the name of the global root",
            location=frame.origin,
            expected="another name",
        )
    where = f" (first defined at {first.origin})" if first.origin else ""
    return SceneError(
        f"duplicate frame '{frame.name}'{where}",
        location=frame.origin,
        expected="a frame name not used before",
    )


def _reachable(root: str, children: dict[str, list[str]]) -> Iterator[str]:
    stack = list(children.get(root, ()))
    while stack:
        name = stack.pop()
        yield name
        stack.extend(children.get(name, ()))
