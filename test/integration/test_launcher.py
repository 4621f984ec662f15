"""``tmkit launch`` end to end: real rclpy nodes over real DDS on the test's own domain,
started from a temporary ament prefix, checked from the outside (their output, their
services answering a client of the test, their pids)."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import IO

import pytest
from support.ament import DEMO_NODE, make_prefix, process_alive, with_prefix
from support.ros import REPO_ROOT, wait_until

pytestmark = pytest.mark.integration


class Launcher:
    """``tmkit launch`` as a process, its stdout and stderr going to files."""

    def __init__(self, args: list[str], env: dict[str, str], tmp_path: Path) -> None:
        self.out_path, self.err_path = tmp_path / "launch.out", tmp_path / "launch.err"
        self._out: IO[bytes] = self.out_path.open("wb")
        self._err: IO[bytes] = self.err_path.open("wb")
        self.popen = subprocess.Popen(
            [sys.executable, "-m", "tmkit.cli.main", "launch", *args],
            env=env,
            stdout=self._out,
            stderr=self._err,
            stdin=subprocess.DEVNULL,
            cwd=tmp_path,
        )

    def out(self) -> str:
        return self.out_path.read_text(errors="replace")

    def err(self) -> str:
        return self.err_path.read_text(errors="replace")

    def wait_err(self, pattern: str, timeout: float = 30.0, count: int = 1) -> list[str]:
        def found() -> list[str]:
            if self.popen.poll() is not None and len(re.findall(pattern, self.err())) < count:
                raise AssertionError(f"launcher exited; stderr:\n{self.err()}")
            hits = re.findall(pattern, self.err())
            return hits if len(hits) >= count else []

        return wait_until(found, timeout, f"{pattern!r} x{count} in the launcher's stderr")

    def stop(self, sig: int | None = signal.SIGTERM, timeout: float = 30.0) -> int:
        """Send ``sig`` (None: none, wait for it to end) and wait; its exit status."""
        if sig is not None and self.popen.poll() is None:
            self.popen.send_signal(sig)
        try:
            return self.popen.wait(timeout=timeout)
        finally:
            if self.popen.poll() is None:
                self.popen.kill()
                self.popen.wait()
            self._out.close()
            self._err.close()


@pytest.fixture
def prefix(tmp_path: Path) -> Path:
    return make_prefix(tmp_path / "prefix", {"demo_pkg": {"demo_node": DEMO_NODE}})


@pytest.fixture
def launchers() -> Iterator[list[Launcher]]:
    started: list[Launcher] = []
    yield started
    for launcher in started:
        launcher.stop(signal.SIGKILL, timeout=10)


def pids_in(path: Path) -> list[int]:
    return [int(p) for p in path.read_text().split()] if path.exists() else []


def start(
    tmp_path: Path,
    graph: str,
    env: dict[str, str],
    prefix: Path,
    launchers: list[Launcher],
    extra: list[str] | None = None,
) -> Launcher:
    path = tmp_path / "graph.yaml"
    path.write_text(graph)
    launcher = Launcher([str(path), *(extra or [])], with_prefix(env, prefix), tmp_path)
    launchers.append(launcher)
    return launcher


def call_trigger(context: object, name: str, timeout: float = 10.0) -> bool:
    """Call the std_srvs/Trigger service ``name`` from a node of the test."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_srvs.srv import Trigger

    node = rclpy.create_node("test_client", context=context)
    try:
        client = node.create_client(Trigger, name)
        if not client.wait_for_service(timeout_sec=timeout):
            return False
        future = client.call_async(Trigger.Request())
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        executor.spin_until_future_complete(future, timeout_sec=timeout)
        return future.done() and future.result() is not None
    finally:
        node.destroy_node()


def test_graph_starts_in_order_when_endpoints_answer_and_stops_on_sigterm(
    tmp_path: Path,
    node_env: dict[str, str],
    prefix: Path,
    launchers: list[Launcher],
    rclpy_context: object,
) -> None:
    pid_file = tmp_path / "pids"
    graph = f"""\
nodes:
  - name: scene
    package: demo_pkg
    executable: demo_node
    namespace: robot
    arguments: [--service, ~/get, --topic, chatter, --offer-delay, "1.5",
                --pid-file, {pid_file}, --print-params]
    parameters: {{rate: 20, label: "true"}}
    ready: {{services: [~/get], topics: [chatter], timeout: 30}}
  - name: planner
    package: demo_pkg
    executable: demo_node
    arguments: [--action, /plan, --pid-file, {pid_file}]
    ready: {{actions: [/plan]}}
"""
    launcher = start(
        tmp_path, graph, node_env, prefix, launchers, ["--log-dir", str(tmp_path / "logs")]
    )
    launcher.wait_err(r"planner: up after")
    err = launcher.err()
    scene_up = err.index("scene: up after")
    assert err.index("planner: started") > scene_up  # started only once scene was up
    waited = float(re.search(r"scene: up after ([0-9.]+) s", err).group(1))  # type: ignore[union-attr]
    assert waited >= 1.5  # the service and topic came 1.5 s after the node
    assert call_trigger(rclpy_context, "/robot/scene/get")
    out = launcher.out()
    assert "[scene] hello from /robot/scene pid" in out
    assert "[scene] param label = 'true'" in out and "[scene] param rate = 20" in out
    assert "[planner] hello from /planner pid" in out
    assert "[scene] a line on stderr" in err
    pids = pids_in(pid_file)
    assert len(pids) == 2 and all(process_alive(p) for p in pids)

    began = time.monotonic()
    assert launcher.stop(signal.SIGTERM) == 0
    assert time.monotonic() - began < 10
    assert not any(process_alive(p) for p in pids)
    err = launcher.err()
    assert "SIGTERM received: stopping" in err
    assert "scene: stopped (exit code 0)" in err and "planner: stopped (exit code 0)" in err
    assert "[scene] demo node stopped cleanly" in launcher.out()
    log = (tmp_path / "logs" / "scene.log").read_text()
    assert "hello from /robot/scene" in log and "[launch] up after" in log


def test_a_sigkilled_node_is_reported_restarted_and_up_again_before_its_lease_ends(
    tmp_path: Path,
    node_env: dict[str, str],
    prefix: Path,
    launchers: list[Launcher],
    rclpy_context: object,
) -> None:
    pid_file = tmp_path / "pids"
    graph = f"""\
nodes:
  - name: scene
    package: demo_pkg
    executable: demo_node
    arguments: [--service, /get_scene, --pid-file, {pid_file}]
    ready: {{services: [/get_scene], timeout: 30}}
    restart: {{policy: on-failure, max_restarts: 1, backoff: 0.2}}
  - name: other
    package: demo_pkg
    executable: demo_node
    arguments: [--pid-file, {pid_file}]
"""
    launcher = start(tmp_path, graph, node_env, prefix, launchers)
    launcher.wait_err(r"other: up after")
    first = pids_in(pid_file)[0]
    os.kill(first, signal.SIGKILL)
    launcher.wait_err(r"scene: died \(killed by SIGKILL\)")
    launcher.wait_err(r"scene: restarting in 0.2 s \(restart 1 of 1, policy 'on-failure'\)")
    launcher.wait_err(r"scene: started \(pid \d+, restart 1 of 1\)")
    # Fast DDS keeps the dead process on the graph for 20 s: being up again sooner shows
    # the check waited for the new process, not the stale entry.
    killed_at = time.monotonic()
    launcher.wait_err(r"scene: up after", count=2, timeout=15)
    assert time.monotonic() - killed_at < 15
    second = pids_in(pid_file)[-1]
    assert second != first and process_alive(second)
    assert call_trigger(rclpy_context, "/get_scene")

    os.kill(second, signal.SIGKILL)
    assert launcher.stop(None, timeout=30) == 1  # it ends by itself
    err = launcher.err()
    assert (
        "required node 'scene' failed (killed by SIGKILL); not restarted: its 1 restart is spent"
        in err
    )
    assert "other: stopped (exit code 0)" in err
    assert not any(process_alive(p) for p in pids_in(pid_file))


def test_killing_the_launcher_with_sigkill_leaves_no_node_behind(
    tmp_path: Path, node_env: dict[str, str], prefix: Path, launchers: list[Launcher]
) -> None:
    pid_file = tmp_path / "pids"
    nodes = "".join(
        f"  - {{name: n{i}, package: demo_pkg, executable: demo_node, "
        f"arguments: [--pid-file, '{pid_file}']}}\n"
        for i in range(3)
    )
    launcher = start(tmp_path, "nodes:\n" + nodes, node_env, prefix, launchers)
    launcher.wait_err(r"n2: up after")
    pids = pids_in(pid_file)
    assert len(pids) == 3
    launcher.stop(signal.SIGKILL)
    wait_until(lambda: not any(process_alive(p) for p in pids), 10, "the nodes to be gone")


def test_a_node_not_up_in_time_names_what_is_missing(
    tmp_path: Path, node_env: dict[str, str], prefix: Path, launchers: list[Launcher]
) -> None:
    pid_file = tmp_path / "pids"
    graph = f"""\
nodes:
  - name: lazy
    package: demo_pkg
    executable: demo_node
    arguments: [--service, /offered, --pid-file, {pid_file}]
    ready: {{services: [/offered, /never], actions: [/nor_this], timeout: 10}}
  - name: never_started
    package: demo_pkg
    executable: demo_node
"""
    launcher = start(tmp_path, graph, node_env, prefix, launchers)
    assert launcher.stop(None, timeout=40) == 1
    err = launcher.err()
    # 10 s: Fast DDS sometimes takes ~2.5 s to match endpoints (a missed first
    # announcement waits for the next one), so what is offered must have time to show.
    assert "lazy: not up within 10 s: still missing service /never, action /nor_this" in err
    assert "required node 'lazy' failed" in err
    assert "never_started: started" not in err
    assert not any(process_alive(p) for p in pids_in(pid_file))


@pytest.mark.parametrize(
    ("graph", "expected"),
    [
        (None, r"graph\.yaml: no such file"),
        (
            "nodes:\n  - {name: a, package: demo_pkg, executable: demo_nod}\n",
            r"graph\.yaml:2:\d+: package 'demo_pkg' has no executable 'demo_nod'.*\n"
            r"(.*\n)*expected one of: demo_node",
        ),
        (
            "nodes:\n  - {name: a, package: no_such_pkg, executable: x}\n",
            r"graph\.yaml:2:\d+: unknown package 'no_such_pkg'",
        ),
        (
            "nodes:\n  - {name: a, package: demo_pkg, executable: demo_node,"
            " param_files: [gone.yaml]}\n",
            r"graph\.yaml:2:\d+: parameter file not found: .*gone\.yaml",
        ),
        (
            "nodes:\n  - {name: a, package: demo_pkg, executable: demo_node, colour: red}\n",
            r"graph\.yaml:2:\d+: unknown key 'colour' in a node\n(.*\n)*expected one of: after,",
        ),
        ("nodes:\n  - {name: a, package: demo_pkg\n", r"graph\.yaml:3:1: malformed YAML"),
    ],
)
def test_bad_input_gets_one_clear_message_and_exit_status_1(
    tmp_path: Path, node_env: dict[str, str], prefix: Path, graph: str | None, expected: str
) -> None:
    path = tmp_path / "graph.yaml"
    if graph is not None:
        path.write_text(graph)
    result = subprocess.run(  # noqa: PLW1510 (the status is checked below)
        [sys.executable, "-m", "tmkit.cli.main", "launch", str(path)],
        env=with_prefix(node_env, prefix),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 1
    assert result.stderr.startswith("tmkit launch: error: ")
    assert re.search(expected, result.stderr), result.stderr
    assert "Traceback" not in result.stderr and result.stdout == ""


def test_an_unwritable_log_directory_is_refused_before_anything_starts(
    tmp_path: Path, node_env: dict[str, str], prefix: Path
) -> None:
    (tmp_path / "graph.yaml").write_text(
        "nodes:\n  - {name: a, package: demo_pkg, executable: demo_node}\n"
    )
    (tmp_path / "a_file").write_text("")
    result = subprocess.run(  # noqa: PLW1510 (the status is checked below)
        [sys.executable, "-m", "tmkit.cli.main", "launch", "graph.yaml", "--log-dir", "a_file/x"],
        env=with_prefix(node_env, prefix),
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
    )
    assert result.returncode == 1
    assert result.stderr.startswith("tmkit launch: error: cannot create the log directory")
    assert "started" not in result.stderr


def test_check_resolves_the_default_graph_without_starting_it(
    tmp_path: Path, node_env: dict[str, str], prefix: Path
) -> None:
    graphs = tmp_path / "config" / "graphs"
    graphs.mkdir(parents=True)
    (graphs / "default.yaml").write_text(
        "nodes:\n  - {name: a, package: demo_pkg, executable: demo_node, namespace: ns}\n"
    )
    env = with_prefix(node_env, prefix)
    env.pop("TMKIT_ROOT", None)
    result = subprocess.run(  # noqa: PLW1510 (the status is checked below)
        [sys.executable, "-m", "tmkit.cli.main", "launch", "--check"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == f"{tmp_path}/config/graphs/default.yaml: 1 nodes, every executable found"
    assert "up when: node /ns/a (within 30 s)" in lines[2]
    assert lines[3].strip() == (
        f"{prefix}/lib/demo_pkg/demo_node --ros-args -r __node:=a -r __ns:=/ns"
    )


def test_a_domain_id_dds_cannot_use_is_refused(
    tmp_path: Path, node_env: dict[str, str], prefix: Path
) -> None:
    (tmp_path / "graph.yaml").write_text(
        "nodes:\n  - {name: a, package: demo_pkg, executable: demo_node}\n"
    )
    env = {**with_prefix(node_env, prefix), "ROS_DOMAIN_ID": "999"}
    result = subprocess.run(  # noqa: PLW1510 (the status is checked below)
        [sys.executable, "-m", "tmkit.cli.main", "launch", "graph.yaml"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
    )
    assert result.returncode == 1
    assert result.stderr == (
        "tmkit launch: error: ROS_DOMAIN_ID='999' cannot be used\n"
        "expected an integer from 0 to 232 (DDS ports run out above it)\n"
    )


def test_the_launcher_runs_the_recorder_which_records_the_graph(
    tmp_path: Path, node_env: dict[str, str], prefix: Path, launchers: list[Launcher]
) -> None:
    """The real tmkit_bag recorder, from the workspace, with its config file, recording a
    demo node's topic; SIGTERM to the launcher closes a complete MCAP file."""
    from mcap.reader import make_reader

    from tmkit.launch import read_graph

    recorder_params = read_graph(REPO_ROOT / "config" / "graphs" / "default.yaml")
    params_file = recorder_params.node("recorder").param_files[0]
    output = tmp_path / "run.mcap"
    graph = f"""\
nodes:
  - name: recorder
    package: tmkit_bag
    executable: recorder
    param_files: [{params_file}]
    parameters: {{output: "{output}"}}
  - name: talker
    package: demo_pkg
    executable: demo_node
    arguments: [--topic, /chatter]
    ready: {{topics: [/chatter]}}
"""
    launcher = start(tmp_path, graph, node_env, prefix, launchers)
    launcher.wait_err(r"talker: up after")
    launcher.wait_err(r"\[recorder\] .*recording /chatter", timeout=15)
    time.sleep(1.0)  # the talker publishes at 10 Hz
    assert launcher.stop(signal.SIGTERM) == 0
    assert "recorder: stopped (exit code 0)" in launcher.err()
    with output.open("rb") as stream:
        reader = make_reader(stream)
        assert reader.get_summary() is not None  # closed with its summary
        chatter = list(reader.iter_messages(topics=["/chatter"]))
    assert len(chatter) >= 5


def test_the_default_graph_resolves_in_the_workspace() -> None:
    result = subprocess.run(  # noqa: PLW1510 (the status is checked below)
        [sys.executable, "-m", "tmkit.cli.main", "launch", "--check"],
        env={**os.environ, "TMKIT_ROOT": str(REPO_ROOT)},
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f"{REPO_ROOT}/config/graphs/default.yaml: ")
    assert "install/tmkit_bag/lib/tmkit_bag/recorder --ros-args -r __node:=recorder" in (
        result.stdout
    )
