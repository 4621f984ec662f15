"""The recorder node against real publisher processes over real DDS, on the test's own
domain: it loses nothing at 1 kHz, also when its process is held up, records latched
and late topics (and action topics) with their QoS, closes a complete file on SIGINT
and SIGTERM, leaves a file readable to its last chunk after SIGKILL, never overwrites,
reports (exactly) the messages a shallow publisher dropped before they reached it, and
reports an unwritable output or a full disk with one error and exit status 1.

The publishers keep every message until it is acknowledged (``--depth 0``), but for the
test of reported losses: what a publisher with a shallow history replaces before
delivery no subscriber can receive, so only a keep-all publisher tests the recorder
alone. (With the usual depth 100 at 1 kHz, a recorder held up for a tenth of a second
on a busy machine already misses a few messages; the last test shows they are
reported.)"""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap_ros2._dynamic import generate_dynamic
from support.bag_runs import (
    CONFIG,
    log_of,
    messages_by_topic,
    start_recorder,
    start_source,
    wait_for_counts,
    wait_for_exit,
    wait_for_log,
)
from support.ros import NodeProcess, executable, start_process

from tmkit.bag import Reliability, open_recording

pytestmark = pytest.mark.integration

SOURCE_TOPICS = ("/joint_states", "/tf", "/robot_description")


def _assert_contiguous(messages: list, topic: str) -> None:
    """Publication sequence numbers 1, 2, 3...: no message of the publisher is missing."""
    sequences = [m.sequence for m in messages]
    assert sequences == list(range(1, len(sequences) + 1)), f"{topic}: gaps or reordering"


@pytest.mark.parametrize(
    ("stop_signal", "seconds"),
    [
        (signal.SIGINT, 3.0),
        (signal.SIGTERM, 3.0),
        pytest.param(signal.SIGINT, 60.0, marks=pytest.mark.slow, id="60s"),
    ],
)
def test_every_published_message_is_recorded_and_the_file_closes_complete(
    node_env: dict[str, str],
    processes: list[NodeProcess],
    tmp_path: Path,
    stop_signal: int,
    seconds: float,
) -> None:
    output = tmp_path / "run.mcap"
    recorder = start_recorder(node_env, tmp_path, output, chunk_seconds=0.5)
    processes.append(recorder)
    wait_for_log(recorder, r"recording to ", 30)
    counts_file = tmp_path / "counts.json"
    source = start_source(
        node_env,
        tmp_path,
        counts_file,
        seconds,
        ["--wait-for-subscribers", "--action-topics", "--sensor-topic", "--depth", "0"],
    )
    processes.append(source)
    published = wait_for_counts(counts_file, source, 60 + seconds)
    assert published["/joint_states"] >= 800 * seconds  # 1 kHz (the machine is shared)

    assert recorder.stop(stop_signal, timeout=30) == 0, log_of(recorder)
    assert re.search(r"closed .*run\.mcap: \d+ messages", log_of(recorder))
    recording = open_recording(output)
    assert recording.complete
    assert len(recording.chunks) >= 3  # closed by age (0.5 s) while recording
    topics = messages_by_topic(output)
    best_effort = published.pop("/imu/data")
    for topic, count in published.items():
        assert len(topics.get(topic, [])) == count, f"{topic}: {count} published"
    # A best-effort publisher is recorded with a best-effort subscription (a reliable one
    # would not match it); DDS may drop such messages, here on one host hardly any.
    assert len(topics["/imu/data"]) >= 0.9 * best_effort
    for topic in ("/joint_states", "/tf", "/plan/_action/feedback"):
        _assert_contiguous(topics[topic], topic)

    channels = {c.topic: c for c in recording.channels.values()}
    assert channels["/robot_description"].offered_qos(output)[0].latched
    assert not channels["/joint_states"].offered_qos(output)[0].latched
    assert channels["/imu/data"].offered_qos(output)[0].reliability == Reliability.BEST_EFFORT
    assert channels["/joint_states"].metadata["topic_type_hash"].startswith("RIHS01_")
    # The recorded schemas decode the recorded bytes (as Foxglove's parser would).
    states = channels["/joint_states"]
    decode = generate_dynamic(states.type_name, states.schema_text)[states.type_name]
    first = decode(topics["/joint_states"][0].data)
    assert len(first.name) == 17 and first.name[0] == "head_pan"
    status = channels["/plan/_action/status"]
    assert status.type_name == "action_msgs/msg/GoalStatusArray"
    decoded = generate_dynamic(status.type_name, status.schema_text)[status.type_name]
    assert list(
        decoded(topics["/plan/_action/status"][0].data).status_list[0].goal_info.goal_id.uuid
    ) == list(range(16))
    feedback = channels["/plan/_action/feedback"]
    assert feedback.type_name == "tmkit_interfaces/action/Plan_FeedbackMessage"
    assert feedback.schema_text.startswith(
        "unique_identifier_msgs/UUID goal_id\nPlan_Feedback feedback\n"
    )


def _hold_up(process: NodeProcess, seconds: float) -> None:
    """Stop every thread of ``process`` (its DDS threads too) for ``seconds``."""
    process.popen.send_signal(signal.SIGSTOP)
    try:
        time.sleep(seconds)
    finally:
        process.popen.send_signal(signal.SIGCONT)


def _record_with_hold_up(
    node_env: dict[str, str],
    processes: list[NodeProcess],
    tmp_path: Path,
    depth: int,
    hold_up_s: float,
) -> tuple[dict[str, int], dict[str, list], str]:
    """Record 3 s of 1 kHz /joint_states and /tf from publishers of history ``depth``
    (0: keep all) with the recorder held up for ``hold_up_s`` after 1 s: what was
    published, what the file holds, and the recorder's log."""
    output = tmp_path / "run.mcap"
    recorder = start_recorder(node_env, tmp_path, output)
    processes.append(recorder)
    wait_for_log(recorder, r"recording to ", 30)
    counts_file = tmp_path / "counts.json"
    source = start_source(
        node_env, tmp_path, counts_file, 3.0, ["--wait-for-subscribers", "--depth", str(depth)]
    )
    processes.append(source)
    wait_for_log(source, r"publishing", 30)
    time.sleep(1.0)
    _hold_up(recorder, hold_up_s)
    published = wait_for_counts(counts_file, source, 60)
    assert recorder.stop(signal.SIGINT, timeout=30) == 0, log_of(recorder)
    assert open_recording(output).complete
    return published, messages_by_topic(output), log_of(recorder)


def test_a_recorder_held_up_loses_nothing_of_a_publisher_that_keeps_it(
    node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path
) -> None:
    # Half a second: 500 messages per topic, which the recorder's history (1000) holds
    # when DDS delivers them at once after the hold-up.
    published, topics, log = _record_with_hold_up(node_env, processes, tmp_path, 0, 0.5)
    for topic in ("/joint_states", "/tf"):
        assert len(topics[topic]) == published[topic], f"{topic}: {published[topic]} published"
        _assert_contiguous(topics[topic], topic)
    assert "lost" not in log


def test_what_a_shallow_publisher_drops_is_reported_lost_exactly(
    node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path
) -> None:
    # Held up for 1 s, the recorder acknowledges nothing while 1000 messages per topic
    # are published into a history of 100: DDS replaces most of them undelivered.
    published, topics, log = _record_with_hold_up(node_env, processes, tmp_path, 100, 1.0)
    closing = re.search(r"closed .*: \d+ messages .*; (\d+) lost before reaching it \((.*)\)", log)
    assert closing, log
    lost = {topic: int(n) for topic, n in re.findall(r"(/\S+) (\d+)", closing.group(2))}
    assert set(lost) == {"/joint_states", "/tf"}
    assert int(closing.group(1)) == sum(lost.values())
    for topic in ("/joint_states", "/tf"):
        assert lost[topic] >= 200, f"{topic}: {lost[topic]} lost"  # 660 here
        assert len(topics[topic]) + lost[topic] == published[topic], topic
        sequences = [m.sequence for m in topics[topic]]
        assert sequences == sorted(sequences) and sequences[-1] == published[topic]
        warning = rf"\[WARN\].*{topic}: \d+ messages lost before they reached the recorder"
        assert re.search(warning, log)


def test_after_sigkill_the_file_reads_back_to_its_last_chunk(
    node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path
) -> None:
    output = tmp_path / "run.mcap"
    recorder = start_recorder(node_env, tmp_path, output, chunk_seconds=0.2)
    processes.append(recorder)
    wait_for_log(recorder, r"recording to ", 30)
    source = start_source(
        node_env,
        tmp_path,
        tmp_path / "counts.json",
        20.0,
        ["--wait-for-subscribers", "--depth", "0"],
    )
    processes.append(source)
    wait_for_log(source, r"publishing", 30)
    wait_for_log(recorder, r"recording /tf", 30)
    time.sleep(2.0)
    recorder.popen.send_signal(signal.SIGKILL)
    recorder.popen.wait(10)

    recording = open_recording(output)
    assert recording.truncation is not None
    topics = messages_by_topic(output)
    states = topics["/joint_states"]
    assert len(states) >= 1000  # about 2 s of 1 kHz, less at most the open chunk
    _assert_contiguous(states, "/joint_states")  # a prefix of what was published
    _assert_contiguous(topics["/tf"], "/tf")
    assert len(topics["/robot_description"]) == 1
    info = subprocess.run(
        [sys.executable, "-m", "tmkit.cli.main", "mcap", "info", str(output)],
        capture_output=True,
        text=True,
        env=node_env,
        check=False,
    )
    assert info.returncode == 1
    assert f"recovered:   {recording.message_count} messages" in info.stdout
    assert "truncated" in info.stderr and "Traceback" not in info.stderr


def test_a_restarted_recorder_continues_in_a_new_file(
    node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path
) -> None:
    output = tmp_path / "run.mcap"
    first = start_recorder(node_env, tmp_path, output, name="recorder_a")
    processes.append(first)
    wait_for_log(first, r"recording to ", 30)
    assert first.stop(signal.SIGINT) == 0
    kept = output.read_bytes()
    second = start_recorder(node_env, tmp_path, output, name="recorder_b")
    processes.append(second)
    wait_for_log(second, r"recording to .*run_1\.mcap", 30)
    assert second.stop(signal.SIGTERM) == 0
    assert output.read_bytes() == kept
    assert open_recording(tmp_path / "run_1.mcap").complete


def _errors(log: str) -> list[str]:
    return [line for line in log.splitlines() if line.startswith("[ERROR]")]


def test_an_unwritable_output_is_one_error_and_exit_1(
    node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path
) -> None:
    blocker = tmp_path / "not_a_directory"
    blocker.write_text("")
    recorder = start_recorder(node_env, tmp_path, blocker / "run.mcap")
    processes.append(recorder)
    assert wait_for_exit(recorder, 30) == 1
    log = log_of(recorder)
    (error,) = _errors(log)
    assert (
        f"{blocker / 'run.mcap'}: cannot create the output: {blocker} is not a directory" in error
    )
    assert "Traceback" not in log


def test_bad_parameters_exit_2_naming_the_parameter(
    node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path
) -> None:
    recorder = start_recorder(node_env, tmp_path, tmp_path / "r.mcap", compression="brotli")
    processes.append(recorder)
    assert wait_for_exit(recorder, 30) == 2
    (error,) = _errors(log_of(recorder))
    assert "compression 'brotli'" in error and "zstd" in error


def test_a_full_disk_keeps_what_was_recorded_and_exits_1(
    node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path
) -> None:
    output = tmp_path / "run.mcap"
    env = {**node_env, "ROS_LOG_DIR": str(tmp_path / "ros_log")}
    recorder_exe = executable("tmkit_bag", "recorder")
    # A file-size limit (512 KiB) makes writes past it fail as on a full disk (EFBIG).
    command = (
        f"ulimit -f 512 && exec {recorder_exe} --ros-args -p output:={output} -p chunk_seconds:=0.2"
    )
    recorder = start_process("recorder", ["bash", "-c", command], env, tmp_path)
    processes.append(recorder)
    wait_for_log(recorder, r"recording to ", 30)
    source = start_source(
        node_env,
        tmp_path,
        tmp_path / "counts.json",
        30.0,
        ["--wait-for-subscribers", "--depth", "0"],
    )
    processes.append(source)
    assert wait_for_exit(recorder, 60) == 1
    log = log_of(recorder)
    (error,) = _errors(log)
    assert f"{output}: cannot write: File too large" in error
    assert "readable up to its last complete chunk" in error
    assert "Traceback" not in log
    recording = open_recording(output)
    assert recording.truncation is not None
    states = messages_by_topic(output)["/joint_states"]
    assert len(states) > 100
    _assert_contiguous(states, "/joint_states")


def test_the_shipped_parameter_file_records(
    node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path
) -> None:
    output = tmp_path / "run.mcap"
    recorder = start_recorder(
        node_env, tmp_path, output, name="graph_recorder", params_file=CONFIG / "recorder.yaml"
    )
    processes.append(recorder)
    wait_for_log(recorder, r"recording /rosout", 30)  # include .*, exclude nothing
    assert recorder.stop(signal.SIGINT) == 0
    assert open_recording(output).complete
