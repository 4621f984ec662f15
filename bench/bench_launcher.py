"""Figures of the graph launcher (brief: a few seconds of real nodes on a private domain).

    source scripts/env.sh && python bench/bench_launcher.py

Prints: graph-file read + resolve time; time until N real rclpy nodes (each offering a
service) are all up, in a chain and all at once; stop time; how fast a SIGKILLed node is
reported and up again; output throughput through the launcher; launcher CPU while idle.
"""

from __future__ import annotations

import os
import resource
import signal
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test"))

from support.ament import DEMO_NODE, PLAIN_PROCESS, make_prefix, with_prefix  # noqa: E402 (after the sys.path line)
from support.ros import exclusive_domain, ros_env  # noqa: E402 (after the sys.path line)

from tmkit.cli.launch_cmd import ros_probe  # noqa: E402 (after the sys.path line)
from tmkit.launch import EventKind, LaunchEvent, read_graph, resolve_graph  # noqa: E402 (after the sys.path line)
from tmkit.launch.output import Stream  # noqa: E402 (after the sys.path line)
from tmkit.launch.supervisor import Supervisor  # noqa: E402 (after the sys.path line)


class Timeline:
    def __init__(self) -> None:
        self.events: list[tuple[float, LaunchEvent]] = []
        self.lines = 0

    def output(self, node: str, stream: Stream, line: str) -> None:
        self.lines += 1

    def event(self, event: LaunchEvent) -> None:
        self.events.append((time.monotonic(), event))

    def times(self, kind: EventKind) -> list[float]:
        return [t for t, e in self.events if e.kind is kind]


def demo_graph(path: Path, count: int, chain: bool) -> Path:
    entries = []
    for i in range(count):
        after = "" if chain else "    after: []\n"
        entries.append(
            f"  - name: n{i}\n    package: bench_pkg\n    executable: demo_node\n"
            f"    arguments: [--service, ~/ping]\n    ready: {{services: [~/ping]}}\n{after}"
        )
    path.write_text("nodes:\n" + "".join(entries))
    return path


def run_graph(graph_path: Path, env: dict[str, str], until: object, timeline: Timeline) -> float:
    """Run the graph until ``until(supervisor, timeline)`` returns; the run's length (s)."""
    import threading

    graph = resolve_graph(read_graph(graph_path), env)
    started = time.monotonic()
    with ros_probe() as probe:
        supervisor = Supervisor(graph, probe, timeline)
        thread = threading.Thread(target=until, args=(supervisor, timeline), daemon=True)
        thread.start()
        supervisor.run()
    return time.monotonic() - started


def wait(predicate: object, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():  # type: ignore[operator]
        if time.monotonic() > deadline:
            raise TimeoutError
        time.sleep(0.005)


def main() -> int:
    rows: list[tuple[str, str]] = []
    with tempfile.TemporaryDirectory() as tmp, exclusive_domain() as domain:
        base = Path(tmp)
        prefix = make_prefix(
            base / "prefix", {"bench_pkg": {"demo_node": DEMO_NODE, "plain": PLAIN_PROCESS}}
        )
        os.environ.update(ros_env(domain))
        env = with_prefix(os.environ, prefix)

        ten = demo_graph(base / "ten.yaml", 10, chain=True)
        start = time.perf_counter()
        for _ in range(100):
            resolve_graph(read_graph(ten), env)
        rows.append(
            ("read + resolve a 10-node graph", f"{(time.perf_counter() - start) * 10:.2f} ms")
        )

        for chain in (True, False):
            timeline = Timeline()
            path = demo_graph(base / f"five_{chain}.yaml", 5, chain)
            stop_at: list[float] = []

            def stop_when_up(
                supervisor: Supervisor, tl: Timeline, stop_at: list[float] = stop_at
            ) -> None:
                wait(lambda: len(tl.times(EventKind.UP)) == 5)
                stop_at.append(time.monotonic())
                supervisor.request_stop("bench")

            run_graph(path, env, stop_when_up, timeline)
            first = timeline.times(EventKind.STARTED)[0]
            all_up = max(timeline.times(EventKind.UP)) - first
            stopped = max(timeline.times(EventKind.EXITED)) - stop_at[0]
            how = "in a chain" if chain else "at once"
            rows.append((f"5 rclpy nodes with a service, started {how}: all up", f"{all_up:.2f} s"))
            rows.append((f"  stopping them (SIGINT to all exited, {how})", f"{stopped:.2f} s"))

        restart = base / "restart.yaml"
        restart.write_text(
            "nodes:\n  - name: victim\n    package: bench_pkg\n    executable: demo_node\n"
            "    arguments: [--service, ~/ping]\n    ready: {services: [~/ping]}\n"
            "    restart: {policy: on-failure, max_restarts: 1, backoff: 0}\n"
        )
        timeline = Timeline()
        killed: list[float] = []

        def kill_once(supervisor: Supervisor, tl: Timeline) -> None:
            wait(lambda: tl.times(EventKind.UP))
            killed.append(time.monotonic())
            os.kill(supervisor.pids()["victim"], signal.SIGKILL)
            wait(lambda: len(tl.times(EventKind.UP)) == 2)
            supervisor.request_stop("bench")

        run_graph(restart, env, kill_once, timeline)
        reported = timeline.times(EventKind.EXITED)[0] - killed[0]
        up_again = timeline.times(EventKind.UP)[1] - killed[0]
        rows.append(("SIGKILLed node: reported as died after", f"{reported * 1000:.0f} ms"))
        rows.append(("SIGKILLed node: restarted and up again after", f"{up_again:.2f} s"))

        chatty = base / "chatty.yaml"
        count = 200_000
        chatty.write_text(
            "nodes:\n  - name: chatty\n    package: bench_pkg\n    executable: plain\n"
            f"    arguments: [--lines, '{count}', --exit-after, '0']\n    ready: {{node: false}}\n"
        )
        timeline = Timeline()
        cpu_before = resource.getrusage(resource.RUSAGE_SELF)
        took = run_graph(chatty, env, lambda s, t: None, timeline)
        cpu_after = resource.getrusage(resource.RUSAGE_SELF)
        cpu = (cpu_after.ru_utime - cpu_before.ru_utime) + (
            cpu_after.ru_stime - cpu_before.ru_stime
        )
        per_line = cpu / timeline.lines * 1e6
        rows.append(
            (
                f"output: {count} lines from one node through the supervisor",
                f"{timeline.lines / took:,.0f} lines/s, launcher CPU {per_line:.1f} µs/line",
            )
        )

        timeline = Timeline()
        idle_cpu: list[float] = []

        def measure_idle(supervisor: Supervisor, tl: Timeline) -> None:
            wait(lambda: len(tl.times(EventKind.UP)) == 5)
            before = resource.getrusage(resource.RUSAGE_SELF)
            time.sleep(5.0)
            after = resource.getrusage(resource.RUSAGE_SELF)
            used = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
            idle_cpu.append(used / 5.0)
            supervisor.request_stop("bench")

        run_graph(demo_graph(base / "idle.yaml", 5, chain=False), env, measure_idle, timeline)
        rows.append(
            ("launcher CPU with 5 nodes up (idle graph)", f"{idle_cpu[0] * 100:.1f} % of a core")
        )

    width = max(len(name) for name, _ in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
