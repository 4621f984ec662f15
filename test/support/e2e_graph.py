"""The whole default node graph (config/graphs/default.yaml: recorder, scene, sim,
control, planner) run by the launcher's own :class:`~tmkit.cli.graph_session.GraphSession`
for end-to-end tests and the execution benchmark, with the simulation in lockstep (so a
run is deterministic whatever the machine's load) and the controller on its time; a
probe node with the planner's and the controller's action clients; and what a run is
checked against: the object poses at the end of the plan (the scene layer replaying
its reparents), the true poses from ``/sim/object_poses``, and when each object was held
(from the scene's reparent events).
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from support.control_rig import ControlProbe, Stepper
from support.ros import REPO_ROOT

GRAPH_FILE = REPO_ROOT / "config" / "graphs" / "default.yaml"
DOMAINS = REPO_ROOT / "config" / "domains"
SUSSMAN_START = DOMAINS / "sussman" / "sussman-start.robray"
#: Lockstep: each step waits (up to this many wall seconds) for the controller's
#: answer to the previous joint state.
COMMAND_TIMEOUT_S = 1.0
UP_TIMEOUT_S = 240.0


def lockstep_parameters(
    recording: Path,
    scene_files: Sequence[Path],
    cache: Path,
    sim: Mapping[str, Any] | None = None,
    control: Mapping[str, Any] | None = None,
) -> dict[str, dict[str, Any]]:
    """Inline parameters for the default graph: the recorder writes ``recording``, the
    scene node (and so the planner, which plans from its scene) loads ``scene_files``
    and keeps its state file next to the recording, the simulation runs in lockstep
    with its model cache in ``cache``, the controller on the simulation's time. ``sim``
    and ``control`` add or override parameters."""
    return {
        "recorder": {"output": str(recording)},
        "scene": {
            "scene_files": [str(f) for f in scene_files],
            "state_file": str(recording.parent / "scene_state.json"),
        },
        "sim": {
            "mode": "lockstep",
            "lockstep_command_timeout": COMMAND_TIMEOUT_S,
            "cache_dir": str(cache),
            **(sim or {}),
        },
        "control": {"use_sim_time": True, **(control or {})},
    }


@contextlib.contextmanager
def running_graph(
    env: Mapping[str, str],
    log_dir: Path,
    parameters: Mapping[str, Mapping[str, Any]],
    graph_file: Path = GRAPH_FILE,
) -> Iterator[Any]:
    """The graph of ``graph_file`` with ``parameters``, every node up, while the block
    runs; then stopped (SIGINT first), so the recorder closes its file. Node logs are
    ``log_dir/NAME.log``. The session is the block's value (``check()`` raises if a
    node died)."""
    from tmkit.cli.graph_session import GraphSession, with_parameters
    from tmkit.launch.graph_file import read_graph

    graph = with_parameters(read_graph(graph_file), parameters)
    events: list[str] = []
    with GraphSession(graph, log_dir, events.append, env) as session:
        try:
            session.wait_until_up(UP_TIMEOUT_S)
        except Exception as error:
            raise RuntimeError(
                f"the graph did not come up: {error}\n{node_logs(log_dir)}"
            ) from None
        yield session
        session.stop("the test is done")


def node_logs(log_dir: Path, tail: int = 2500) -> str:
    """The end of every node's log, for a failure's message."""
    parts = []
    for path in sorted(log_dir.glob("*.log")):
        parts.append(f"--- {path.name}\n{path.read_text(errors='replace')[-tail:]}")
    return "\n".join(parts)


class GraphProbe(ControlProbe):
    """The controller's action clients and subscriptions (ControlProbe), and the
    planner's /planner/plan."""

    def __init__(self, context: Any) -> None:
        from rclpy.action import ActionClient

        from tmkit_interfaces.action import Plan
        from tmkit_interfaces.msg import SimulationStatus

        super().__init__(context)
        self.planner = ActionClient(self.node, Plan, "/planner/plan")
        self.plan_feedback: list[Any] = []
        self.sim_status = self.subscribe(SimulationStatus, "/sim/status")

    def sim_steps(self, timeout: float = 20.0) -> int:
        """The simulation's own count of steps since its start, once it has stopped
        (two status reports after this call that give the same count)."""
        seen = len(self.sim_status)

        def settled() -> bool:
            fresh = self.sim_status[seen:]
            return len(fresh) >= 2 and fresh[-1].steps == fresh[-2].steps

        self.spin_until(settled, timeout, "the simulation to stop stepping")
        return int(self.sim_status[-1].steps)

    def plan(self, timeout: float = 300.0, **fields: Any) -> Any:
        """The planner's result for a goal with ``fields``."""
        from tmkit_interfaces.action import Plan

        goal = Plan.Goal()
        for name, value in fields.items():
            setattr(goal, name, value)
        handle = self.send(self.planner, goal, feedback=self.plan_feedback)
        if not handle.accepted:
            raise RuntimeError("the planner rejected the goal")
        return self.result(handle, timeout).result


# ---------------------------------------------------------------------------- a run
@dataclass(frozen=True)
class ExecutionRun:
    """What one plan-and-execute run gave: the plan's result, the execution's result
    (None when planning failed) and feedback, the wall time the execution took, the
    simulated steps it took, and every step the simulation took in the run (its own
    count)."""

    plan: Any
    execution: Any
    feedback: list[Any]
    wall_s: float
    sim_steps: int
    total_steps: int


def plan_and_execute(
    probe: GraphProbe,
    context: Any,
    timeout: float = 900.0,
    **plan_fields: Any,
) -> ExecutionRun:
    """Plan through /planner/plan, then execute through /control/execute with the
    lockstep simulation stepped from a thread of this process (paused while planning:
    the robot holds, and planning gets the machine)."""
    from tmkit_interfaces.action import Execute

    stepper = Stepper(context)
    try:
        # a first stretch of simulated time: the controller hears the robot and holds
        probe.spin_until(lambda: stepper.steps >= 200, 120.0, "the first simulated steps")
        stepper.pause()
        planned = probe.plan(**plan_fields)
        if planned.error_code != 0:
            return ExecutionRun(planned, None, [], 0.0, 0, probe.sim_steps())
        stepper.pause(False)
        feedback: list[Any] = []
        steps_before, started = stepper.steps, time.monotonic()
        handle = probe.send(probe.execute, Execute.Goal(plan=planned.plan), feedback=feedback)
        if not handle.accepted:
            raise RuntimeError("the controller rejected the plan")
        result = probe.result(handle, timeout).result
        wall = time.monotonic() - started
        steps = stepper.steps - steps_before
        # the objects come to rest where they were put; their poses reach the probe
        probe.spin_until(lambda: stepper.steps >= steps_before + steps + 1000, 120.0, "settling")
        if stepper.failure:
            raise RuntimeError(f"a /sim/step call failed: {stepper.failure}")
    finally:
        stepper.close()
    return ExecutionRun(planned, result, feedback, wall, steps, probe.sim_steps())


# ---------------------------------------------------------------------------- checks
def plan_final_positions(plan_text: str, scene_files: Sequence[Path]) -> dict[str, np.ndarray]:
    """Where the plan leaves each movable object (world position, m): its start
    configuration and motions' ends applied to the start scene, its reparents replayed
    keeping absolute poses, as the scene layer does."""
    from tmkit.plan import parse_plan
    from tmkit.plan.model import MotionSegment, Reparent
    from tmkit.render.plan_replay import movable_objects
    from tmkit.scene.compose import load_scene

    plan = parse_plan(plan_text)
    graph = load_scene(list(scene_files), load_meshes=False)
    config = graph.variables.default()
    if plan.start is not None:
        config = config.with_values(plan.start.as_dict())
    for step in plan.steps:
        for segment in step.segments:
            if isinstance(segment, Reparent):
                graph = graph.reparent(segment.frame, segment.new_parent, config)
            elif isinstance(segment, MotionSegment):
                columns = graph.variables.indices(segment.variables)
                config = config.with_vector_at(columns, segment.end)
    return {
        name: np.array(graph.T_world(name, config)[:3, 3])
        for name in movable_objects(graph, "moveable")
    }


def pose_of(transform: Any) -> np.ndarray:
    """``x y z qx qy qz qw`` of a geometry_msgs/TransformStamped."""
    t, r = transform.transform.translation, transform.transform.rotation
    return np.array([t.x, t.y, t.z, r.x, r.y, r.z, r.w])


def latest_poses(messages: Sequence[Any]) -> dict[str, np.ndarray]:
    """The last pose of each object in a list of /sim/object_poses messages."""
    poses: dict[str, np.ndarray] = {}
    for message in messages:
        for transform in message.transforms:
            poses[transform.child_frame_id] = pose_of(transform)
    return poses


def tilt(quaternion: np.ndarray) -> float:
    """Angle between an object's z axis and the world's z axis, rad (0: upright; a cube
    on any face: 0, π/2 or π)."""
    q = np.asarray(quaternion, dtype=np.float64) / np.linalg.norm(quaternion)
    z_of_z = 1.0 - 2.0 * (q[0] * q[0] + q[1] * q[1])  # z component of the rotated z axis
    return float(np.arccos(np.clip(z_of_z, -1.0, 1.0)))


@dataclass(frozen=True)
class PoseSample:
    time_s: float  # recorder log time, s from the recording's start
    stamp_s: float  # simulated time of the pose, s
    position: np.ndarray  # world, m


def object_tracks(recording: Path) -> tuple[dict[str, list[PoseSample]], list[tuple[float, Any]]]:
    """From a recording: every object's true position over time (/sim/object_poses),
    and the scene's reparent events with their log times (s from the recording's start)."""
    from rclpy.serialization import deserialize_message
    from tf2_msgs.msg import TFMessage

    from tmkit.bag import iter_messages, open_recording
    from tmkit_interfaces.msg import ReparentEvent

    opened = open_recording(recording)
    tracks: dict[str, list[PoseSample]] = {}
    events: list[tuple[float, Any]] = []
    wanted = ("/sim/object_poses", "/scene/reparent")
    for message in iter_messages(opened, lambda c: c.topic in wanted):
        t = (message.log_time_ns - opened.start_ns) / 1e9
        if message.channel.topic == "/scene/reparent":
            events.append((t, deserialize_message(message.data, ReparentEvent)))
            continue
        for transform in deserialize_message(message.data, TFMessage).transforms:
            stamp = transform.header.stamp.sec + transform.header.stamp.nanosec * 1e-9
            sample = PoseSample(t, stamp, pose_of(transform)[:3])
            tracks.setdefault(transform.child_frame_id, []).append(sample)
    return tracks, events


def idle_displacements(
    tracks: Mapping[str, Sequence[PoseSample]],
    events: Sequence[tuple[float, Any]],
    hands: Sequence[str],
    settle_s: float = 0.5,
) -> dict[str, float]:
    """How far each object moved while it waited, m: its largest distance from where it
    last came to rest (``settle_s`` of simulated time after the start or after its
    release), seen at every grasp and release of another object and at the end of the
    run. An object knocked, dropped or dragged along shows here; the contact of its
    own grasp (the fingers closing on it) does not."""
    names = list(tracks)
    held: set[str] = set()
    settling_from = {name: tracks[name][0].stamp_s for name in names}
    rest: dict[str, np.ndarray | None] = dict.fromkeys(names)
    worst = dict.fromkeys(names, 0.0)

    def before(name: str, t: float) -> list[PoseSample]:
        return [s for s in tracks[name] if s.time_s <= t]

    for t, event in [*events, (np.inf, None)]:
        for name in names:
            if name in held or (event is not None and event.frame == name):
                continue
            seen = before(name, t)
            if rest[name] is None:
                settled = [s for s in seen if s.stamp_s >= settling_from[name] + settle_s]
                if not settled:
                    continue  # not at rest yet: nothing to compare with
                rest[name] = settled[0].position
            worst[name] = max(worst[name], float(np.linalg.norm(seen[-1].position - rest[name])))
        if event is None or event.frame not in tracks:
            continue
        if event.new_parent in hands:
            held.add(event.frame)
        else:
            held.discard(event.frame)
            now = before(event.frame, t)
            settling_from[event.frame] = now[-1].stamp_s if now else -np.inf
            rest[event.frame] = None
    return worst
