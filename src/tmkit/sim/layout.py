"""How the frames of a scene graph map onto MuJoCo bodies (a pure plan, no MuJoCo).

MuJoCo simulates rigid bodies; a scene has frames. The plan:

* every frame with a joint starts a **link** body (child of the body carrying its parent
  frame), moved by that joint;
* every movable object (a fixed frame whose geometry has the movable type, e.g.
  ``moveable``) starts an **object** body: a free body under the world, placed where the
  scene puts it at the start configuration, whatever its scene parent (a grasp is a weld
  equality, not a parent);
* every other top-level frame (a child of the global root) starts a **static** body;
* every remaining frame is fused into the body of its parent, keeping its pose as a site
  (so the pose of every scene frame can be read back) and its geometry and mass.

The **robot** is every frame of a top-level subtree that holds a joint, without the
objects: its allowed collisions (SRDF pairs) become contact exclusions between the bodies
that carry them. A frame is **on the robot's moving tree** when its body is a link whose
chain down from the world passes through no object; reparenting an object to such a
frame is a grasp.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from tmkit.scene.config import Configuration
from tmkit.scene.frame import Frame, Joint
from tmkit.scene.geometry import Geometry
from tmkit.scene.graph import SceneGraph
from tmkit.scene.transforms import Transform, frozen
from tmkit.sim.inertia import BodyInertia, combine


class BodyKind(enum.Enum):
    STATIC = "static"
    LINK = "link"
    OBJECT = "object"


@dataclass(frozen=True, eq=False)
class PlacedGeometry:
    """Geometry ``index`` of scene frame ``frame``, at ``T_body_geom`` in its body."""

    frame: str
    index: int
    geometry: Geometry
    T_body_geom: Transform


@dataclass(frozen=True, eq=False)
class BodyPlan:
    """One MuJoCo body: named after the scene frame that starts it.

    ``parent`` is the parent body (``None``: the world); ``T_parent_body`` its pose there
    at joint value 0 (objects: the start pose in the root frame). ``frames`` are the scene
    frames the body carries with their poses in it (its own first, at identity).
    ``robot``: a link of the robot's moving tree (grasps weld objects to these).
    """

    name: str
    kind: BodyKind
    parent: str | None
    T_parent_body: Transform
    joint: Joint | None
    frames: tuple[tuple[str, Transform], ...]
    geometry: tuple[PlacedGeometry, ...]
    inertia: BodyInertia | None
    robot: bool


@dataclass(frozen=True, eq=False)
class ModelLayout:
    """The bodies of a scene (parents first) and the tables between frames and bodies."""

    root: str
    bodies: tuple[BodyPlan, ...]
    body_of: Mapping[str, str]
    objects: tuple[str, ...]
    robot_frames: frozenset[str]
    excluded: tuple[tuple[str, str], ...]
    _index: Mapping[str, BodyPlan] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_index", MappingProxyType({b.name: b for b in self.bodies}))

    def body(self, name: str) -> BodyPlan:
        """The body named ``name`` (a ``KeyError`` for an unknown name)."""
        return self._index[name]

    def grasp_body(self, frame: str) -> str | None:
        """The robot link that carries ``frame``, or ``None`` when ``frame`` is not on
        the robot's moving tree (the root, a static frame, an object)."""
        body = self.body_of.get(frame)
        if body is None:
            return None
        return body if self._index[body].robot else None

    @property
    def links(self) -> tuple[BodyPlan, ...]:
        """Bodies moved by a joint, in order."""
        return tuple(b for b in self.bodies if b.joint is not None)


def plan_bodies(graph: SceneGraph, movable_type: str, config: Configuration) -> ModelLayout:
    """The body plan of ``graph`` with objects placed at configuration ``config``."""
    root = graph.root
    movable = {f.name for f in graph.frames() if f.joint is None and f.isa(movable_type)}
    starts: dict[str, tuple[BodyKind, str | None, Transform]] = {}
    body_of: dict[str, str] = {}
    T_body: dict[str, Transform] = {}  # frame -> pose in its body
    members: dict[str, list[tuple[str, Transform]]] = {}
    for frame in graph.frames():
        name, parent = frame.name, frame.parent
        start: tuple[BodyKind, str | None, Transform] | None = None
        if name in movable:
            start = (BodyKind.OBJECT, None, graph.T_world(name, config))
        elif frame.joint is not None:
            parent_body = body_of.get(parent)
            T = frame.T_parent_frame if parent == root else T_body[parent] @ frame.T_parent_frame
            start = (BodyKind.LINK, parent_body, T)
        elif parent == root:
            start = (BodyKind.STATIC, None, frame.T_parent_frame)
        if start is not None:
            starts[name] = start
            body_of[name] = name
            T_body[name] = np.eye(4)
            members[name] = [(name, T_body[name])]
        else:
            body = body_of[parent]
            body_of[name] = body
            T_body[name] = T_body[parent] @ frame.T_parent_frame
            members[body].append((name, T_body[name]))
    robot_frames = _robot_frames(graph, movable)
    bodies = []
    robot_links: set[str] = set()
    for name, (kind, parent_body, T_parent_body) in starts.items():
        frame = graph[name]
        robot = kind == BodyKind.LINK and (
            parent_body is None
            or parent_body in robot_links
            or starts[parent_body][0] == BodyKind.STATIC
        )
        if robot:
            robot_links.add(name)
        carried = members[name]
        bodies.append(
            BodyPlan(
                name=name,
                kind=kind,
                parent=parent_body,
                T_parent_body=frozen(T_parent_body),
                joint=frame.joint,
                frames=tuple((f, frozen(T)) for f, T in carried),
                geometry=tuple(g for f, T in carried for g in _placed(graph[f], T)),
                inertia=combine(
                    (T, inertial) for f, T in carried if (inertial := graph[f].inertial) is not None
                ),
                robot=robot,
            )
        )
    return ModelLayout(
        root=root,
        bodies=tuple(bodies),
        body_of=MappingProxyType(body_of),
        objects=tuple(n for n in graph.order if n in movable),
        robot_frames=robot_frames,
        excluded=_excluded(graph, body_of, robot_frames),
    )


def _placed(frame: Frame, T_body_frame: Transform) -> tuple[PlacedGeometry, ...]:
    return tuple(
        PlacedGeometry(frame.name, i, g, frozen(T_body_frame @ g.T_frame_geometry))
        for i, g in enumerate(frame.geometry)
    )


def _robot_frames(graph: SceneGraph, movable: set[str]) -> frozenset[str]:
    """Frames of top-level subtrees that hold a joint, without objects and their subtrees."""
    result: set[str] = set()
    for top in graph.children(graph.root):
        if top in movable:
            continue
        below = graph.descendants(top)
        if not any(graph[n].joint is not None for n in below) and graph[top].joint is None:
            continue
        skipped: set[str] = set()
        for name in (top, *below):
            frame = graph[name]
            if name in movable or frame.parent in skipped:
                skipped.add(name)
            else:
                result.add(name)
    return frozenset(result)


def _excluded(
    graph: SceneGraph, body_of: Mapping[str, str], robot_frames: frozenset[str]
) -> tuple[tuple[str, str], ...]:
    """Body pairs whose contacts are ignored: the robot's allowed collisions."""
    pairs: set[tuple[str, str]] = set()
    for a, b in graph.allowed_collisions:
        if a in robot_frames and b in robot_frames:
            body_a, body_b = body_of[a], body_of[b]
            if body_a != body_b:
                pairs.add((body_a, body_b) if body_a < body_b else (body_b, body_a))
    return tuple(sorted(pairs))
