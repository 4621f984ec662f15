"""Recordings of a run as the graph records it, for the render tests: real messages
serialized by rclpy, written by the project's own MCAP writer with the installed schemas.

The run is the gantry of :mod:`support.sim_scenes` picking ``block_a`` up and putting it
down: the carriage and lift move along known functions of time (:func:`carriage_at`,
:func:`lift_at`), the grasp and release happen at :data:`GRASP_AT` and :data:`RELEASE_AT`
(s from the start), the Execute feedback names each step's action, and the controller's
state and statistics carry known errors and overruns.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tmkit.bag.definitions import DefinitionSource, prefixes_from_environment
from tmkit.bag.qos import Durability, QosProfile
from tmkit.bag.writer import BagWriter, TopicSpec, WriterOptions
from tmkit.scene import SceneGraph
from tmkit.scene.config import Configuration

NS = 1_000_000_000
START_NS = 1_700_000_000 * NS  # log times are wall-clock times
DURATION = 5.0  # s of joint states
GRASP_AT, RELEASE_AT = 2.0, 3.5
FEEDBACK_SPAN = (1.0, 4.0)  # s: the execution's feedback
PICK, PLACE = "PICK-UP block_a table 1 0", "PUT-DOWN block_a table -3 0"
#: The measured block is this far (m, x) from where the kinematics would put it.
MEASURED_OFFSET = 0.01
STATE_ERROR = 0.002  # rad: the error the controller state reports on "carriage"
OVERRUNS = (0, 3, 1, 0)  # per statistics window


def carriage_at(t: float) -> float:
    return 0.1 + 0.2 * math.sin(0.8 * t)


def lift_at(t: float) -> float:
    return -0.2 - 0.15 * math.cos(0.5 * t)


@dataclass
class RunSpec:
    """Which topics the recording holds (all by default) and how the joints are named."""

    joint_states: bool = True
    scene_graph: bool = True
    object_poses: bool = True
    feedback: bool = True
    controller: bool = True
    joint_names: tuple[str, ...] = ("carriage", "lift")
    extra_topics: list[str] = field(default_factory=list)


def _definitions() -> DefinitionSource:
    return DefinitionSource(prefixes_from_environment(os.environ))


def _stamp(msg: object, t_ns: int) -> None:
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, NS)  # type: ignore[attr-defined]


def write_run(path: Path, graph: SceneGraph, spec: RunSpec | None = None) -> Path:
    """Write the gantry run (see the module docstring) to ``path``; the file's path."""
    from geometry_msgs.msg import TransformStamped
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    from tf2_msgs.msg import TFMessage
    from tmkit_scene.convert import reparent_msg, scene_msg, transform_msg
    from trajectory_msgs.msg import JointTrajectoryPoint

    from tmkit_interfaces.action import Execute
    from tmkit_interfaces.msg import ControllerState, LoopStatistics

    spec = spec or RunSpec()
    definitions = _definitions()
    writer = BagWriter.create(path, WriterOptions(chunk_bytes=64 * 1024, chunk_seconds=60.0))
    channels: dict[str, int] = {}

    def topic(name: str, type_name: str, latched: bool = False) -> int:
        qos = (QosProfile(depth=1, durability=Durability.TRANSIENT_LOCAL),) if latched else ()
        channels[name] = writer.add_topic(TopicSpec(name, definitions.definition(type_name), qos))
        return channels[name]

    messages: list[tuple[int, int, bytes]] = []  # (log time, channel, bytes)

    def add(name: str, t: float, msg: object) -> None:
        messages.append((START_NS + round(t * NS), channels[name], serialize_message(msg)))

    from builtin_interfaces.msg import Time

    if spec.scene_graph:
        topic("/scene/graph", "tmkit_interfaces/msg/SceneGraph", latched=True)
        add("/scene/graph", 0.0, scene_msg(graph, 1, Time(), graph.root))
    for name in spec.extra_topics:
        topic(name, "std_msgs/msg/String")
        add(name, 0.5, String(data="hello"))
    if spec.joint_states:
        topic("/joint_states", "sensor_msgs/msg/JointState")
        for k in range(int(DURATION * 1000) + 1):
            t = k / 1000.0
            msg = JointState(name=list(spec.joint_names))
            msg.position = [carriage_at(t), lift_at(t)]
            _stamp(msg, round(t * NS))
            add("/joint_states", t, msg)
    table = graph.variables
    topic("/scene/reparent", "tmkit_interfaces/msg/ReparentEvent")
    current = graph
    for t, parent in ((GRASP_AT, "grasp"), (RELEASE_AT, "table")):
        config = configuration_at(table, t)
        current = current.reparent("block_a", parent, config)
        add("/scene/reparent", t, reparent_msg(current, "block_a", "", 1, Time(), graph.root))
    if spec.object_poses:
        topic("/sim/object_poses", "tf2_msgs/msg/TFMessage")
        for k in range(int(DURATION * 100) + 1):
            t = k / 100.0
            msg = TFMessage()
            for name, T in measured_poses(graph, t).items():
                stamped = TransformStamped(child_frame_id=name, transform=transform_msg(T))
                stamped.header.frame_id = graph.root
                msg.transforms.append(stamped)
            add("/sim/object_poses", t, msg)
    if spec.feedback:
        topic(
            "/control/execute/_action/feedback", "tmkit_interfaces/action/Execute_FeedbackMessage"
        )
        for k in range(int(FEEDBACK_SPAN[0] * 20), int(FEEDBACK_SPAN[1] * 20) + 1):
            t = k / 20.0
            message = Execute.Impl.FeedbackMessage()
            message.feedback.action = PICK if t <= GRASP_AT + 0.2 else PLACE
            message.feedback.step = 0 if t <= GRASP_AT + 0.2 else 1
            message.feedback.step_count = 2
            add("/control/execute/_action/feedback", t, message)
    if spec.controller:
        topic("/control/state", "tmkit_interfaces/msg/ControllerState")
        topic("/control/statistics", "tmkit_interfaces/msg/LoopStatistics")
        for k in range(int(DURATION * 50) + 1):
            t = k / 50.0
            state = ControllerState(joint_names=["carriage", "lift"], workspace_error=0.001 * t)
            state.error = JointTrajectoryPoint(positions=[STATE_ERROR * math.sin(t), -0.0005])
            state.holding = not FEEDBACK_SPAN[0] <= t <= FEEDBACK_SPAN[1]
            add("/control/state", t, state)
        for i, overruns in enumerate(OVERRUNS):
            t = FEEDBACK_SPAN[0] + 0.5 + i * 0.75
            add(
                "/control/statistics",
                t,
                LoopStatistics(
                    window=1.0,
                    target_period=0.001,
                    rate=999.0 - i,
                    period_mean=0.001,
                    period_p50=0.001,
                    period_p99=0.0011 + 0.0001 * i,
                    period_max=0.002,
                    exec_p99=0.0002,
                    cycles=1000,
                    overruns=overruns,
                    total_cycles=1000 * (i + 1),
                    total_overruns=sum(OVERRUNS[: i + 1]),
                    scheduling="SCHED_OTHER (test)",
                ),
            )
    messages.sort(key=lambda m: (m[0], m[1]))
    for log_ns, channel, data in messages:
        writer.write(channel, log_ns, log_ns, data, now_ns=0)
    writer.close()
    return writer.path


def configuration_at(table: object, t: float) -> Configuration:
    return table.configuration({"carriage": carriage_at(t), "lift": lift_at(t)})  # type: ignore[attr-defined]


def kinematic_poses(graph: SceneGraph, t: float) -> dict[str, np.ndarray]:
    """Where the scene graph has each object at ``t`` (grasped between the events)."""
    table = graph.variables
    current = graph
    for at, parent in ((GRASP_AT, "grasp"), (RELEASE_AT, "table")):
        if t >= at:
            current = current.reparent("block_a", parent, configuration_at(table, at))
    config = configuration_at(table, t)
    return {name: current.T_world(name, config) for name in ("block_a", "block_b")}


def measured_poses(graph: SceneGraph, t: float) -> dict[str, np.ndarray]:
    """What the simulation "measures": the kinematic poses, block_a shifted in x."""
    poses = kinematic_poses(graph, t)
    shifted = np.array(poses["block_a"])
    shifted[0, 3] += MEASURED_OFFSET
    poses["block_a"] = shifted
    return poses


def write_snapshot(path: Path, graph: SceneGraph, seconds: float = 1.0) -> Path:
    """A recording of ``graph`` standing still at its default configuration: its
    /scene/graph and /joint_states (every variable, 100 Hz) for ``seconds``."""
    from builtin_interfaces.msg import Time
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from tmkit_scene.convert import scene_msg

    definitions = _definitions()
    writer = BagWriter.create(path, WriterOptions())
    latched = (QosProfile(depth=1, durability=Durability.TRANSIENT_LOCAL),)
    scene = writer.add_topic(
        TopicSpec(
            "/scene/graph", definitions.definition("tmkit_interfaces/msg/SceneGraph"), latched
        )
    )
    states = writer.add_topic(
        TopicSpec("/joint_states", definitions.definition("sensor_msgs/msg/JointState"))
    )
    writer.write(
        scene, START_NS, START_NS, serialize_message(scene_msg(graph, 1, Time(), graph.root)), 0
    )
    table = graph.variables
    for k in range(int(seconds * 100) + 1):
        t_ns = START_NS + k * NS // 100
        msg = JointState(
            name=list(table.names), position=[float(v) for v in table.default().vector]
        )
        writer.write(states, t_ns, t_ns, serialize_message(msg), 0)
    writer.close()
    return writer.path
