"""The persistent scene graph: an immutable tree of frames under a global root.

A :class:`SceneGraph` never changes. :meth:`~SceneGraph.add`, :meth:`~SceneGraph.remove`,
:meth:`~SceneGraph.replace` and :meth:`~SceneGraph.reparent` return a new graph that
shares every unchanged :class:`~tmkit.scene.frame.Frame` (and so all geometry and mesh
data) with the old one: frames and the parent→children index live in persistent hash
maps (:mod:`tmkit.scene.pmap`), so a change costs O(log n) plus the degree of the
parents involved, never O(n). Old graphs stay valid; the planner backtracks through
them.

Frames are ordered parent-before-child (depth first, children in the order they were
added); that is the order of :meth:`~SceneGraph.frames` and of every export.
Configurations are kept apart (:mod:`tmkit.scene.config`): poses that depend on joints
take a :class:`~tmkit.scene.config.Configuration` (``None`` means the default one).
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from tmkit.errors import one_of
from tmkit.scene.config import Configuration, VariableTable, variables_of
from tmkit.scene.errors import SceneError
from tmkit.scene.frame import Frame, local_transform
from tmkit.scene.graph_index import Children, add_child, index_frames, kids_of, remove_child
from tmkit.scene.pmap import PMap
from tmkit.scene.transforms import Transform, inverse

DEFAULT_ROOT = "world"


@dataclass(frozen=True)
class SceneMetadata:
    """Where a scene came from: its source files in order, and the robot's URDF text
    (``robot_description``, empty when the scene has no URDF) and file paths."""

    sources: tuple[str, ...] = ()
    robot_description: str = ""
    urdf_paths: tuple[str, ...] = ()


def _pair(a: str, b: str) -> tuple[str, str]:
    return (a, b) if a <= b else (b, a)


class SceneGraph:
    """An immutable tree of frames (see the module docstring)."""

    def __init__(
        self,
        root: str,
        frames: PMap[str, Frame],
        children: Children,
        allowed: frozenset[tuple[str, str]],
        metadata: SceneMetadata,
        variables: VariableTable | None = None,
        order: tuple[str, ...] | None = None,
        stamp: int = 0,
    ) -> None:
        # Use from_frames() or empty(): this constructor trusts its arguments.
        self._root = root
        self._frames = frames
        # parent -> children (Kids): moving one child of a parent with thousands costs
        # O(log n); stamps keep the order in which children came.
        self._children = children
        self._stamp = stamp
        self._allowed = allowed
        self._metadata = metadata
        # Derived data carried over from a graph it was derived from, when unchanged.
        if variables is not None:
            self.__dict__["variables"] = variables
        if order is not None:
            self.__dict__["order"] = order

    # ------------------------------------------------------------------ construction
    @classmethod
    def empty(cls, root: str = DEFAULT_ROOT, metadata: SceneMetadata | None = None) -> SceneGraph:
        return cls(root, PMap(), PMap(), frozenset(), metadata or SceneMetadata())

    @classmethod
    def from_frames(
        cls,
        frames: Iterable[Frame],
        *,
        root: str = DEFAULT_ROOT,
        allowed: Iterable[tuple[str, str]] = (),
        metadata: SceneMetadata | None = None,
    ) -> SceneGraph:
        """A graph of ``frames`` (any order). Checks unique names, known parents, no
        cycles and that allowed pairs name frames; raises :class:`SceneError` otherwise."""
        index = index_frames(frames, root, allowed)
        return cls(
            root,
            index.frames,
            index.children,
            index.allowed,
            metadata or SceneMetadata(),
            stamp=index.stamp,
        )

    # ------------------------------------------------------------------ queries
    @property
    def root(self) -> str:
        """The name of the global root (not a stored frame)."""
        return self._root

    @property
    def metadata(self) -> SceneMetadata:
        return self._metadata

    @property
    def allowed_collisions(self) -> frozenset[tuple[str, str]]:
        """Pairs of frames whose contact is ignored, each as (a, b) with a <= b."""
        return self._allowed

    def is_allowed(self, a: str, b: str) -> bool:
        return _pair(a, b) in self._allowed

    def __len__(self) -> int:
        return len(self._frames)

    def __contains__(self, name: object) -> bool:
        return name in self._frames

    def __getitem__(self, name: str) -> Frame:
        frame = self._frames.get(name)
        if frame is None:
            raise SceneError(f"unknown frame '{name}'", expected=one_of(self._frames))
        return frame

    def get(self, name: str) -> Frame | None:
        return self._frames.get(name)

    def require(self, name: str, role: str = "frame") -> str:
        """``name`` if it is a frame or the root; else a :class:`SceneError` naming ``role``."""
        if name != self._root and name not in self._frames:
            raise SceneError(
                f"unknown {role} '{name}'", expected=one_of([self._root, *self._frames])
            )
        return name

    @functools.cached_property
    def order(self) -> tuple[str, ...]:
        """Every frame name, parents before children (computed once per graph, O(n))."""
        result: list[str] = []
        stack = list(reversed(self._kids(self._root)))
        while stack:
            name = stack.pop()
            result.append(name)
            stack.extend(reversed(self._kids(name)))
        return tuple(result)

    def frames(self) -> Iterator[Frame]:
        """Every frame, parents before children."""
        frames = self._frames
        return (frames[name] for name in self.order)

    def names(self) -> tuple[str, ...]:
        return self.order

    def children(self, name: str) -> tuple[str, ...]:
        """Names of the frames whose parent is ``name`` (the root allowed)."""
        return self._kids(self.require(name))

    def _kids(self, name: str) -> tuple[str, ...]:
        return kids_of(self._children, name)

    def parent(self, name: str) -> str:
        return self[name].parent

    def ancestors(self, name: str) -> tuple[str, ...]:
        """The parent of ``name``, its parent, ... up to and including the root."""
        result = []
        frame = self[name]
        while True:
            result.append(frame.parent)
            if frame.parent == self._root:
                return tuple(result)
            frame = self._frames[frame.parent]

    def descendants(self, name: str) -> tuple[str, ...]:
        """Every frame below ``name`` (not ``name`` itself), parents first."""
        result: list[str] = []
        stack = list(reversed(self.children(name)))
        while stack:
            top = stack.pop()
            result.append(top)
            stack.extend(reversed(self._kids(top)))
        return tuple(result)

    def chain(self, root: str, tip: str) -> tuple[str, ...]:
        """The frames from below ``root`` down to ``tip`` (inclusive), root side first.
        ``root`` must be ``tip`` itself's ancestor (or the global root)."""
        self.require(root, "chain root")
        path = [tip]
        for ancestor in self.ancestors(tip):
            if ancestor == root:
                return tuple(reversed(path))
            path.append(ancestor)
        raise SceneError(
            f"frame '{root}' is not above '{tip}', so there is no chain from it to '{tip}'",
            expected=one_of(self.ancestors(tip)),
        )

    def frames_of_type(self, type_name: str) -> tuple[Frame, ...]:
        """Frames with geometry whose type set holds ``type_name``, in frame order."""
        return tuple(f for f in self.frames() if f.isa(type_name))

    def is_static(self, name: str) -> bool:
        """Whether ``name`` and every frame above it are fixed (its pose never moves)."""
        frame = self[name]
        while True:
            if frame.joint is not None:
                return False
            if frame.parent == self._root:
                return True
            frame = self._frames[frame.parent]

    @functools.cached_property
    def variables(self) -> VariableTable:
        """The configuration variables, in order of first use by a joint (frame order).
        A variable shared by several joints gets the intersection of their limits."""
        return variables_of(self.frames())

    # ------------------------------------------------------------------ poses
    def local_transform(self, name: str, config: Configuration | None = None) -> Transform:
        """``T_parent_frame`` of ``name`` at ``config`` (joint motion included)."""
        frame = self[name]
        return local_transform(frame, self._value(frame, config))

    def T_world(self, name: str, config: Configuration | None = None) -> Transform:
        """``T_root_frame``: the absolute pose of ``name`` (the root gives identity).
        Walks the chain of parents: O(depth)."""
        T = np.eye(4)
        if name == self._root:
            return T
        frame = self[name]
        while True:
            T = local_transform(frame, self._value(frame, config)) @ T
            if frame.parent == self._root:
                return T
            frame = self._frames[frame.parent]

    def T_relative(self, a: str, b: str, config: Configuration | None = None) -> Transform:
        """``T_a_b``: the pose of frame ``b`` in frame ``a``."""
        return inverse(self.T_world(self.require(a), config)) @ self.T_world(b, config)

    def _value(self, frame: Frame, config: Configuration | None) -> float:
        if frame.joint is None:
            return 0.0
        if config is None:
            return self.variables[frame.joint.variable].default
        return config[frame.joint.variable]

    # ------------------------------------------------------------------ changes
    def add(self, frame: Frame) -> SceneGraph:
        """A graph with ``frame`` added under its (existing) parent."""
        if frame.name in self._frames or frame.name == self._root:
            raise SceneError(
                f"duplicate frame '{frame.name}'",
                location=frame.origin,
                expected="a frame name not in the scene",
            )
        self.require(frame.parent, f"parent frame of '{frame.name}'")
        return self._derive(
            self._frames.set(frame.name, frame),
            add_child(self._children, frame.parent, frame.name, self._stamp),
            keep_variables=frame.joint is None,
            stamp=self._stamp + 1,
        )

    def remove(self, name: str) -> SceneGraph:
        """A graph without frame ``name`` (which must have no children); allowed
        collisions that name it are dropped."""
        frame = self[name]
        below = self._kids(name)
        if below:
            raise SceneError(
                f"frame '{name}' has children and cannot be removed: {', '.join(below)}",
                expected="a frame without children (remove or reparent them first)",
            )
        children = remove_child(self._children, frame.parent, name)
        allowed = self._allowed
        if any(name in pair for pair in allowed):
            allowed = frozenset(p for p in allowed if name not in p)
        return self._derive(
            self._frames.delete(name), children, allowed=allowed, keep_variables=frame.is_fixed
        )

    def replace(self, frame: Frame) -> SceneGraph:
        """A graph where the frame of the same name is ``frame`` (its parent may change;
        a change that would make a cycle is refused)."""
        old = self[frame.name]
        if frame.parent == old.parent:
            return self._derive(
                self._frames.set(frame.name, frame),
                self._children,
                keep_variables=old.joint == frame.joint,
                keep_order=True,
            )
        self._check_new_parent(frame.name, frame.parent)
        children = remove_child(self._children, old.parent, frame.name)
        return self._derive(
            self._frames.set(frame.name, frame),
            add_child(children, frame.parent, frame.name, self._stamp),
            keep_variables=old.joint == frame.joint,
            stamp=self._stamp + 1,
        )

    def reparent(
        self, name: str, new_parent: str, config: Configuration | None = None
    ) -> SceneGraph:
        """A graph where fixed frame ``name`` hangs under ``new_parent`` with the same
        absolute pose at ``config`` (a grasp or a release). Its subtree moves along."""
        frame = self[name]
        if frame.joint is not None:
            raise SceneError(
                f"frame '{name}' is a {frame.joint.kind.name.lower()} joint; only fixed "
                "frames can be reparented",
                expected=one_of(f.name for f in self.frames() if f.joint is None),
            )
        self._check_new_parent(name, new_parent)
        T_new_parent_frame = inverse(self.T_world(new_parent, config)) @ self.T_world(name, config)
        return self.replace(frame.moved(new_parent, T_new_parent_frame))

    def allow_collision(self, a: str, b: str) -> SceneGraph:
        """A graph where contact between frames ``a`` and ``b`` is ignored."""
        for name in (a, b):
            if name not in self._frames:
                raise SceneError(
                    f"cannot allow collisions of unknown frame '{name}'",
                    expected=one_of(self._frames),
                )
        return self._derive(
            self._frames,
            self._children,
            allowed=self._allowed | {_pair(a, b)},
            keep_variables=True,
            keep_order=True,
        )

    def with_allowed_collisions(self, allowed: Iterable[tuple[str, str]]) -> SceneGraph:
        """A graph whose allowed pairs are exactly ``allowed`` (each unordered)."""
        pairs = frozenset(_pair(a, b) for a, b in allowed)
        if pairs == self._allowed:
            return self
        for name in sorted({n for pair in pairs - self._allowed for n in pair}):
            if name not in self._frames:
                raise SceneError(
                    f"cannot allow collisions of unknown frame '{name}'",
                    expected=one_of(self._frames),
                )
        return self._derive(
            self._frames, self._children, allowed=pairs, keep_variables=True, keep_order=True
        )

    def with_metadata(self, metadata: SceneMetadata) -> SceneGraph:
        return self._derive(
            self._frames, self._children, metadata=metadata, keep_variables=True, keep_order=True
        )

    def _check_new_parent(self, name: str, new_parent: str) -> None:
        self.require(new_parent, f"new parent of '{name}'")
        if new_parent == name or (new_parent != self._root and name in self.ancestors(new_parent)):
            below = {name, *self.descendants(name)}
            raise SceneError(
                f"cannot put frame '{name}' under '{new_parent}': '{new_parent}' is "
                f"{'the frame itself' if new_parent == name else 'below it'}, which "
                "would make a cycle",
                expected=one_of(n for n in [self._root, *self._frames] if n not in below),
            )

    def _derive(
        self,
        frames: PMap[str, Frame],
        children: Children,
        *,
        allowed: frozenset[tuple[str, str]] | None = None,
        metadata: SceneMetadata | None = None,
        keep_variables: bool = False,
        keep_order: bool = False,
        stamp: int | None = None,
    ) -> SceneGraph:
        return SceneGraph(
            self._root,
            frames,
            children,
            self._allowed if allowed is None else allowed,
            self._metadata if metadata is None else metadata,
            self.__dict__.get("variables") if keep_variables else None,
            self.__dict__.get("order") if keep_order else None,
            self._stamp if stamp is None else stamp,
        )

    def __repr__(self) -> str:
        return f"SceneGraph({len(self)} frames under '{self._root}')"
