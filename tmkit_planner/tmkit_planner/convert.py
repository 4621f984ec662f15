"""Conversions between the planner core (``tmkit.tmp``) and ROS messages.

- the scene node's ``SceneGraph`` message → a :class:`~tmkit.scene.graph.SceneGraph`
  for planning: the frames, parents, transforms, joints and allowed pairs of the
  message, with the geometry (mesh data included) of the domain's loaded scene for every
  frame whose geometry is the same (the message carries meshes by URI only);
- a start ``JointState`` → a :class:`~tmkit.scene.config.Configuration`;
- a :class:`~tmkit.plan.model.TaskMotionPlan` → ``TaskMotionPlan`` (timed motions as
  ``JointTrajectory`` with zero velocities and accelerations at the waypoints: the
  rest-to-rest quintic timing of the motion layer);
- statistics, progress and outcomes → ``PlanStatistics``, feedback and result codes.

Bad input raises :class:`RequestError` with the result code it maps to.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from builtin_interfaces.msg import Duration
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tmkit.errors import one_of
from tmkit.plan.model import AllowedContacts, MotionSegment, TaskMotionPlan
from tmkit.scene.config import Configuration
from tmkit.scene.frame import Frame, Joint, JointKind, Limits
from tmkit.scene.geometry import Box, Cone, Cylinder, Geometry, Grid, Mesh, Shape, Sphere
from tmkit.scene.graph import SceneGraph, SceneMetadata
from tmkit.scene.transforms import from_translation_quaternion
from tmkit.tmp import Outcome, Progress, TmpStatistics
from tmkit_interfaces.action import Plan
from tmkit_interfaces.msg import AllowedCollision, PlanSegment, PlanStatistics, PlanStep
from tmkit_interfaces.msg import Geometry as GeometryMsg
from tmkit_interfaces.msg import TaskMotionPlan as TaskMotionPlanMsg

R = Plan.Result
OUTCOME_CODES = {
    Outcome.SUCCESS: R.SUCCESS,
    Outcome.INVALID_START: R.INVALID_START,
    Outcome.UNREACHABLE_GOAL: R.UNREACHABLE_GOAL,
    Outcome.NO_PLAN_WITHIN_STEPS: R.NO_PLAN_WITHIN_STEPS,
    Outcome.TIMED_OUT: R.TIMED_OUT,
    Outcome.CANCELED: R.CANCELED,
}


class RequestError(Exception):
    """A goal the planner cannot take: ``code`` is its result code."""

    def __init__(self, code: int, message: str) -> None:
        super().__init__(message)
        self.code = code
        self.message = message


# ------------------------------------------------------------------ scenes
def _matrix(transform: Any) -> np.ndarray:
    t, r = transform.translation, transform.rotation
    return from_translation_quaternion((t.x, t.y, t.z), (r.x, r.y, r.z, r.w))


def _shape(msg: Any) -> Shape | None:
    d = [float(v) for v in msg.dimensions]
    kind = msg.shape
    if kind == GeometryMsg.BOX and len(d) == 3:
        return Box((d[0], d[1], d[2]))
    if kind == GeometryMsg.SPHERE and len(d) == 1:
        return Sphere(d[0])
    if kind == GeometryMsg.CYLINDER and len(d) == 2:
        return Cylinder(d[0], d[1])
    if kind == GeometryMsg.CONE and len(d) == 3:
        return Cone(d[0], d[1], d[2])
    if kind == GeometryMsg.GRID and len(d) == 5:
        return Grid((d[0], d[1]), (d[2], d[3]), d[4])
    return None  # a mesh, or malformed


def mesh_uri(mesh: Mesh) -> str:
    """The URI the scene node sends for a mesh (``package://`` kept, else ``file://``)."""
    if mesh.uri.startswith(("package://", "file://")):
        return mesh.uri
    return Path(mesh.path).resolve().as_uri()


def _same_shape(shape: Shape, msg: Any) -> bool:
    if isinstance(shape, Mesh):
        if msg.shape != GeometryMsg.MESH or msg.mesh_uri != mesh_uri(shape):
            return False
        return bool(np.allclose([float(s) for s in msg.mesh_scale], shape.scale))
    other = _shape(msg)
    if other is None or type(other) is not type(shape):
        return False
    return bool(np.allclose(other.dimensions, shape.dimensions, atol=1e-12))


def _same_geometry(known: tuple[Geometry, ...], msgs: Any) -> bool:
    if len(known) != len(msgs):
        return False
    for geometry, msg in zip(known, msgs, strict=True):
        if not _same_shape(geometry.shape, msg) or geometry.collision != msg.collision:
            return False
        if not np.allclose(geometry.T_frame_geometry, _matrix(msg.origin), atol=1e-9):
            return False
    return True


def _geometry(frame: str, msg: Any) -> Geometry:
    shape = _shape(msg)
    if shape is None:
        raise RequestError(
            R.INVALID_START,
            f"frame '{frame}' of the scene node's scene has a mesh (or malformed geometry) "
            "that the planner's domain scene does not have",
        )
    c = msg.color
    return Geometry(
        shape,
        _matrix(msg.origin),
        (c.r, c.g, c.b),
        c.a,
        (float(msg.specular[0]), float(msg.specular[1]), float(msg.specular[2])),
        msg.visual,
        msg.collision,
        msg.no_shadow,
        frozenset(msg.types),
    )


def _joint(msg: Any) -> Joint | None:
    if msg.joint_type == 0:
        return None
    limits = None
    if msg.has_limits or msg.velocity_limit or msg.effort_limit:
        limits = Limits(
            msg.lower_limit if msg.has_limits else -math.inf,
            msg.upper_limit if msg.has_limits else math.inf,
            msg.velocity_limit or None,
            msg.effort_limit or None,
        )
    axis = (msg.axis.x, msg.axis.y, msg.axis.z)
    return Joint(JointKind(msg.joint_type), axis, msg.variable, msg.multiplier, msg.offset, limits)


def scene_of(msg: Any, reference: SceneGraph) -> SceneGraph:
    """The scene graph of a ``SceneGraph`` message, with ``reference``'s geometry where
    a frame's geometry is the same."""
    root = msg.header.frame_id or reference.root
    frames = []
    for f in msg.frames:
        known = reference.get(f.name)
        if known is not None and _same_geometry(known.geometry, f.geometry):
            geometry = known.geometry
        else:
            geometry = tuple(_geometry(f.name, g) for g in f.geometry)
        frames.append(Frame(f.name, f.parent or root, _matrix(f.transform), _joint(f), geometry))
    metadata = replace(reference.metadata, sources=tuple(msg.source_files))
    try:
        return SceneGraph.from_frames(
            frames,
            root=root,
            allowed=[(a.frame_a, a.frame_b) for a in msg.allowed_collisions],
            metadata=SceneMetadata(metadata.sources, metadata.robot_description, ()),
        )
    except Exception as error:  # a scene message that is not a tree
        raise RequestError(R.INVALID_START, f"the scene node's scene is invalid: {error}") from None


def start_of(msg: Any, scene: SceneGraph, base: Configuration, strict: bool) -> Configuration:
    """``base`` with the positions of a ``JointState``. With ``strict`` (a goal's start),
    a name that is neither a variable nor a joint of the scene is an error; otherwise
    such names are ignored (``/joint_states`` may hold other robots' joints)."""
    names, positions = list(msg.name), list(msg.position)
    if len(names) != len(positions):
        raise RequestError(
            R.INVALID_GOAL, f"the start names {len(names)} joints but gives {len(positions)} values"
        )
    table = scene.variables
    values: dict[str, float] = {}
    for name, value in zip(names, positions, strict=True):
        if not math.isfinite(value):
            raise RequestError(R.INVALID_GOAL, f"the start value of '{name}' is {value}")
        if name in table:
            values[name] = float(value)
        elif strict:
            frame = scene.get(name)
            if frame is None or frame.joint is None:
                raise RequestError(
                    R.UNKNOWN_OBJECT,
                    f"the start names '{name}', which is not a joint of the scene "
                    f"({one_of(table.names)})",
                )
    return base.with_values(values)


# ------------------------------------------------------------------ plans and results
def _duration(seconds: float) -> Duration:
    nanoseconds = round(seconds * 1e9)
    return Duration(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def trajectory_of(segment: MotionSegment) -> JointTrajectory:
    times = segment.times if segment.times is not None else np.arange(len(segment.waypoints))
    zeros = [0.0] * len(segment.variables)
    return JointTrajectory(
        joint_names=list(segment.variables),
        points=[
            JointTrajectoryPoint(
                positions=[float(v) for v in q],
                velocities=zeros,
                accelerations=zeros,
                time_from_start=_duration(float(t)),
            )
            for q, t in zip(segment.waypoints, times, strict=True)
        ],
    )


def plan_msg(plan: TaskMotionPlan, header: Header, domain: str, revision: int) -> TaskMotionPlanMsg:
    steps = []
    for step in plan.steps:
        segments = []
        for segment in step.segments:
            if isinstance(segment, MotionSegment):
                segments.append(
                    PlanSegment(kind=PlanSegment.MOTION, trajectory=trajectory_of(segment))
                )
            elif isinstance(segment, AllowedContacts):
                segments.append(
                    PlanSegment(
                        kind=PlanSegment.CONTACTS,
                        allow_contacts=[
                            AllowedCollision(frame_a=a, frame_b=b) for a, b in segment.allow
                        ],
                        end_contacts=[
                            AllowedCollision(frame_a=a, frame_b=b) for a, b in segment.end
                        ],
                    )
                )
            else:
                segments.append(
                    PlanSegment(
                        kind=PlanSegment.REPARENT,
                        frame=segment.frame,
                        new_parent=segment.new_parent,
                    )
                )
        steps.append(PlanStep(action=step.action or "", segments=segments))
    start = plan.start
    return TaskMotionPlanMsg(
        header=header,
        variables=list(start.variables) if start is not None else [],
        start=[float(v) for v in start.values] if start is not None else [],
        steps=steps,
        domain=domain,
        scene_revision=revision,
    )


def statistics_msg(stats: TmpStatistics, total_time: float) -> PlanStatistics:
    return PlanStatistics(
        total_time=total_time,
        task_time=stats.task_time,
        motion_time=stats.motion_time,
        verify_time=stats.verify_time,
        horizon=stats.horizon,
        task_plans=stats.task_plans,
        refinements_tried=stats.refinements_tried,
        refinements_failed=stats.refinements_failed,
        cache_hits=stats.cache_hits,
        ground_actions=stats.ground_actions,
        ground_fluents=stats.ground_fluents,
        peak_memory=stats.peak_memory,
    )


def feedback_msg(progress: Progress | None, elapsed: float, queued: bool = False) -> Any:
    feedback = Plan.Feedback()
    feedback.elapsed = elapsed
    if progress is None:
        feedback.phase = Plan.Feedback.PHASE_SETUP
        feedback.phase_name = "queued" if queued else "setup"
        return feedback
    feedback.phase = int(progress.phase)
    feedback.phase_name = progress.phase.label
    feedback.horizon = progress.horizon
    feedback.task_plans = progress.task_plans
    feedback.operators_refined = progress.refined
    feedback.operators_failed = progress.failed
    feedback.current_action = progress.action
    return feedback
