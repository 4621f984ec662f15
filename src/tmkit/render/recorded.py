"""A recorded run as a :class:`~tmkit.render.timeline.Timeline`, with the series the plots
show: from an MCAP recording of the graph, without re-running anything.

Topics read (all optional but ``/joint_states``):

- ``/joint_states`` (sensor_msgs/JointState): the robot's configuration; names that are
  scene variables set them (mimic joints follow their variable);
- ``/scene/graph`` (tmkit_interfaces/SceneGraph, latched): the scene, from its first
  message, unless a scene is given;
- ``/sim/object_poses`` (tf2_msgs/TFMessage): the objects' true poses in the root frame;
  without it (or for objects it lacks), poses follow the scene graph as
  ``/scene/reparent`` changes it;
- ``/scene/reparent`` (tmkit_interfaces/ReparentEvent): grasps and releases, the key frames;
- ``/control/execute/_action/feedback`` (Execute feedback): the task action of each step,
  the key frames' labels, and the span of the execution;
- ``/control/state`` and ``/control/statistics``: the tracking and loop-timing series.

Every time is the message's log time (when the recorder received it: one clock for every
topic). The timeline covers the execution (the span of the Execute feedback, widened by
``margin`` s each side and to every reparent), or the whole of ``/joint_states`` when the
recording has no execution or ``whole`` is set. Joint states are taken every
``sample_period`` s and only those are decoded.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from tmkit.errors import TmkitError, one_of
from tmkit.plan.model import Reparent, TaskMotionPlan
from tmkit.render.errors import RenderError
from tmkit.render.plan_replay import movable_objects, moves_with_a_joint, pose_row
from tmkit.render.recorded_messages import (
    JOINT_STATES,
    REPARENT,
    SCENE_GRAPH,
    RecordedMessages,
    ReparentRecord,
    collect_messages,
)
from tmkit.render.scene_message import graph_of_message
from tmkit.render.series import LoopSeries, TrackingSeries, loop_series, tracking_series
from tmkit.render.timeline import KeyFrame, KeyKind, Timeline
from tmkit.scene.config import Configuration
from tmkit.scene.graph import SceneGraph

FloatArray = npt.NDArray[np.float64]

NS = 1_000_000_000


@dataclass(frozen=True)
class RecordingSettings:
    """How a recording becomes a timeline (see the module docstring): ``sample_period``
    (s), ``margin`` (s), ``whole``; ``movable_type`` is the objects' geometry type."""

    sample_period: float = 0.02
    margin: float = 1.0
    whole: bool = False
    movable_type: str = "moveable"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.sample_period) and self.sample_period > 0.0):
            raise RenderError(f"sample_period is {self.sample_period}", expected="> 0 s")
        if not (math.isfinite(self.margin) and self.margin >= 0.0):
            raise RenderError(f"margin is {self.margin}", expected=">= 0 s")


@dataclass(frozen=True, eq=False)
class RecordedRun:
    """A recording read for pictures: its ``timeline``, the ``tracking`` and ``loop``
    series (``None`` when not recorded), the log time (ns) of the timeline's 0, and the
    topics the recording holds."""

    timeline: Timeline
    tracking: TrackingSeries | None
    loop: LoopSeries | None
    start_ns: int
    topics: tuple[str, ...]


def _window(found: RecordedMessages, settings: RecordingSettings) -> tuple[int, int]:
    first, last = found.joint_states[0][0], found.joint_states[-1][0]
    if settings.whole or not found.feedback:
        return first, last
    margin = int(settings.margin * NS)
    times = [t for t, _ in found.feedback] + [e.time_ns for e in found.events]
    return max(first, min(times) - margin), min(last, max(times) + margin)


class _Configurations:
    """Joint states → configuration vectors (names resolved once per name list)."""

    def __init__(self, graph: SceneGraph, start: FloatArray, path: Path) -> None:
        self.table = graph.variables
        self.q = np.array(start)
        self.path = path
        self.matched = False
        self._maps: dict[tuple[str, ...], tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]] = {}

    def update(self, msg: Any) -> FloatArray:
        names = tuple(msg.name)
        mapping = self._maps.get(names)
        if mapping is None:
            pairs = [(i, self.table.index[n]) for i, n in enumerate(names) if n in self.table]
            mapping = (
                np.array([p[0] for p in pairs], dtype=np.intp),
                np.array([p[1] for p in pairs], dtype=np.intp),
            )
            self._maps[names] = mapping
        source, target = mapping
        positions = np.asarray(msg.position, dtype=np.float64)
        if target.size and positions.size == len(names):
            self.q[target] = positions[source]
            self.matched = True
        return self.q.copy()


def _start_vector(graph: SceneGraph, msg: Any) -> FloatArray:
    table = graph.variables
    q = np.array(table.default().vector)
    if msg is not None:
        for name, value in zip(msg.variables, msg.default_configuration, strict=False):
            if name in table:
                q[table.index[name]] = value
    return q


def _labels(
    events: Sequence[ReparentRecord],
    feedback: Sequence[tuple[int, str]],
    plan: TaskMotionPlan | None,
    root: str,
) -> list[str]:
    planned: list[tuple[str, str, str]] = []
    if plan is not None:
        for step in plan.steps:
            for segment in step.segments:
                if isinstance(segment, Reparent):
                    planned.append((segment.frame, segment.new_parent, step.action or ""))
    labels = []
    times = [t for t, _ in feedback]
    for i, event in enumerate(events):
        parent = event.new_parent or root
        label = ""
        if i < len(planned) and planned[i][:2] == (event.frame, parent):
            label = planned[i][2]
        if not label and times:
            j = int(np.searchsorted(times, event.time_ns, side="right")) - 1
            label = feedback[j][1] if j >= 0 else ""
        labels.append(label or f"reparent {event.frame}")
    return labels


def _apply(graph: SceneGraph, event: ReparentRecord, path: Path) -> SceneGraph:
    parent = event.new_parent or graph.root
    try:
        return graph.replace(graph[event.frame].moved(graph.require(parent), event.T_parent_frame))
    except TmkitError as error:
        raise RenderError(
            f"{path}: the {REPARENT} event at log time {event.time_ns} ns does not fit the "
            f"scene: {error.message}",
            expected=error.expected or "events of the recorded scene",
        ) from None


class _Samples:
    """Builds the timeline's samples: configurations from the joint states, the scene
    graph as the reparent events change it, object poses measured (else kinematic)."""

    def __init__(
        self, found: RecordedMessages, graph: SceneGraph, objects: tuple[str, ...], path: Path
    ) -> None:
        self.found, self.graph, self.objects, self.path = found, graph, objects, path
        self.configurations = _Configurations(graph, _start_vector(graph, found.graph_msg), path)
        self.pose_times = [t for t, _ in found.poses]
        self.current, self.pending = graph, 0
        self.times: list[float] = []
        self.rows: list[FloatArray] = []
        self.poses: list[FloatArray] = []

    def events_until(self, t: int) -> list[tuple[ReparentRecord, int, SceneGraph]]:
        """Apply the events at or before ``t``: each, its index, and the graph after it."""
        applied = []
        events = self.found.events
        while self.pending < len(events) and events[self.pending].time_ns <= t:
            event = events[self.pending]
            self.current = _apply(self.current, event, self.path)
            applied.append((event, self.pending, self.current))
            self.pending += 1
        return applied

    def add(self, t: int, start_ns: int, data: bytes) -> None:
        q = self.configurations.update(self.found.joint_state_decoder(data))
        j = int(np.searchsorted(self.pose_times, t, side="right")) - 1
        measured = self.found.poses[j][1] if j >= 0 else {}
        config = Configuration(self.graph.variables, q)
        rows = [
            measured[name] if name in measured else pose_row(self.current.T_world(name, config))
            for name in self.objects
        ]
        self.poses.append(np.array(rows).reshape(len(self.objects), 7))
        self.times.append((t - start_ns) / NS)
        self.rows.append(q)


def _timeline(
    found: RecordedMessages,
    graph: SceneGraph,
    window: tuple[int, int],
    plan: TaskMotionPlan | None,
    settings: RecordingSettings,
    path: Path,
) -> Timeline:
    start_ns, end_ns = window
    objects = movable_objects(graph, settings.movable_type)
    samples: list[tuple[int, bytes]] = []
    for t, data in found.joint_states:
        if t <= start_ns:
            samples = [(start_ns, data)]  # the state at the start
        elif t <= end_ns:
            samples.append((t, data))
    labels = _labels(found.events, found.feedback, plan, graph.root)
    builder = _Samples(found, graph, objects, path)
    keys = [KeyFrame(0.0, KeyKind.INITIAL, "initial state")]
    for t, data in samples:
        for event, index, after in builder.events_until(t):
            if event.time_ns >= start_ns:
                parent = event.new_parent or graph.root
                kind = KeyKind.GRASP if moves_with_a_joint(after, parent) else KeyKind.RELEASE
                at = (event.time_ns - start_ns) / NS
                keys.append(KeyFrame(at, kind, labels[index], event.frame, parent))
        builder.add(t, start_ns, data)
    if not builder.configurations.matched:
        raise RenderError(
            f"{path}: the {JOINT_STATES} messages name none of the scene's variables",
            expected=f"joint names of the scene's robot, {one_of(graph.variables.names)}",
        )
    keys.append(KeyFrame(builder.times[-1], KeyKind.FINAL, "final state"))
    n = len(builder.times)
    return Timeline(
        graph=graph,
        times=np.array(builder.times),
        configurations=np.array(builder.rows),
        objects=objects,
        object_poses=np.array(builder.poses).reshape(n, len(objects), 7),
        key_frames=tuple(keys),
        source=str(path),
    )


def read_run(
    path: str | Path,
    *,
    scene: SceneGraph | None = None,
    plan: TaskMotionPlan | None = None,
    settings: RecordingSettings | None = None,
) -> RecordedRun:
    """The run recorded in the MCAP file at ``path`` (see the module docstring). ``scene``
    replaces the recorded scene graph; ``plan`` (the executed plan) labels the key frames
    with its actions where its reparents match the recorded ones in order."""
    path = Path(path)
    settings = settings or RecordingSettings()
    found = collect_messages(path, settings.sample_period)
    if scene is None and found.graph_msg is None:
        raise RenderError(
            f"{path}: the recording has no {SCENE_GRAPH} message to take the scene from",
            expected="a recording that includes the scene node's /scene/graph, or the scene "
            "files given (--scene FILES)",
        )
    graph = (
        scene if scene is not None else graph_of_message(found.graph_msg, f"{path}: {SCENE_GRAPH}")
    )
    start_ns, end_ns = _window(found, settings)
    timeline = _timeline(found, graph, (start_ns, end_ns), plan, settings, path)

    def within(rows: Sequence[tuple[int, Any]]) -> tuple[list[float], list[Any]]:
        kept = [(t, m) for t, m in rows if start_ns <= t <= end_ns]
        return [(t - start_ns) / NS for t, _ in kept], [m for _, m in kept]

    tracking = tracking_series(*within(found.states)) if found.states else None
    loop = loop_series(*within(found.windows)) if found.windows else None
    return RecordedRun(timeline, tracking, loop, start_ns, found.topics)
