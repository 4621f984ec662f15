"""The whole graph under ``tmkit launch`` for fault, load and security tests.

:func:`graph_file` writes a copy of config/graphs/default.yaml with absolute parameter
file paths, a restart policy for every node and per-test outputs (the recording, the
scene state). :class:`LaunchedGraph` runs the launcher as a process in the checkout
(where the parameter files' relative paths point) and reads its reports: which node
started with which pid, died, restarted, is up. :class:`GraphClient` is a node of the
test process with the graph's action clients and services, and measures processes
(RSS, PSS, threads, file descriptors) from /proc.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import yaml

from support.ros import REPO_ROOT, wait_until

DEFAULT_GRAPH = REPO_ROOT / "config" / "graphs" / "default.yaml"
RESTART = {"policy": "on-failure", "max_restarts": 5, "backoff": 0.2, "backoff_max": 1.0}


def graph_file(
    directory: Path,
    parameters: Mapping[str, Mapping[str, Any]] | None = None,
    *,
    nodes: tuple[str, ...] | None = None,
    required: Mapping[str, bool] | None = None,
) -> Path:
    """The default graph (only ``nodes`` when given) as ``directory/graph.yaml``: every
    node restarted on failure, the recording in ``directory/recording.mcap``, the scene
    state in ``directory/scene_state.json``, plus ``parameters`` per node."""
    graph = yaml.safe_load(DEFAULT_GRAPH.read_text())
    base = DEFAULT_GRAPH.parent
    kept = []
    for node in graph["nodes"]:
        name = node["name"]
        if nodes is not None and name not in nodes:
            continue
        node["param_files"] = [str((base / p).resolve()) for p in node.get("param_files", [])]
        node["restart"] = dict(RESTART)
        node.pop("after", None)
        params = dict(node.get("parameters", {}))
        if name == "recorder":
            params.update(output=str(directory / "recording.mcap"), chunk_seconds=0.5)
        if name == "scene":
            params.update(state_file=str(directory / "scene_state.json"))
        params.update((parameters or {}).get(name, {}))
        node["parameters"] = params
        if required is not None and name in required:
            node["required"] = required[name]
        kept.append(node)
    graph["nodes"] = kept
    path = directory / "graph.yaml"
    path.write_text(yaml.safe_dump(graph, sort_keys=False))
    return path


class LaunchedGraph:
    """``tmkit launch FILE`` as a process in the checkout; stdout/stderr in files."""

    def __init__(self, graph: Path, env: Mapping[str, str], directory: Path) -> None:
        self.directory = directory
        self.err_path = directory / "launch.err"
        self._out: IO[bytes] = (directory / "launch.out").open("wb")
        self._err: IO[bytes] = self.err_path.open("wb")
        logs = str(directory / "logs")
        self.popen = subprocess.Popen(
            [sys.executable, "-m", "tmkit.cli.main", "launch", str(graph), "--log-dir", logs],
            env=dict(env),
            stdout=self._out,
            stderr=self._err,
            stdin=subprocess.DEVNULL,
            cwd=REPO_ROOT,
        )

    def err(self) -> str:
        return self.err_path.read_text(errors="replace")

    def log(self, node: str) -> str:
        path = self.directory / "logs" / f"{node}.log"
        return path.read_text(errors="replace") if path.exists() else ""

    def count(self, pattern: str) -> int:
        return len(re.findall(pattern, self.err()))

    def wait_err(self, pattern: str, timeout: float, count: int = 1) -> None:
        def found() -> bool:
            if self.popen.poll() is not None and self.count(pattern) < count:
                raise AssertionError(f"the launcher exited; its reports:\n{self.err()[-4000:]}")
            return self.count(pattern) >= count

        wait_until(found, timeout, f"{pattern!r} x{count} in the launcher's reports")

    def pid(self, node: str) -> int:
        """The pid of the node's latest process."""
        pids = re.findall(rf"\[launch\] {node}: started \(pid (\d+)", self.err())
        if not pids:
            raise AssertionError(f"{node} was never started:\n{self.err()[-3000:]}")
        return int(pids[-1])

    def wait_up(self, nodes: tuple[str, ...], timeout: float) -> None:
        for node in nodes:
            self.wait_err(rf"\[launch\] {node}: up after", timeout)

    def kill(self, node: str) -> tuple[int, float]:
        """SIGKILL the node's process; its pid and the moment (monotonic s)."""
        pid = self.pid(node)
        os.kill(pid, signal.SIGKILL)
        return pid, time.monotonic()

    def wait_restarted(self, node: str, timeout: float, ups_before: int) -> float:
        """Wait until the node is up once more than ``ups_before``; when (monotonic s)."""
        self.wait_err(rf"\[launch\] {node}: up after", timeout, ups_before + 1)
        return time.monotonic()

    def ups(self, node: str) -> int:
        return self.count(rf"\[launch\] {node}: up after")

    def stop(self, timeout: float = 60.0) -> int | None:
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGTERM)
        try:
            return self.popen.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.popen.kill()
            self.popen.wait()
            return None
        finally:
            self._out.close()
            self._err.close()


# ---------------------------------------------------------------------------- /proc
@dataclass(frozen=True)
class ProcessSample:
    """Memory (kB) and counts of one process (and its children) from /proc."""

    rss_kb: int
    pss_kb: int
    threads: int
    fds: int


def sample_process(pid: int) -> ProcessSample:
    """RSS and PSS (smaps_rollup), threads (/proc/PID/task) and open file descriptors
    (/proc/PID/fd) of ``pid`` plus its direct children (the control node's loop runs in
    a child process)."""
    pids = [pid, *children(pid)]
    rss = pss = threads = fds = 0
    for p in pids:
        fields = _rollup(p)
        rss += fields.get("Rss", 0)
        pss += fields.get("Pss", 0)
        threads += len(os.listdir(f"/proc/{p}/task"))
        fds += len(os.listdir(f"/proc/{p}/fd"))
    return ProcessSample(rss, pss, threads, fds)


def children(pid: int) -> list[int]:
    found: list[int] = []
    for task in os.listdir(f"/proc/{pid}/task"):
        path = Path(f"/proc/{pid}/task/{task}/children")
        if path.exists():
            found += [int(c) for c in path.read_text().split()]
    return found


def _rollup(pid: int) -> dict[str, int]:
    values: dict[str, int] = {}
    for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines()[1:]:
        key, _, rest = line.partition(":")
        parts = rest.split()
        if parts and parts[0].isdigit():
            values[key.strip()] = int(parts[0])
    return values


# ---------------------------------------------------------------------------- client
class GraphClient:
    """A node of the test process: the planner's and controller's actions, the scene
    node's services, subscriptions; every wait spins its executor."""

    def __init__(self, context: Any, name: str = "graph_client") -> None:
        import rclpy
        from control_msgs.action import FollowJointTrajectory
        from rclpy.action import ActionClient
        from rclpy.executors import SingleThreadedExecutor

        from tmkit_interfaces.action import Execute, Plan
        from tmkit_interfaces.srv import ApplyReparent, ChangeContacts, GetScene, ResetScene

        self.node = rclpy.create_node(name, context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.plan = ActionClient(self.node, Plan, "/planner/plan")
        self.execute = ActionClient(self.node, Execute, "/control/execute")
        self.follow = ActionClient(
            self.node, FollowJointTrajectory, "/control/follow_joint_trajectory"
        )
        self.get_scene = self.node.create_client(GetScene, "/scene/get_scene")
        self.apply_reparent = self.node.create_client(ApplyReparent, "/scene/apply_reparent")
        self.change_contacts = self.node.create_client(ChangeContacts, "/scene/change_contacts")
        self.reset = self.node.create_client(ResetScene, "/scene/reset")
        self.received: dict[str, list[Any]] = {}

    def subscribe(self, msg_type: type, topic: str, depth: int = 1000) -> list[Any]:
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        received: list[Any] = []
        self.received[topic] = received
        qos = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)
        self.node.create_subscription(msg_type, topic, received.append, qos)
        return received

    def spin_until(self, predicate: Callable[[], Any], timeout: float, what: str) -> Any:
        deadline = time.monotonic() + timeout
        while True:
            self.executor.spin_once(timeout_sec=0.02)
            value = predicate()
            if value:
                return value
            if time.monotonic() > deadline:
                raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {what}")

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def call(
        self, client: Any, request: Any, timeout: float = 10.0, resend: float | None = None
    ) -> Any:
        """The answer of ``client`` to ``request`` within ``timeout`` s. ``resend`` (s):
        send an idempotent request again when that long passes unanswered. A server
        that was just restarted needs it: the killed server's endpoints stay matched
        until their DDS lease runs out, so the client counts the service as ready and
        the first request may go only to the dead server (the new server's request
        reader, volatile, never sees it)."""
        self.spin_until(client.service_is_ready, timeout, f"service {client.srv_name}")
        deadline = time.monotonic() + timeout
        while True:
            future = client.call_async(request)
            end = deadline if resend is None else min(deadline, time.monotonic() + resend)
            while not future.done() and time.monotonic() < end:
                self.executor.spin_once(timeout_sec=0.02)
            if future.done():
                return future.result()
            client.remove_pending_request(future)
            if time.monotonic() >= deadline:
                raise TimeoutError(
                    f"timed out after {timeout:.0f} s waiting for the answer of {client.srv_name}"
                )

    def watched(self, client: Any, goal: Any, name: str, **options: Any) -> Any:
        """A :class:`tmkit.cli.goal_watch.WatchedGoal` of ``goal`` on ``client``."""
        from tmkit.cli.goal_watch import WatchedGoal

        self.spin_until(client.server_is_ready, 60.0, f"the action server {name}")
        return WatchedGoal(self.executor, client, goal, name=name, **options)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
