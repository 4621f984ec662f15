"""The supervisor with real child processes (plain Python scripts, no DDS): output lines,
start order, readiness timeouts, restarts, escalation on stop, and no process left."""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from support.ament import PLAIN_PROCESS, make_prefix, process_alive, with_prefix

from tmkit.launch import EventKind, LaunchEvent, LaunchOutcome, read_graph, resolve_graph
from tmkit.launch.output import LogFiles, Stream
from tmkit.launch.resolve import ResolvedNode
from tmkit.launch.supervisor import Supervisor


class Collector:
    """A reporter that keeps everything, with the time it arrived."""

    def __init__(self) -> None:
        self.lines: list[tuple[str, Stream, str]] = []
        self.events: list[tuple[float, LaunchEvent]] = []

    def output(self, node: str, stream: Stream, line: str) -> None:
        self.lines.append((node, stream, line))

    def event(self, event: LaunchEvent) -> None:
        self.events.append((time.monotonic(), event))

    def of(self, kind: EventKind, node: str | None = None) -> list[LaunchEvent]:
        return [e for _, e in self.events if e.kind is kind and (node is None or e.node == node)]

    def when(self, kind: EventKind, node: str) -> float:
        return next(t for t, e in self.events if e.kind is kind and e.node == node)


class FileProbe:
    """Readiness by a file the node creates: ``<dir>/<node>.up``."""

    def __init__(self, directory: Path) -> None:
        self.directory = directory
        self.started_nodes: list[str] = []

    def started(self, node: ResolvedNode) -> None:
        self.started_nodes.append(node.name)
        (self.directory / f"{node.name}.up").unlink(missing_ok=True)

    def missing(self, node: ResolvedNode) -> tuple[str, ...]:
        marker = self.directory / f"{node.name}.up"
        return () if marker.exists() else (f"file {marker.name}",)

    def stopped(self, node: ResolvedNode) -> None:
        pass


def node_yaml(name: str, args: list[str], extra: str = "", up_by_file: bool = False) -> str:
    ready = "{node: true, timeout: 5}" if up_by_file else "{node: false}"
    return (
        f"  - name: {name}\n    package: plain_pkg\n    executable: plain\n"
        f"    arguments: {args!r}\n    ready: {ready}\n{extra}"
    )


def launch(
    tmp_path: Path,
    nodes: str,
    shutdown: str = "{sigint_timeout: 2, sigterm_timeout: 2}",
    during: Callable[[Supervisor], None] | None = None,
    logs: bool = False,
    timeout: float = 30.0,
    collector: Collector | None = None,
    raw_executables: dict[str, str] | None = None,
) -> tuple[LaunchOutcome, Collector, Supervisor]:
    prefix = make_prefix(tmp_path / "prefix", {"plain_pkg": {"plain": PLAIN_PROCESS}})
    for name, text in (raw_executables or {}).items():
        path = prefix / "lib" / "plain_pkg" / name
        path.write_text(text)
        path.chmod(0o755)
    path = tmp_path / "graph.yaml"
    path.write_text(f"shutdown: {shutdown}\nnodes:\n{nodes}")
    graph = resolve_graph(read_graph(path), with_prefix(os.environ, prefix))
    collector = collector or Collector()
    log_files = LogFiles(tmp_path / "logs", [n.name for n in graph.nodes]) if logs else None
    supervisor = Supervisor(graph, FileProbe(tmp_path), collector, log_files, cwd=tmp_path)
    watchdog = threading.Timer(timeout, supervisor.request_stop, args=("test timeout",))
    watchdog.start()
    helper = threading.Thread(target=during, args=(supervisor,), daemon=True) if during else None
    if helper:
        helper.start()
    try:
        outcome = supervisor.run()
    finally:
        watchdog.cancel()
        if log_files:
            log_files.close()
    if helper:
        helper.join(timeout=10)
    return outcome, collector, supervisor


def wait_for(predicate: Callable[[], object], timeout: float = 10.0) -> object:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.02)
    raise TimeoutError("condition not met")


def running(names: list[str], collector: Collector) -> None:
    """Wait until each node's script has installed its signal handlers: it writes "to
    stderr" once they are (a signal during the interpreter's start-up kills it with
    "Fatal Python error: init_import_site" instead, as seen on a loaded machine)."""
    wait_for(
        lambda: all((n, Stream.STDERR, "to stderr") in collector.lines for n in names),
        timeout=60.0,
    )


def stop_when_all_up(names: list[str], collector: Collector) -> Callable[[Supervisor], None]:
    def during(supervisor: Supervisor) -> None:
        wait_for(lambda: all(collector.of(EventKind.UP, n) for n in names))
        running(names, collector)
        time.sleep(0.2)
        supervisor.request_stop("test done")

    return during


def test_output_lines_are_prefixed_per_stream_and_logged(tmp_path: Path) -> None:
    collector = Collector()
    nodes = node_yaml("a", ["--lines", "3", "--no-newline"]) + node_yaml("b", ["--lines", "1"])
    outcome, collector, _ = launch(
        tmp_path,
        nodes,
        during=stop_when_all_up(["a", "b"], collector),
        logs=True,
        collector=collector,
    )
    assert (outcome.status, outcome.message) == (0, "stopped (test done)")
    a_out = [
        line for node, stream, line in collector.lines if (node, stream) == ("a", Stream.STDOUT)
    ]
    assert a_out[:3] == [f"line {i} argv --ros-args -r __node:=a" for i in range(3)]
    assert a_out[3:] == ["no newline at the endgot SIGINT"]  # one line, as written
    assert ("b", Stream.STDERR, "to stderr") in collector.lines
    log = (tmp_path / "logs" / "a.log").read_text().splitlines()
    assert log[0].startswith("[launch] started (pid ")
    assert "line 0 argv --ros-args -r __node:=a" in log
    assert log[-1] == "[launch] stopped (exit code 0)"
    assert sorted(str(e.node) for e in collector.of(EventKind.EXITED)) == ["a", "b"]


def test_a_node_starts_only_once_the_ones_before_it_are_up(tmp_path: Path) -> None:
    collector = Collector()
    nodes = (
        node_yaml("first", ["--touch", "first.up", "--touch-after", "0.6"], up_by_file=True)
        + node_yaml("second", ["--touch", "second.up"], up_by_file=True)
        + node_yaml("free", [], "    after: []\n")
    )
    outcome, collector, _ = launch(
        tmp_path,
        nodes,
        during=stop_when_all_up(["first", "second", "free"], collector),
        collector=collector,
    )
    assert outcome.status == 0
    assert collector.when(EventKind.STARTED, "second") >= collector.when(EventKind.UP, "first")
    assert collector.when(EventKind.STARTED, "free") < collector.when(EventKind.UP, "first")
    up_message = collector.of(EventKind.UP, "first")[0].message
    assert up_message.startswith("up after ") and float(up_message.split()[2]) >= 0.5


def test_a_node_not_up_in_time_is_stopped_and_ends_the_graph(tmp_path: Path) -> None:
    nodes = node_yaml("slow", [], up_by_file=True).replace("timeout: 5", "timeout: 0.5")
    nodes += node_yaml("after_slow", [])
    started = time.monotonic()
    outcome, collector, _ = launch(tmp_path, nodes)
    assert time.monotonic() - started < 5
    assert outcome.status == 1 and outcome.node == "slow"
    assert "required node 'slow' failed" in outcome.message
    (not_ready,) = collector.of(EventKind.NOT_READY, "slow")
    assert "not up within 0.5 s: still missing file slow.up" in not_ready.message
    assert "not up in time" in collector.of(EventKind.EXITED, "slow")[0].message
    assert not collector.of(EventKind.STARTED, "after_slow")


def test_a_killed_node_is_reported_restarted_and_given_up_on(tmp_path: Path) -> None:
    collector = Collector()
    restart = "    restart: {policy: on-failure, max_restarts: 2, backoff: 0.1}\n"
    pids: list[int] = []

    def kill_each_start(supervisor: Supervisor) -> None:
        for count in range(1, 4):
            wait_for(lambda c=count: len(collector.of(EventKind.UP, "victim")) >= c)
            pid = supervisor.pids()["victim"]
            pids.append(pid)
            os.kill(pid, signal.SIGKILL)

    outcome, collector, _ = launch(
        tmp_path,
        node_yaml("victim", [], restart) + node_yaml("other", []),
        during=kill_each_start,
        collector=collector,
    )
    died = collector.of(EventKind.EXITED, "victim")
    assert [e.message for e in died[:3]] == ["died (killed by SIGKILL)"] * 3
    assert died[0].status is not None and died[0].status.signal == signal.SIGKILL
    restarting = [e.message for e in collector.of(EventKind.RESTARTING, "victim")]
    assert restarting == [
        "restarting in 0.1 s (restart 1 of 2, policy 'on-failure')",
        "restarting in 0.2 s (restart 2 of 2, policy 'on-failure')",
    ]
    assert "restart 2 of 2" in collector.of(EventKind.STARTED, "victim")[2].message
    assert len(set(pids)) == 3
    assert outcome.status == 1 and outcome.node == "victim"
    assert outcome.message == (
        "required node 'victim' failed (killed by SIGKILL); not restarted: its 2 restarts are spent"
    )
    assert outcome.exit_status is not None and outcome.exit_status.signal == signal.SIGKILL
    assert collector.of(EventKind.EXITED, "other")[0].message == "stopped (exit code 0)"


def test_clean_exits_finish_and_always_restarts_them(tmp_path: Path) -> None:
    optional = "    required: false\n    after: []\n"
    nodes = node_yaml("once", ["--exit-after", "0.1"], optional + "    restart: on-failure\n")
    nodes += node_yaml(
        "thrice",
        ["--exit-after", "0.1"],
        optional + "    restart: {policy: always, max_restarts: 2, backoff: 0}\n",
    )
    outcome, collector, _ = launch(tmp_path, nodes)
    assert len(collector.of(EventKind.STARTED, "once")) == 1
    assert len(collector.of(EventKind.STARTED, "thrice")) == 3
    assert collector.of(EventKind.EXITED, "once")[0].message == "finished (exit code 0)"
    assert (outcome.status, outcome.message) == (0, "every node has finished")
    # A required node that finishes stops the graph, without calling it a failure.
    outcome, collector, _ = launch(
        tmp_path, node_yaml("done", ["--exit-after", "0.1"]) + node_yaml("rest", [])
    )
    assert (outcome.status, outcome.node) == (0, "done")
    assert outcome.message.startswith("required node 'done' finished (exit code 0)")
    assert collector.of(EventKind.EXITED, "rest")[0].message == "stopped (exit code 0)"


def test_a_failed_optional_node_skips_the_nodes_after_it(tmp_path: Path) -> None:
    quick = ["--exit-after", "0.5"]
    nodes = node_yaml(
        "flaky", ["--exit-after", "0", "--exit-code", "3"], "    required: false\n"
    ) + node_yaml("needs_flaky", quick, "    required: false\n")
    outcome, collector, _ = launch(tmp_path, nodes)
    # `flaky` has no checks, so it is up at once; its dependent starts, then it dies.
    assert collector.of(EventKind.EXITED, "flaky")[0].message == "died (exit code 3)"
    assert "not restarted (its restart policy is 'never')" in (
        collector.of(EventKind.GAVE_UP, "flaky")[0].message
    )
    assert collector.of(EventKind.EXITED, "needs_flaky")[0].message == "finished (exit code 0)"
    assert outcome.message == "every node has ended; failed: flaky"
    flaky_up = node_yaml("flaky", ["--exit-code", "3", "--exit-after", "0"], up_by_file=True)
    outcome, collector, _ = launch(
        tmp_path,
        flaky_up.replace("    ready:", "    required: false\n    ready:")
        + node_yaml("needs_flaky", [], "    required: false\n")
        + node_yaml("needs_that", [], "    required: false\n"),
    )
    assert "exited before it was up (exit code 3)" in collector.of(EventKind.EXITED)[0].message
    skipped = collector.of(EventKind.SKIPPED)
    assert [(e.node, e.message) for e in skipped] == [
        ("needs_flaky", "not started: flaky has failed"),
        ("needs_that", "not started: needs_flaky has failed"),
    ]
    assert outcome.status == 1
    assert outcome.message == "every node has ended; failed: flaky, needs_flaky, needs_that"


def test_stopping_escalates_from_sigint_to_sigterm_to_sigkill(tmp_path: Path) -> None:
    collector = Collector()
    stubborn = node_yaml("stubborn", ["--ignore", "SIGINT", "--ignore", "SIGTERM"])
    polite = node_yaml("polite", ["--ignore", "SIGINT"], "    after: []\n")
    began: list[float] = []

    def stop(supervisor: Supervisor) -> None:
        wait_for(lambda: len(collector.of(EventKind.UP)) == 2)
        running(["stubborn", "polite"], collector)
        began.append(time.monotonic())
        supervisor.request_stop("test done")

    outcome, collector, _ = launch(
        tmp_path,
        stubborn + polite,
        shutdown="{sigint_timeout: 0.3, sigterm_timeout: 0.3}",
        during=stop,
        collector=collector,
    )
    took = time.monotonic() - began[0]
    assert outcome.status == 0 and took < 3.0
    assert [e.message for e in collector.of(EventKind.SIGNALLED, "stubborn")] == [
        "still running after SIGINT: sending SIGTERM",
        "still running after SIGTERM: sending SIGKILL",
    ]
    assert collector.of(EventKind.EXITED, "stubborn")[0].message == "stopped (killed by SIGKILL)"
    assert collector.of(EventKind.EXITED, "polite")[0].message == "stopped (exit code 0)"


def test_a_second_stop_request_hurries_to_the_next_signal(tmp_path: Path) -> None:
    collector = Collector()
    began: list[float] = []

    def stop_twice(supervisor: Supervisor) -> None:
        wait_for(lambda: collector.of(EventKind.UP))
        running(["deaf"], collector)
        began.append(time.monotonic())
        supervisor.request_stop("first")
        time.sleep(0.3)
        supervisor.request_stop("second")

    outcome, collector, _ = launch(
        tmp_path,
        node_yaml("deaf", ["--ignore", "SIGINT"]),
        shutdown="{sigint_timeout: 60, sigterm_timeout: 60}",
        during=stop_twice,
        collector=collector,
    )
    assert time.monotonic() - began[0] < 3.0
    assert outcome.message == "stopped (first)"
    assert collector.of(EventKind.SIGNALLED)[0].message.endswith("sending SIGTERM")


def test_helpers_in_a_node_process_group_go_with_it(tmp_path: Path) -> None:
    collector = Collector()
    pid_file = tmp_path / "pids"
    nodes = node_yaml("parent", ["--helper", "--pid-file", str(pid_file)])
    outcome, collector, _ = launch(
        tmp_path, nodes, during=stop_when_all_up(["parent"], collector), collector=collector
    )
    pids = [int(p) for p in pid_file.read_text().split()]
    assert len(pids) == 2 and outcome.status == 0
    wait_for(lambda: not any(process_alive(p) for p in pids), timeout=5)


def test_an_executable_that_cannot_run_is_reported(tmp_path: Path) -> None:
    nodes = node_yaml("broken", []).replace("executable: plain", "executable: broken")
    outcome, collector, _ = launch(
        tmp_path, nodes, raw_executables={"broken": "#!/nonexistent/interpreter\n"}
    )
    (event,) = collector.of(EventKind.FAILED_TO_START, "broken")
    assert event.message.startswith("cannot start: its interpreter does not exist (#!/nonexistent")
    assert outcome.status == 1 and outcome.node == "broken"
    assert "could not be started" in outcome.message


@pytest.mark.parametrize("count", [1, 3])
def test_no_child_or_file_descriptor_outlives_a_run(tmp_path: Path, count: int) -> None:
    fds_before = len(os.listdir("/proc/self/fd"))
    collector = Collector()
    names = [f"n{i}" for i in range(count)]
    nodes = "".join(node_yaml(n, ["--pid-file", str(tmp_path / "pids")]) for n in names)
    launch(tmp_path, nodes, during=stop_when_all_up(names, collector), collector=collector)
    pids = [int(p) for p in (tmp_path / "pids").read_text().split()]
    assert len(pids) == count
    assert not any(process_alive(p) for p in pids)
    assert len(os.listdir("/proc/self/fd")) == fds_before
