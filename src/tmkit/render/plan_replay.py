"""A plan replayed kinematically over its scene: the :class:`~tmkit.render.timeline.Timeline`
of a task-motion plan, without simulating anything.

The replay does what execution does, without physics:

- it starts at the plan's start configuration (variables it does not name: the scene's
  defaults);
- each motion is timed as the planner times one (:func:`tmkit.motion.timing.time_parametrize`
  within the URDF velocity limits and the motion settings' acceleration time, unless the
  plan carries times) and followed by quintic rest-to-rest interpolation between its
  points, exactly as the controller interpolates (:mod:`tmkit.control.interpolation`); a
  motion that does not start where the robot is first moves there;
- each reparent (``r FRAME NEW_PARENT``) changes the scene graph keeping the frame's
  absolute pose (:meth:`SceneGraph.reparent`), so a grasped object moves with the gripper
  frame and a released one stays where it was put; the replay holds still for
  ``reparent_pause`` s there, as the robot does while its gripper closes or opens.

Key frames are the initial state, every reparent (a grasp when the new parent moves with a
joint, else a release; labelled with the step's task action) and the final state. A plan
that names a variable or frame the scene lacks is a :class:`RenderError` naming the plan
file, line and column when the plan's text is given, and the names the scene has.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tmkit.errors import TmkitError, one_of
from tmkit.plan.model import AllowedContacts, MotionSegment, PlanStep, Reparent, TaskMotionPlan
from tmkit.render.errors import RenderError
from tmkit.render.plan_statements import PlanStatements
from tmkit.render.timeline import KeyFrame, KeyKind, Timeline
from tmkit.scene.config import Configuration, VariableTable
from tmkit.scene.graph import SceneGraph
from tmkit.scene.transforms import matrix_to_quaternion

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class ReplaySettings:
    """How a plan is replayed: ``sample_period`` (s) between samples inside a motion;
    ``reparent_pause`` (s) held at each grasp and release; ``final_hold`` (s) held at the
    end; ``velocity_scale`` and ``acceleration_time`` time untimed motions as
    :class:`~tmkit.motion.settings.MotionSettings` does; ``movable_type`` is the geometry
    type of the objects whose poses are followed."""

    sample_period: float = 0.02
    reparent_pause: float = 0.5
    final_hold: float = 1.0
    velocity_scale: float = 1.0
    acceleration_time: float = 0.5
    movable_type: str = "moveable"

    def __post_init__(self) -> None:
        checks = {
            "sample_period": self.sample_period > 0.0,
            "reparent_pause": self.reparent_pause >= 0.0,
            "final_hold": self.final_hold >= 0.0,
            "velocity_scale": 0.0 < self.velocity_scale <= 1.0,
            "acceleration_time": self.acceleration_time > 0.0,
        }
        for name, ok in checks.items():
            value = getattr(self, name)
            if not (ok and math.isfinite(value)):
                raise RenderError(f"replay setting {name} is {value}", expected="a valid value")


def movable_objects(graph: SceneGraph, movable_type: str) -> tuple[str, ...]:
    """Fixed frames whose geometry has ``movable_type``, in frame order."""
    return tuple(f.name for f in graph.frames() if f.joint is None and f.isa(movable_type))


def moves_with_a_joint(graph: SceneGraph, name: str) -> bool:
    """Whether frame ``name`` (or the root) moves when some joint moves."""
    return name != graph.root and not graph.is_static(name)


def pose_row(T: FloatArray) -> FloatArray:
    """``x y z qx qy qz qw`` of a 4×4 transform."""
    return np.array([T[0, 3], T[1, 3], T[2, 3], *matrix_to_quaternion(T[:3, :3])])


class _Replay:
    def __init__(
        self,
        plan: TaskMotionPlan,
        graph: SceneGraph,
        source: str,
        text: str | None,
        settings: ReplaySettings,
    ) -> None:
        self.plan, self.graph, self.source, self.settings = plan, graph, source, settings
        self.text = PlanStatements(source, text)
        self.table: VariableTable = graph.variables
        self.objects = movable_objects(graph, settings.movable_type)
        self.times: list[float] = []
        self.configurations: list[FloatArray] = []
        self.poses: list[FloatArray] = []
        self.keys: list[KeyFrame] = []
        self.motions = 1 if plan.start is not None else 0  # `m` statements seen
        self.reparents = 0
        # poses of the objects that no joint moves, for the graph they were computed in
        self._fixed_graph: SceneGraph | None = None
        self._fixed: dict[str, FloatArray] = {}

    def error(
        self, message: str, keyword: str, ordinal: int, word: str, expected: str
    ) -> RenderError:
        location = self.text.locate(keyword, ordinal, word)
        where = "" if location is not None else f"{self.source}: "
        return RenderError(where + message, location=location, expected=expected)

    def run(self) -> Timeline:
        q = self.start()
        graph, t = self.graph, 0.0
        self.sample(graph, t, q)
        self.keys.append(KeyFrame(0.0, KeyKind.INITIAL, "initial state"))
        for number, step in enumerate(self.plan.steps, start=1):
            for segment in step.segments:
                if isinstance(segment, MotionSegment):
                    t, q = self.motion(graph, t, q, segment)
                    self.motions += 1
                elif isinstance(segment, AllowedContacts):
                    continue  # allowed contacts change nothing that is drawn
                else:
                    graph = self.reparent(graph, t, q, segment, step, number)
                    self.reparents += 1
                    if self.settings.reparent_pause > 0.0:
                        t += self.settings.reparent_pause
                        self.sample(graph, t, q)
        if self.settings.final_hold > 0.0:
            t += self.settings.final_hold
            self.sample(graph, t, q)
        self.keys.append(KeyFrame(t, KeyKind.FINAL, "final state"))
        return Timeline(
            graph=self.graph,
            times=np.array(self.times),
            configurations=np.array(self.configurations).reshape(len(self.times), len(self.table)),
            objects=self.objects,
            object_poses=np.array(self.poses).reshape(len(self.times), len(self.objects), 7),
            key_frames=tuple(self.keys),
            source=self.source,
        )

    def start(self) -> FloatArray:
        q = np.array(self.table.default().vector)
        start = self.plan.start
        if start is None:
            return q
        for name, value in zip(start.variables, start.values, strict=True):
            if name not in self.table:
                raise self.error(
                    f"the start configuration names variable '{name}', which the scene does "
                    "not have",
                    "m",
                    0,
                    name,
                    one_of(self.table.names),
                )
            q[self.table.index_of(name)] = value
        return q

    def sample(self, graph: SceneGraph, t: float, q: FloatArray) -> None:
        if self.times and t <= self.times[-1]:  # a zero-length step: keep the later state
            self.times.pop(), self.configurations.pop(), self.poses.pop()
        config = Configuration(self.table, q)
        if graph is not self._fixed_graph:
            self._fixed_graph = graph
            self._fixed = {
                name: pose_row(graph.T_world(name, config))
                for name in self.objects
                if not moves_with_a_joint(graph, name)
            }
        fixed = self._fixed
        self.times.append(t)
        self.configurations.append(np.array(q))
        self.poses.append(
            np.array(
                [
                    fixed[name] if name in fixed else pose_row(graph.T_world(name, config))
                    for name in self.objects
                ]
            )
        )

    def motion(
        self, graph: SceneGraph, t: float, q: FloatArray, segment: MotionSegment
    ) -> tuple[float, FloatArray]:
        from tmkit.control.interpolation import TrajectoryInterpolator, TrajectoryPoints

        for name in segment.variables:
            if name not in self.table:
                raise self.error(
                    f"a motion names variable '{name}', which the scene does not have",
                    "m",
                    self.motions,
                    name,
                    one_of(self.table.names),
                )
        indices = self.table.indices(segment.variables)
        times, points = self.timed(segment, q[indices])
        if len(times) < 2:
            q = q.copy()
            q[indices] = points[-1]
            self.sample(graph, t, q)
            return t, q
        zeros = np.zeros_like(points)
        interpolator = TrajectoryInterpolator(TrajectoryPoints(times, points, zeros, zeros))
        duration = float(times[-1])
        # every sample period, and exactly at every waypoint
        local = np.union1d(np.arange(0.0, duration, self.settings.sample_period), times)
        local = local[np.r_[True, np.diff(local) > 1e-6]]
        if duration - local[-1] <= 1e-6:
            local = local[:-1]
        position, velocity, acceleration = (np.zeros(len(indices)) for _ in range(3))
        q = q.copy()
        for s in (*local[1:], duration):
            interpolator.evaluate(float(s), position, velocity, acceleration)
            q[indices] = position
            self.sample(graph, t + float(s), q)
        return t + duration, q

    def timed(self, segment: MotionSegment, current: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The motion's times and points, starting where the robot is."""
        from tmkit.motion.result import timing_limits
        from tmkit.motion.settings import MotionSettings
        from tmkit.motion.timing import segment_duration, time_parametrize

        settings = MotionSettings(
            velocity_scale=self.settings.velocity_scale,
            acceleration_time=self.settings.acceleration_time,
        )
        v_max, a_max = timing_limits(self.table, segment.variables, settings)
        points = np.asarray(segment.waypoints)
        if segment.times is None:
            if np.max(np.abs(points[0] - current)) > 1e-9:
                points = np.vstack([current, points])
            timed = time_parametrize(points, v_max, a_max, speed_scale=settings.velocity_scale)
            return timed.times, timed.positions
        v_max, a_max = v_max * settings.velocity_scale, a_max * settings.velocity_scale**2
        times = np.asarray(segment.times)
        if np.max(np.abs(points[0] - current)) > 1e-9:
            lead = max(segment_duration(points[0] - current, v_max, a_max), 1e-3)
            times = np.concatenate([[0.0], times + lead])
            points = np.vstack([current, points])
        return times, points

    def reparent(
        self,
        graph: SceneGraph,
        t: float,
        q: FloatArray,
        segment: Reparent,
        step: PlanStep,
        number: int,
    ) -> SceneGraph:
        frame, parent = segment.frame, segment.new_parent
        if frame not in graph:
            raise self.error(
                f"step {number} reparents frame '{frame}', which the scene does not have",
                "r",
                self.reparents,
                frame,
                one_of(graph.names()),
            )
        if parent != graph.root and parent not in graph:
            raise self.error(
                f"step {number} reparents '{frame}' under '{parent}', a frame the scene does "
                "not have",
                "r",
                self.reparents,
                parent,
                one_of([graph.root, *graph.names()]),
            )
        try:
            moved = graph.reparent(frame, parent, Configuration(self.table, q))
        except TmkitError as error:
            raise self.error(
                f"step {number} cannot reparent '{frame}' under '{parent}': {error.message}",
                "r",
                self.reparents,
                frame,
                error.expected or "a fixed frame and a new parent outside its subtree",
            ) from None
        kind = KeyKind.GRASP if moves_with_a_joint(moved, parent) else KeyKind.RELEASE
        label = step.action or f"reparent {frame}"
        self.keys.append(KeyFrame(t, kind, label, frame, parent))
        return moved


def replay_plan(
    plan: TaskMotionPlan,
    graph: SceneGraph,
    *,
    source: str = "<plan>",
    text: str | None = None,
    settings: ReplaySettings | None = None,
) -> Timeline:
    """The timeline of ``plan`` replayed over ``graph`` (see the module docstring).
    ``source`` names the plan in errors; with the plan file's ``text`` they also give the
    line and column."""
    return _Replay(plan, graph, source, text, settings or ReplaySettings()).run()
