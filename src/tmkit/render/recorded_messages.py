"""One pass over a recording, keeping what the pictures need (see
:mod:`tmkit.render.recorded` for what each topic gives).

Joint states are kept as their bytes, one every ``sample_period`` s (the first at or after
each period's start, and the last of the recording), so that only those are decoded;
object poses are decoded at the same rate; the scene graph's first message, every reparent
event, every Execute feedback and every controller state and statistics window are
decoded. Times are log times (ns).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from tmkit.errors import one_of
from tmkit.render.decode import MessageDecoder
from tmkit.render.errors import RenderError
from tmkit.scene.transforms import from_translation_quaternion

FloatArray = npt.NDArray[np.float64]

JOINT_STATES = "/joint_states"
SCENE_GRAPH = "/scene/graph"
OBJECT_POSES = "/sim/object_poses"
REPARENT = "/scene/reparent"
EXECUTE_FEEDBACK = "/control/execute/_action/feedback"
CONTROLLER_STATE = "/control/state"
LOOP_STATISTICS = "/control/statistics"
TOPICS = (
    JOINT_STATES,
    SCENE_GRAPH,
    OBJECT_POSES,
    REPARENT,
    EXECUTE_FEEDBACK,
    CONTROLLER_STATE,
    LOOP_STATISTICS,
)
JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"


@dataclass(frozen=True)
class ReparentRecord:
    """A recorded ``/scene/reparent``: when, which frame, its new parent (empty: the root)
    and its new pose in that parent."""

    time_ns: int
    frame: str
    new_parent: str
    T_parent_frame: FloatArray


@dataclass
class RecordedMessages:
    """What one pass over a recording keeps (see the module docstring), with the topics the
    recording holds and the decoder of its joint states."""

    topics: tuple[str, ...]
    joint_state_decoder: Any
    joint_states: list[tuple[int, bytes]] = field(default_factory=list)
    graph_msg: Any = None
    poses: list[tuple[int, dict[str, FloatArray]]] = field(default_factory=list)
    events: list[ReparentRecord] = field(default_factory=list)
    feedback: list[tuple[int, str]] = field(default_factory=list)
    states: list[tuple[int, Any]] = field(default_factory=list)
    windows: list[tuple[int, Any]] = field(default_factory=list)


def _pose(translation: Any, rotation: Any) -> FloatArray:
    t, r = translation, rotation
    return np.array([t.x, t.y, t.z, r.x, r.y, r.z, r.w], dtype=np.float64)


def collect_messages(path: Path, sample_period: float) -> RecordedMessages:
    """The messages of the recording at ``path`` that the pictures need; a
    :class:`RenderError` when it has no joint states (``BagError`` for a file that is not
    a readable MCAP recording)."""
    from tmkit.bag.reader import iter_messages, open_recording

    recording = open_recording(path)
    counts = recording.message_counts
    present = {c.topic: c for i, c in recording.channels.items() if counts.get(i, 0) > 0}
    topics = tuple(sorted(present))
    channel = present.get(JOINT_STATES)
    if channel is None:
        raise RenderError(
            f"{path}: the recording has no {JOINT_STATES} messages (the robot's "
            "configuration), so there is nothing to draw",
            expected=f"a recording of the running graph; it holds {one_of(topics)}",
        )
    if channel.type_name != JOINT_STATE_TYPE:
        raise RenderError(
            f"{path}: {JOINT_STATES} is recorded as {channel.type_name}",
            expected=JOINT_STATE_TYPE,
        )
    decoder = MessageDecoder(recording)
    found = RecordedMessages(topics, decoder.decoder(channel))
    period_ns = int(sample_period * 1e9)
    next_state = pose_due = -1
    last_state: tuple[int, bytes] | None = None
    for message in iter_messages(recording, lambda c: c.topic in TOPICS):
        topic, t = message.channel.topic, message.log_time_ns
        if topic == JOINT_STATES:
            last_state = (t, message.data)
            if t >= next_state:
                found.joint_states.append(last_state)
                next_state = t + period_ns
        elif topic == OBJECT_POSES:
            if t >= pose_due:
                msg = decoder.decode(message)
                poses = {
                    tf.child_frame_id: _pose(tf.transform.translation, tf.transform.rotation)
                    for tf in msg.transforms
                }
                found.poses.append((t, poses))
                pose_due = t + period_ns
        elif topic == SCENE_GRAPH:
            if found.graph_msg is None:
                found.graph_msg = decoder.decode(message)
        elif topic == REPARENT:
            msg = decoder.decode(message)
            tr, rot = msg.transform.translation, msg.transform.rotation
            T = from_translation_quaternion((tr.x, tr.y, tr.z), (rot.x, rot.y, rot.z, rot.w))
            found.events.append(ReparentRecord(t, msg.frame, msg.new_parent, T))
        elif topic == EXECUTE_FEEDBACK:
            found.feedback.append((t, str(decoder.decode(message).feedback.action)))
        elif topic == CONTROLLER_STATE:
            found.states.append((t, decoder.decode(message)))
        elif topic == LOOP_STATISTICS:
            found.windows.append((t, decoder.decode(message)))
    if last_state is not None and found.joint_states[-1] is not last_state:
        found.joint_states.append(last_state)
    return found
