"""Load on the planner node: goals in a row with random cancels, and five clients at
once. Every goal gets a result; the memory (RSS and PSS) of the planner and the scene
node grows less than 10 % from the 10th goal to the last; their threads
(/proc/PID/task) and file descriptors (/proc/PID/fd) do not grow.

The goals are small and fast: the Sussman domain with a short time budget (planning
cut by the budget or by a cancel at a random moment), a horizon too short to plan in,
and names that are not registered. CI runs 20 goals (results, descriptors, threads;
memory is printed: from the 10th to the 20th goal it still warms up); the long variant
100 (--run-slow) also bounds the memory growth from the 10th goal to the 100th. The
figures are printed (pytest -s).
"""

from __future__ import annotations

import random
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from support.graph_rig import GraphClient, ProcessSample, sample_process
from support.ros import REPO_ROOT, NodeProcess, start_node

pytestmark = pytest.mark.integration

CONFIG = REPO_ROOT / "config"
SUSSMAN_START = CONFIG / "domains" / "sussman" / "sussman-start.robray"


@pytest.fixture
def planner_nodes(
    node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path
) -> tuple[NodeProcess, NodeProcess]:
    scene = start_node(
        "tmkit_scene",
        "scene_node",
        node_env,
        tmp_path,
        ros_args=["-p", f"scene_files:=['{SUSSMAN_START}']", "-p", "publish_rate:=10.0"],
    )
    processes.append(scene)
    planner = start_node(
        "tmkit_planner",
        "planner_node",
        node_env,
        tmp_path,
        ros_args=["--params-file", str(CONFIG / "planner_node.yaml")],
    )
    processes.append(planner)
    return scene, planner


@pytest.fixture
def client(rclpy_context: Any) -> Iterator[GraphClient]:
    c = GraphClient(rclpy_context, "load_client")
    yield c
    c.close()


def goal_of(kind: str) -> Any:
    from tmkit_interfaces.action import Plan

    if kind == "unknown":
        return Plan.Goal(domain="no-such-domain")
    if kind == "short":
        return Plan.Goal(domain="sussman", max_steps=1)
    return Plan.Goal(domain="sussman", problem="c-aside", motion_timeout=0.05, time_budget=1.5)


def growth(first: ProcessSample, last: ProcessSample) -> tuple[float, float]:
    return last.rss_kb / first.rss_kb - 1.0, last.pss_kb / first.pss_kb - 1.0


def run_goals(
    client: GraphClient, nodes: dict[str, int], count: int, seed: int = 7
) -> dict[str, tuple[ProcessSample, ProcessSample]]:
    """``count`` goals in a row, about one in three canceled at a random moment; the
    /proc samples of each node after the 10th goal and after the last."""
    from tmkit_interfaces.action import Plan

    rng = random.Random(seed)
    kinds = ["unknown", "short", "run"]
    samples: dict[str, list[ProcessSample]] = {name: [] for name in nodes}
    codes: dict[int, int] = {}
    took: list[float] = []
    for k in range(1, count + 1):
        kind = kinds[k % 3]
        feedback: list[Any] = []
        watched = client.watched(  # no false alarm from a planner slowed by the load
            client.plan, goal_of(kind), "/planner/plan", on_feedback=feedback.append, silence=15.0
        )
        assert watched.wait_accepted(30.0)
        if kind == "run" and rng.random() < 0.5:
            client.spin_for(rng.uniform(0.0, 1.0))
            watched.handle.cancel_goal_async()
        outcome = watched.wait(120.0)
        assert outcome.ok, f"goal {k} ({kind}): {outcome.lost}"
        code = outcome.result.error_code
        codes[code] = codes.get(code, 0) + 1
        took.append(outcome.waited)
        expected = {
            "unknown": {Plan.Result.UNKNOWN_DOMAIN},
            "short": {Plan.Result.NO_PLAN_WITHIN_STEPS},
            "run": {Plan.Result.SUCCESS, Plan.Result.TIMED_OUT, Plan.Result.CANCELED},
        }[kind]
        assert code in expected, f"goal {k} ({kind}): {code} {outcome.result.error_message}"
        if k == 10 or k == count:
            for name, pid in nodes.items():
                samples[name].append(sample_process(pid))
    print(f"FIGURE result codes of {count} goals: {codes}; slowest {max(took):.2f} s")
    return {name: (s[0], s[-1]) for name, s in samples.items()}


def check_no_leaks(
    samples: dict[str, tuple[ProcessSample, ProcessSample]], count: int, memory: bool
) -> None:
    """No file descriptor leak, threads bounded (the planner's executor starts its pool
    of 8 threads as goals need them); with ``memory``, RSS and PSS grow < 10 %."""
    for name, (first, last) in samples.items():
        rss, pss = growth(first, last)
        print(
            f"FIGURE {name} goal 10 -> {count}: RSS {first.rss_kb} -> {last.rss_kb} kB "
            f"({rss:+.1%}), PSS {first.pss_kb} -> {last.pss_kb} kB ({pss:+.1%}), threads "
            f"{first.threads} -> {last.threads}, fds {first.fds} -> {last.fds}"
        )
        if memory:
            assert rss < 0.10 and pss < 0.10, name
        assert last.threads <= first.threads + 2, name
        assert last.fds <= first.fds + 1, name  # one transient descriptor at most


def start_and_wait(client: GraphClient, planner: NodeProcess) -> None:
    def ready() -> bool:
        if not planner.alive():
            raise RuntimeError(f"the planner exited:\n{planner.log()}")
        return bool(client.plan.server_is_ready())

    client.spin_until(ready, 180.0, "the planner's action server")


def test_twenty_goals_with_random_cancels_and_no_leaks(
    planner_nodes: tuple[NodeProcess, NodeProcess], client: GraphClient
) -> None:
    scene, planner = planner_nodes
    start_and_wait(client, planner)
    nodes = {"planner": planner.popen.pid, "scene": scene.popen.pid}
    check_no_leaks(run_goals(client, nodes, 20), 20, memory=False)


@pytest.mark.slow
def test_a_hundred_goals_with_random_cancels_and_no_leaks(
    planner_nodes: tuple[NodeProcess, NodeProcess], client: GraphClient
) -> None:
    scene, planner = planner_nodes
    start_and_wait(client, planner)
    nodes = {"planner": planner.popen.pid, "scene": scene.popen.pid}
    check_no_leaks(run_goals(client, nodes, 100), 100, memory=True)


def test_five_clients_at_once_each_get_a_result(
    planner_nodes: tuple[NodeProcess, NodeProcess], client: GraphClient, rclpy_context: Any
) -> None:
    from tmkit_interfaces.action import Plan

    _, planner = planner_nodes
    start_and_wait(client, planner)
    clients = [GraphClient(rclpy_context, f"load_client_{i}") for i in range(5)]
    outcomes: list[Any] = [None] * len(clients)
    try:
        for c in clients:
            c.spin_until(c.plan.server_is_ready, 60.0, "the planner's action server")

        def one(i: int) -> None:
            watched = clients[i].watched(
                clients[i].plan, goal_of("run"), "/planner/plan", silence=15.0
            )
            outcomes[i] = watched.wait(120.0)

        began = time.monotonic()
        threads = [threading.Thread(target=one, args=(i,)) for i in range(len(clients))]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join(180.0)
        took = time.monotonic() - began
    finally:
        for c in clients:
            c.close()
    assert all(o is not None and o.ok for o in outcomes), outcomes
    codes = sorted(o.result.error_code for o in outcomes)
    for o in outcomes:
        if o.result.error_code not in (Plan.Result.BUSY, Plan.Result.SUCCESS):
            print(f"FIGURE 5 clients: {o.result.error_code} {o.result.error_message}")
    print(f"FIGURE 5 clients at once: codes {codes} in {took:.2f} s")
    # one goal is planned; the others are answered BUSY (queue_goals is false)
    assert codes.count(Plan.Result.BUSY) >= 1
    assert all(
        c in (Plan.Result.BUSY, Plan.Result.SUCCESS, Plan.Result.TIMED_OUT) for c in codes
    ), codes
    assert planner.alive()
