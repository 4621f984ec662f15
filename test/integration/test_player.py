"""The player node: a recording of a real run played back onto DDS and recorded again
gives the same messages (topics, types, counts, bytes, order), with the original
timing (rate, start offset, loop), latched topics latched and /clock following the
recorded time; a truncated file plays what can be recovered; bad input is one error."""

from __future__ import annotations

import signal
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from support.bag_runs import (
    CONFIG,
    NODE_TOPICS,
    log_of,
    messages_by_topic,
    start_player,
    start_recorder,
    start_source,
    wait_for_counts,
    wait_for_exit,
    wait_for_log,
)
from support.ros import NodeProcess, exclusive_domain, ros_env

from tmkit.bag import BagMessage, open_recording

pytestmark = pytest.mark.integration

PLAYED = ("/joint_states", "/tf", "/robot_description")


@dataclass(frozen=True)
class Run:
    path: Path
    published: dict[str, int]
    topics: dict[str, list[BagMessage]]
    start_ns: int


@pytest.fixture(scope="module")
def recorded_run(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Run]:
    """A recording of the source publishing for 2 s (on a domain of its own)."""
    tmp = tmp_path_factory.mktemp("recorded_run")
    with exclusive_domain() as domain:
        env = ros_env(domain)
        recorder = start_recorder(env, tmp, tmp / "run.mcap", chunk_seconds=0.5)
        try:
            wait_for_log(recorder, r"recording to ", 30)
            source = start_source(
                env, tmp, tmp / "counts.json", 2.0, ["--wait-for-subscribers", "--depth", "0"]
            )
            try:
                published = wait_for_counts(tmp / "counts.json", source, 60)
                assert recorder.stop(signal.SIGINT, timeout=30) == 0
            finally:
                source.stop()
        finally:
            recorder.stop()
    recording = open_recording(tmp / "run.mcap")
    topics = messages_by_topic(tmp / "run.mcap")
    for topic in PLAYED:
        assert len(topics[topic]) == published[topic]
    yield Run(tmp / "run.mcap", published, topics, recording.start_ns)


def _span_s(messages: list[BagMessage]) -> float:
    return (messages[-1].log_time_ns - messages[0].log_time_ns) / 1e9


def _inner_span_s(messages: list[BagMessage]) -> float:
    """The span of the middle 80 % of ``messages`` (the first ones of a replay may arrive
    late, all at once, while discovery settles)."""
    k = len(messages) // 10
    return _span_s(messages[k : len(messages) - k])


def _latched_message_arrives(context: object, topic: str, timeout: float) -> str | None:
    """What a subscription created now (transient local) receives on ``topic``."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    node = rclpy.create_node("late_subscriber", context=context)
    received: list[str] = []
    qos = QoSProfile(
        depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE
    )
    node.create_subscription(String, topic, lambda m: received.append(m.data), qos)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    deadline = time.monotonic() + timeout
    while not received and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    executor.remove_node(node)
    node.destroy_node()
    return received[0] if received else None


def test_replay_records_back_the_same_messages_with_their_timing_and_latching(
    recorded_run: Run,
    node_env: dict[str, str],
    processes: list[NodeProcess],
    tmp_path: Path,
    rclpy_context: object,
) -> None:
    again = tmp_path / "again.mcap"
    recorder = start_recorder(
        node_env, tmp_path, again, name="recorder_again", include=[*PLAYED, "/clock"]
    )
    processes.append(recorder)
    wait_for_log(recorder, r"recording to ", 30)
    player = start_player(
        node_env, tmp_path, recorded_run.path, wait_for_subscribers=True, exclude=list(NODE_TOPICS)
    )
    processes.append(player)
    wait_for_log(player, r"playing .*run\.mcap at rate", 60)
    # A subscriber that joins during the replay still gets the latched description.
    description = _latched_message_arrives(rclpy_context, "/robot_description", 10.0)
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import String

    recorded = recorded_run.topics["/robot_description"][0].data
    assert description == deserialize_message(recorded, String).data
    assert wait_for_exit(player, 60) == 0, log_of(player)
    assert recorder.stop(signal.SIGINT, timeout=30) == 0

    replayed = messages_by_topic(again)
    original = recorded_run.topics
    for topic in PLAYED:
        assert [m.data for m in replayed[topic]] == [m.data for m in original[topic]], topic
        assert replayed[topic][0].channel.type_name == original[topic][0].channel.type_name
    channels = {c.topic: c for c in open_recording(again).channels.values()}
    assert channels["/robot_description"].offered_qos(again)[0].latched
    assert not channels["/joint_states"].offered_qos(again)[0].latched
    # Same timing: the stream lasts as long as it did.
    span, span_again = _span_s(original["/joint_states"]), _span_s(replayed["/joint_states"])
    assert abs(span_again - span) < 0.1 * span + 0.2
    # /clock follows the recorded time, forwards.
    from rosgraph_msgs.msg import Clock

    clock = [deserialize_message(m.data, Clock).clock for m in replayed["/clock"]]
    clock_ns = [c.sec * 10**9 + c.nanosec for c in clock]
    assert len(clock_ns) > 50
    assert clock_ns == sorted(clock_ns)
    assert recorded_run.start_ns <= clock_ns[0] < clock_ns[-1]
    last_recorded = max(m.log_time_ns for m in original["/joint_states"])
    assert clock_ns[-1] == pytest.approx(last_recorded, abs=0.1e9)


def test_rate_and_start_offset(
    recorded_run: Run, node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path
) -> None:
    again = tmp_path / "again.mcap"
    recorder = start_recorder(
        node_env, tmp_path, again, include=["/joint_states", "/robot_description"]
    )
    processes.append(recorder)
    wait_for_log(recorder, r"recording to ", 30)
    # 0.8 s into the 2 s of joint states (the recording starts before them).
    states = recorded_run.topics["/joint_states"]
    offset_s = round((states[0].log_time_ns - recorded_run.start_ns) / 1e9 + 0.8, 3)
    player = start_player(
        node_env,
        tmp_path,
        recorded_run.path,
        rate=2.0,
        start_offset=offset_s,
        wait_for_subscribers=True,
        include=["/joint_states", "/robot_description"],
    )
    processes.append(player)
    assert wait_for_exit(player, 60) == 0, log_of(player)
    assert recorder.stop(signal.SIGINT, timeout=30) == 0
    replayed = messages_by_topic(again)
    first = recorded_run.start_ns + int(offset_s * 1e9)
    expected = [m for m in states if m.log_time_ns >= first]
    assert 0 < len(expected) < len(states)
    assert [m.data for m in replayed["/joint_states"]] == [m.data for m in expected]
    assert len(replayed["/joint_states"]) >= 20
    assert abs(_inner_span_s(replayed["/joint_states"]) - _inner_span_s(expected) / 2.0) < 0.1
    # The latched description, recorded before the offset, is there from the start.
    assert len(replayed["/robot_description"]) == 1


def test_loop_plays_again_until_stopped(
    recorded_run: Run, node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path
) -> None:
    again = tmp_path / "again.mcap"
    recorder = start_recorder(node_env, tmp_path, again, include=["/tf"])
    processes.append(recorder)
    wait_for_log(recorder, r"recording to ", 30)
    player = start_player(
        node_env,
        tmp_path,
        recorded_run.path,
        rate=4.0,
        loop=True,
        wait_for_subscribers=True,
        include=["/tf"],
    )
    processes.append(player)
    wait_for_log(player, r"playing .*run\.mcap", 60)
    recording = open_recording(recorded_run.path)
    one_pass_s = (recording.end_ns - recording.start_ns) / 1e9 / 4.0
    time.sleep(3.2 * one_pass_s + 1.0)
    assert player.alive()
    assert player.stop(signal.SIGINT, timeout=15) == 0
    assert recorder.stop(signal.SIGINT, timeout=30) == 0
    tf = [m.data for m in messages_by_topic(again)["/tf"]]
    recorded = [m.data for m in recorded_run.topics["/tf"]]
    assert len(tf) > 2 * len(recorded)
    assert tf[: 2 * len(recorded)] == recorded + recorded


def test_a_truncated_recording_plays_what_can_be_recovered(
    recorded_run: Run, node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path
) -> None:
    data = recorded_run.path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    recording = open_recording(cut)
    assert recording.truncation is not None
    by_id = {c.topic: i for i, c in recording.channels.items()}
    recoverable = sum(recording.message_counts[by_id[t]] for t in PLAYED if t in by_id)
    player = start_player(node_env, tmp_path, cut, rate=4.0, include=list(PLAYED))
    processes.append(player)
    assert wait_for_exit(player, 60) == 0
    log = log_of(player)
    assert "[WARN]" in log and "is truncated" in log and "can be recovered" in log
    assert f"published {recoverable} messages" in log


@pytest.mark.parametrize(
    ("setup", "params", "status", "fragment"),
    [
        (None, {}, 1, "cannot play: {path}: no such file"),
        ("text", {}, 1, "cannot play: {path}: not an MCAP file"),
        ("mcap", {"rate": -1.0}, 2, "bad parameters: parameter rate is -1.0"),
    ],
)
def test_bad_input_is_one_error(
    recorded_run: Run,
    node_env: dict[str, str],
    processes: list[NodeProcess],
    tmp_path: Path,
    setup: str | None,
    params: dict[str, object],
    status: int,
    fragment: str,
) -> None:
    path = tmp_path / "input.mcap"
    if setup == "text":
        path.write_text("not a recording\n")
    elif setup == "mcap":
        path.write_bytes(recorded_run.path.read_bytes())
    player = start_player(node_env, tmp_path, path, **params)
    processes.append(player)
    assert wait_for_exit(player, 30) == status
    log = log_of(player)
    errors = [line for line in log.splitlines() if line.startswith("[ERROR]")]
    assert len(errors) == 1 and fragment.format(path=path) in errors[0], log
    assert "Traceback" not in log


def test_an_offset_past_the_end_plays_nothing_and_exits_even_when_looping(
    recorded_run: Run, node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path
) -> None:
    player = start_player(node_env, tmp_path, recorded_run.path, start_offset=3600.0, loop=True)
    processes.append(player)
    assert wait_for_exit(player, 30) == 0
    assert "nothing to play" in log_of(player)


def test_the_shipped_parameter_file_plays(
    recorded_run: Run, node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path
) -> None:
    player = start_player(
        node_env,
        tmp_path,
        recorded_run.path,
        name="graph_player",
        params_file=CONFIG / "player.yaml",
        rate=8.0,
    )
    processes.append(player)
    assert wait_for_exit(player, 60) == 0
    total = open_recording(recorded_run.path).message_count
    assert f"published {total} messages" in log_of(player)
