"""A scene graph from a recorded ``tmkit_interfaces/SceneGraph`` message, without ROS.

The scene node publishes its graph on ``/scene/graph`` (latched, so a recording holds it);
this turns a decoded message (:mod:`tmkit.render.decode`) back into a
:class:`~tmkit.scene.graph.SceneGraph`: frames parent first, joints with their variables,
multipliers, offsets and limits, geometry with shapes, colours and type sets, meshes by
URI (resolved later through the package search path, as the simulation does), allowed
collisions and the source files. Field meanings are those of the message files
(``tmkit_interfaces/msg/{SceneGraph,Frame,Geometry}.msg``).
"""

from __future__ import annotations

import math
from typing import Any

from tmkit.errors import TmkitError
from tmkit.render.errors import RenderError
from tmkit.scene.frame import Frame, Joint, JointKind, Limits
from tmkit.scene.geometry import Box, Cone, Cylinder, Geometry, Grid, Mesh, Shape, ShapeKind, Sphere
from tmkit.scene.graph import SceneGraph, SceneMetadata
from tmkit.scene.transforms import from_translation_quaternion

#: How many numbers each shape kind's ``dimensions`` holds.
DIMENSIONS = {
    ShapeKind.BOX: 3,
    ShapeKind.SPHERE: 1,
    ShapeKind.CYLINDER: 2,
    ShapeKind.CONE: 3,
    ShapeKind.GRID: 5,
    ShapeKind.MESH: 0,
}


def _matrix(transform: Any) -> Any:
    t, r = transform.translation, transform.rotation
    return from_translation_quaternion((t.x, t.y, t.z), (r.x, r.y, r.z, r.w))


def _shape(msg: Any, where: str) -> Shape:
    try:
        kind = ShapeKind(msg.shape)
    except ValueError:
        raise RenderError(
            f"{where}: unknown shape kind {msg.shape}", expected="0 (box) .. 5 (mesh)"
        ) from None
    d = [float(x) for x in msg.dimensions]
    if len(d) < DIMENSIONS[kind]:
        raise RenderError(
            f"{where}: a {kind.name.lower()} with {len(d)} dimensions",
            expected=f"{DIMENSIONS[kind]} dimensions",
        )
    if kind == ShapeKind.BOX:
        return Box((d[0], d[1], d[2]))
    if kind == ShapeKind.SPHERE:
        return Sphere(d[0])
    if kind == ShapeKind.CYLINDER:
        return Cylinder(d[0], d[1])
    if kind == ShapeKind.CONE:
        return Cone(d[0], d[1], d[2])
    if kind == ShapeKind.GRID:
        return Grid((d[0], d[1]), (d[2], d[3]), d[4])
    scale = [float(s) for s in msg.mesh_scale] or [1.0, 1.0, 1.0]
    return Mesh(msg.mesh_uri, msg.mesh_uri, (scale[0], scale[1], scale[2]))


def _geometry(msg: Any, where: str) -> Geometry:
    c = msg.color
    specular = [float(s) for s in msg.specular] or [0.0, 0.0, 0.0]
    return Geometry(
        _shape(msg, where),
        _matrix(msg.origin),
        (float(c.r), float(c.g), float(c.b)),
        float(c.a),
        (specular[0], specular[1], specular[2]),
        bool(msg.visual),
        bool(msg.collision),
        bool(msg.no_shadow),
        frozenset(msg.types),
    )


def _joint(msg: Any, where: str) -> Joint | None:
    if msg.joint_type == JointKind.FIXED:
        return None
    try:
        kind = JointKind(msg.joint_type)
    except ValueError:
        raise RenderError(
            f"{where}: unknown joint type {msg.joint_type}", expected="0, 1 or 2"
        ) from None
    limits = None
    if msg.has_limits or msg.velocity_limit or msg.effort_limit:
        limits = Limits(
            msg.lower_limit if msg.has_limits else -math.inf,
            msg.upper_limit if msg.has_limits else math.inf,
            msg.velocity_limit or None,
            msg.effort_limit or None,
        )
    axis = msg.axis
    return Joint(
        kind,
        (axis.x, axis.y, axis.z),
        msg.variable or msg.name,
        msg.multiplier,
        msg.offset,
        limits,
    )


def graph_of_message(msg: Any, source: str) -> SceneGraph:
    """The scene graph a decoded SceneGraph message describes; ``source`` (the recording
    and topic) names it in errors."""
    root = msg.header.frame_id or "world"
    frames = []
    for frame in msg.frames:
        where = f"{source}: frame '{frame.name}'"
        geometry = tuple(
            _geometry(g, f"{where} geometry {i}") for i, g in enumerate(frame.geometry)
        )
        frames.append(
            Frame(
                frame.name,
                frame.parent or root,
                _matrix(frame.transform),
                _joint(frame, where),
                geometry,
            )
        )
    try:
        return SceneGraph.from_frames(
            frames,
            root=root,
            allowed=[(a.frame_a, a.frame_b) for a in msg.allowed_collisions],
            metadata=SceneMetadata(sources=tuple(msg.source_files)),
        )
    except TmkitError as error:
        raise RenderError(
            f"{source}: the recorded scene graph is not a valid scene: {error.message}",
            expected=error.expected,
        ) from None
