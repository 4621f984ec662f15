"""Conversions between the scene core (``tmkit.scene``) and ROS messages.

Scene graph → ``tmkit_interfaces/SceneGraph`` (and back, for clients), frames →
``geometry_msgs/TransformStamped`` for /tf and /tf_static, geometry →
``visualization_msgs/Marker``, a reparent → ``tmkit_interfaces/ReparentEvent``.
Frames that hang under the global root have an empty ``parent`` in a Frame message
and ``root_frame`` as the TF parent.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Quaternion, Transform, TransformStamped, Vector3
from std_msgs.msg import ColorRGBA, Header
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker, MarkerArray

from tmkit.scene import (
    Box,
    Cone,
    Configuration,
    Cylinder,
    Frame,
    Geometry,
    Grid,
    Joint,
    JointKind,
    Limits,
    Mesh,
    SceneGraph,
    SceneMetadata,
    Sphere,
)
from tmkit.scene.geometry import Shape, ShapeKind
from tmkit.scene.transforms import from_translation_quaternion, to_translation_quaternion
from tmkit_interfaces.msg import AllowedCollision, ReparentEvent
from tmkit_interfaces.msg import Frame as FrameMsg
from tmkit_interfaces.msg import Geometry as GeometryMsg
from tmkit_interfaces.msg import SceneGraph as SceneGraphMsg

CONE_SEGMENTS = 24


def transform_msg(T: np.ndarray) -> Transform:
    (x, y, z), (qx, qy, qz, qw) = to_translation_quaternion(T)
    return Transform(
        translation=Vector3(x=x, y=y, z=z), rotation=Quaternion(x=qx, y=qy, z=qz, w=qw)
    )


def matrix_of(transform: Transform) -> np.ndarray:
    t, r = transform.translation, transform.rotation
    return from_translation_quaternion((t.x, t.y, t.z), (r.x, r.y, r.z, r.w))


def geometry_msg(geometry: Geometry) -> GeometryMsg:
    shape = geometry.shape
    msg = GeometryMsg(
        shape=int(shape.kind),
        dimensions=[float(d) for d in shape.dimensions],
        origin=transform_msg(geometry.T_frame_geometry),
        color=ColorRGBA(
            r=geometry.color[0], g=geometry.color[1], b=geometry.color[2], a=geometry.alpha
        ),
        specular=[float(c) for c in geometry.specular],
        visual=geometry.visual,
        collision=geometry.collision,
        no_shadow=geometry.no_shadow,
        types=sorted(geometry.types),
    )
    msg.mesh_scale = [1.0, 1.0, 1.0]
    if isinstance(shape, Mesh):
        msg.mesh_uri = mesh_uri(shape)
        msg.mesh_scale = [float(s) for s in shape.scale]
        msg.mesh_sha256 = shape.data.sha256 if shape.data is not None else ""
    return msg


def mesh_uri(mesh: Mesh) -> str:
    """The mesh's URI for ROS tools: ``package://`` kept, anything else ``file://``."""
    if mesh.uri.startswith(("package://", "file://")):
        return mesh.uri
    return Path(mesh.path).resolve().as_uri()


def frame_msg(frame: Frame, root: str) -> FrameMsg:
    msg = FrameMsg(
        name=frame.name,
        parent="" if frame.parent == root else frame.parent,
        transform=transform_msg(frame.T_parent_frame),
        multiplier=1.0,
        geometry=[geometry_msg(g) for g in frame.geometry],
    )
    joint = frame.joint
    if joint is not None:
        msg.joint_type = int(joint.kind)
        msg.axis = Vector3(x=joint.axis[0], y=joint.axis[1], z=joint.axis[2])
        msg.variable = joint.variable
        msg.multiplier = joint.multiplier
        msg.offset = joint.offset
        limits = joint.limits
        if limits is not None:
            msg.has_limits = limits.bounded
            msg.lower_limit = limits.lower if limits.bounded else 0.0
            msg.upper_limit = limits.upper if limits.bounded else 0.0
            msg.velocity_limit = limits.velocity or 0.0
            msg.effort_limit = limits.effort or 0.0
    return msg


def scene_msg(graph: SceneGraph, revision: int, stamp: Time, root_frame: str) -> SceneGraphMsg:
    """The whole graph (frames parent-first) at ``revision``."""
    variables = graph.variables
    return SceneGraphMsg(
        header=Header(stamp=stamp, frame_id=root_frame),
        revision=revision,
        frames=[frame_msg(f, graph.root) for f in graph.frames()],
        allowed_collisions=[
            AllowedCollision(frame_a=a, frame_b=b) for a, b in sorted(graph.allowed_collisions)
        ],
        variables=list(variables.names),
        default_configuration=[float(v) for v in variables.default().vector],
        source_files=list(graph.metadata.sources),
    )


def graph_of(msg: SceneGraphMsg, robot_description: str = "") -> SceneGraph:
    """The scene graph a SceneGraph message describes (meshes by URI, without data)."""
    root = msg.header.frame_id or "world"
    frames = [_frame_of(f, root) for f in msg.frames]
    return SceneGraph.from_frames(
        frames,
        root=root,
        allowed=[(a.frame_a, a.frame_b) for a in msg.allowed_collisions],
        metadata=SceneMetadata(
            sources=tuple(msg.source_files), robot_description=robot_description
        ),
    )


def _frame_of(msg: FrameMsg, root: str) -> Frame:
    joint = None
    if msg.joint_type != FrameMsg.FIXED:
        limits = None
        if msg.has_limits or msg.velocity_limit or msg.effort_limit:
            limits = Limits(
                msg.lower_limit if msg.has_limits else -math.inf,
                msg.upper_limit if msg.has_limits else math.inf,
                msg.velocity_limit or None,
                msg.effort_limit or None,
            )
        joint = Joint(
            JointKind(msg.joint_type),
            (msg.axis.x, msg.axis.y, msg.axis.z),
            msg.variable,
            msg.multiplier,
            msg.offset,
            limits,
        )
    return Frame(
        msg.name,
        msg.parent or root,
        matrix_of(msg.transform),
        joint,
        tuple(_geometry_of(g) for g in msg.geometry),
    )


def _geometry_of(msg: GeometryMsg) -> Geometry:
    d = list(msg.dimensions)
    shape: Shape
    if msg.shape == GeometryMsg.BOX:
        shape = Box((d[0], d[1], d[2]))
    elif msg.shape == GeometryMsg.SPHERE:
        shape = Sphere(d[0])
    elif msg.shape == GeometryMsg.CYLINDER:
        shape = Cylinder(d[0], d[1])
    elif msg.shape == GeometryMsg.CONE:
        shape = Cone(d[0], d[1], d[2])
    elif msg.shape == GeometryMsg.GRID:
        shape = Grid((d[0], d[1]), (d[2], d[3]), d[4])
    else:
        scale = tuple(float(s) for s in msg.mesh_scale)
        shape = Mesh(msg.mesh_uri, msg.mesh_uri, (scale[0], scale[1], scale[2]))
    c = msg.color
    return Geometry(
        shape,
        matrix_of(msg.origin),
        (c.r, c.g, c.b),
        c.a,
        tuple(float(s) for s in msg.specular),  # type: ignore[arg-type]
        msg.visual,
        msg.collision,
        msg.no_shadow,
        frozenset(msg.types),
    )


def transforms_msg(
    graph: SceneGraph,
    names: Iterable[str],
    config: Configuration | None,
    stamp: Time,
    root_frame: str,
) -> TFMessage:
    """``T_parent_frame`` of ``names`` at ``config`` (joint motion included)."""
    transforms = []
    for name in names:
        frame = graph[name]
        transforms.append(
            TransformStamped(
                header=Header(
                    stamp=stamp, frame_id=root_frame if frame.parent == graph.root else frame.parent
                ),
                child_frame_id=name,
                transform=transform_msg(graph.local_transform(name, config)),
            )
        )
    return TFMessage(transforms=transforms)


def reparent_msg(
    graph: SceneGraph, frame: str, old_parent: str, revision: int, stamp: Time, root_frame: str
) -> ReparentEvent:
    return ReparentEvent(
        header=Header(stamp=stamp, frame_id=root_frame),
        revision=revision,
        frame=frame,
        old_parent="" if old_parent == graph.root else old_parent,
        new_parent="" if graph[frame].parent == graph.root else graph[frame].parent,
        transform=transform_msg(graph[frame].T_parent_frame),
    )


def markers_msg(graph: SceneGraph, stamp: Time, namespace_prefix: str = "") -> MarkerArray:
    """A marker per visual geometry, in its frame (``frame_locked``: it follows /tf).
    The array starts with a DELETEALL so it replaces what was shown before."""
    markers = [Marker(action=Marker.DELETEALL)]
    for frame in graph.frames():
        for index, geometry in enumerate(frame.geometry):
            if geometry.visual:
                markers.append(_marker(frame.name, index, geometry, stamp, namespace_prefix))
    return MarkerArray(markers=markers)


def _marker(frame: str, index: int, geometry: Geometry, stamp: Time, prefix: str) -> Marker:
    marker = Marker(
        header=Header(stamp=stamp, frame_id=frame),
        ns=prefix + frame,
        id=index,
        action=Marker.ADD,
        frame_locked=True,
        color=ColorRGBA(
            r=geometry.color[0], g=geometry.color[1], b=geometry.color[2], a=geometry.alpha
        ),
    )
    origin = transform_msg(geometry.T_frame_geometry)
    t = origin.translation
    marker.pose.position = Point(x=t.x, y=t.y, z=t.z)
    marker.pose.orientation = origin.rotation
    shape = geometry.shape
    kind = shape.kind
    if isinstance(shape, Box):
        marker.type = Marker.CUBE
        marker.scale = Vector3(x=shape.dimension[0], y=shape.dimension[1], z=shape.dimension[2])
    elif isinstance(shape, Sphere):
        marker.type = Marker.SPHERE
        marker.scale = Vector3(x=2 * shape.radius, y=2 * shape.radius, z=2 * shape.radius)
    elif isinstance(shape, Cylinder):
        marker.type = Marker.CYLINDER
        marker.scale = Vector3(x=2 * shape.radius, y=2 * shape.radius, z=shape.height)
    elif isinstance(shape, Grid):
        marker.type = Marker.CUBE
        marker.scale = Vector3(x=shape.dimension[0], y=shape.dimension[1], z=shape.thickness)
    elif isinstance(shape, Cone):
        marker.type = Marker.TRIANGLE_LIST
        marker.scale = Vector3(x=1.0, y=1.0, z=1.0)
        marker.points = _cone_triangles(shape)
    elif kind == ShapeKind.MESH and isinstance(shape, Mesh):
        marker.type = Marker.MESH_RESOURCE
        marker.mesh_resource = mesh_uri(shape)
        marker.scale = Vector3(x=shape.scale[0], y=shape.scale[1], z=shape.scale[2])
    return marker


def _cone_triangles(cone: Cone) -> Sequence[Point]:
    angles = np.linspace(0.0, 2.0 * math.pi, CONE_SEGMENTS + 1)
    points: list[Point] = []
    for a0, a1 in itertools.pairwise(angles):
        b0 = Point(x=cone.start_radius * math.cos(a0), y=cone.start_radius * math.sin(a0), z=0.0)
        b1 = Point(x=cone.start_radius * math.cos(a1), y=cone.start_radius * math.sin(a1), z=0.0)
        t0 = Point(
            x=cone.end_radius * math.cos(a0), y=cone.end_radius * math.sin(a0), z=cone.height
        )
        t1 = Point(
            x=cone.end_radius * math.cos(a1), y=cone.end_radius * math.sin(a1), z=cone.height
        )
        points += [b0, b1, t1, b0, t1, t0]  # the side
        points += [Point(x=0.0, y=0.0, z=0.0), b1, b0]  # the bottom cap
        points += [Point(x=0.0, y=0.0, z=cone.height), t0, t1]  # the top cap
    return points
