"""Security of the running graph: nothing from a goal names a file or code; invalid
motions are rejected before anything moves; discovery stays on this host by default and
is opened on purpose to a link (two network namespaces joined by a veth pair, made
here, as root) where the graph still plans and executes; the DDS security the installed
Fast DDS offers (none: see docs/security.md).
"""

from __future__ import annotations

import contextlib
import math
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from support.control_rig import (
    RIGHT_ARM,
    ControlProbe,
    baxter_graph,
    go_neutral,
    pick_plan,
    start_rig,
)
from support.graph_rig import GraphClient
from support.ros import REPO_ROOT, NodeProcess, start_node, wait_until

pytestmark = pytest.mark.integration

CONFIG = REPO_ROOT / "config"
SUSSMAN_START = CONFIG / "domains" / "sussman" / "sussman-start.robray"
SIM_TIME = ["use_sim_time:=true"]


# ---------------------------------------------------------------------------- planner
@pytest.fixture
def planner(
    node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path, rclpy_context: Any
) -> Iterator[GraphClient]:
    scene = start_node(
        "tmkit_scene",
        "scene_node",
        node_env,
        tmp_path,
        ros_args=["-p", f"scene_files:=['{SUSSMAN_START}']", "-p", "publish_rate:=10.0"],
    )
    processes.append(scene)
    node = start_node(
        "tmkit_planner",
        "planner_node",
        node_env,
        tmp_path,
        ros_args=["--params-file", str(CONFIG / "planner_node.yaml")],
    )
    processes.append(node)
    client = GraphClient(rclpy_context, "security_client")
    client.spin_until(client.plan.server_is_ready, 180.0, "the planner")
    yield client
    client.close()


def test_goals_naming_files_or_code_are_rejected(planner: GraphClient, tmp_path: Path) -> None:
    from tmkit_interfaces.action import Plan

    marker = tmp_path / "ran"
    code = f"__import__('os').system('touch {marker}')"
    R = Plan.Result
    cases = [
        (Plan.Goal(domain=str(CONFIG / "planner_domains.yaml")), R.UNKNOWN_DOMAIN),
        (Plan.Goal(domain="../config/domains/blocks/semantics.py"), R.UNKNOWN_DOMAIN),
        (Plan.Goal(domain="sussman", problem="/etc/passwd"), R.UNKNOWN_DOMAIN),
        (
            Plan.Goal(
                domain="sussman", goal_scene=str(CONFIG / "domains/sussman/sussman-goal.robray")
            ),
            R.UNKNOWN_DOMAIN,
        ),
        (Plan.Goal(domain="sussman", goal_facts=[code]), R.INVALID_GOAL),
        (Plan.Goal(domain="sussman", goal_facts=[f"(HOLDING {code})"]), R.INVALID_GOAL),
        (Plan.Goal(domain="sussman", task_planner="/bin/sh"), R.INVALID_GOAL),
        (Plan.Goal(domain="sussman", motion_planner="os.system"), R.INVALID_GOAL),
        (Plan.Goal(domain=code), R.UNKNOWN_DOMAIN),
    ]
    for goal, expected in cases:
        outcome = planner.watched(planner.plan, goal, "/planner/plan", silence=15.0).wait(60.0)
        assert outcome.ok, outcome.lost
        result = outcome.result
        assert result.error_code in (expected, R.UNKNOWN_OBJECT), (goal, result.error_message)
        assert result.error_message and not result.plan.steps
    assert not marker.exists()  # nothing of a goal was ever run


# ---------------------------------------------------------------------------- control
def follow_goal(names: list[str], points: list[tuple[float, list[float]]]) -> Any:
    from builtin_interfaces.msg import Duration
    from control_msgs.action import FollowJointTrajectory
    from trajectory_msgs.msg import JointTrajectoryPoint

    goal = FollowJointTrajectory.Goal()
    goal.trajectory.joint_names = names
    for t, p in points:
        goal.trajectory.points.append(
            JointTrajectoryPoint(
                positions=p, time_from_start=Duration(sec=int(t), nanosec=round((t % 1) * 1e9))
            )
        )
    return goal


def test_invalid_motions_are_rejected_before_anything_moves(
    node_env: dict[str, str], tmp_path: Path, processes: list[NodeProcess], rclpy_context: Any
) -> None:
    from sensor_msgs.msg import JointState

    from tmkit_interfaces.action import Execute

    cache = tmp_path / "cache"
    rig = start_rig(
        node_env, tmp_path, cache, control_params=SIM_TIME, started=processes, timeout=300.0
    )
    probe = ControlProbe(rclpy_context)
    try:
        commands = probe.subscribe(JointState, "/joint_commands")
        go_neutral(probe, attempts=3)
        arm = list(RIGHT_ARM[:4])
        here = [0.0, -0.55, 0.0, 0.75]
        bad_follow = {
            "NaN": follow_goal(arm, [(1.0, [math.nan, -0.55, 0.0, 0.75])]),
            "inf": follow_goal(arm, [(1.0, [math.inf, -0.55, 0.0, 0.75])]),
            "joint limit": follow_goal(arm, [(2.0, [0.0, -0.55, 0.0, 2.9])]),
            "velocity limit": follow_goal(arm, [(0.1, [1.5, -0.55, 0.0, 0.75])]),
            "unknown joint": follow_goal(["right_elbow", *arm[1:]], [(1.0, here)]),
            "far start at t=0": follow_goal(arm, [(0.0, [0.5, -0.55, 0.0, 0.75]), (2.0, here)]),
            "wrong length": follow_goal(arm, [(1.0, here[:3])]),
        }
        graph = baxter_graph()

        def plan(change: Any) -> Any:
            message, _ = pick_plan(graph)
            change(message)
            return message

        def far(m: Any) -> None:
            start = list(m.start)
            start[graph.variables.index_of("right_s0")] += 0.5
            m.start = start

        def set_point(m: Any, step: int, segment: int, point: int, k: int, value: float) -> None:
            m.steps[step].segments[segment].trajectory.points[point].positions[k] = value

        bad_plans = {
            "far start": plan(far),
            "NaN": plan(lambda m: set_point(m, 0, 1, 1, 3, math.nan)),
            "joint limit": plan(lambda m: set_point(m, 0, 1, 1, 3, 2.9)),
            "unknown joint": plan(
                lambda m: m.steps[0].segments[0].trajectory.joint_names.__setitem__(2, "elbow_x")
            ),
            "unknown frame": plan(lambda m: setattr(m.steps[0].segments[2], "frame", "block_z")),
            "unknown new parent": plan(
                lambda m: setattr(m.steps[0].segments[2], "new_parent", "hand_z")
            ),
        }
        probe.spin_for(1.0)
        before = len(commands)
        for what, goal in bad_follow.items():
            assert not probe.send(probe.follow, goal).accepted, what
        for what, message in bad_plans.items():
            handle = probe.send(probe.execute, Execute.Goal(plan=message))
            result = probe.result(handle, timeout=60.0)
            assert result.status == 6, what  # aborted
            assert result.result.error_code != Execute.Result.SUCCESSFUL, what
            assert result.result.steps_completed == 0, what
        probe.spin_for(0.5)
        held = np.array([c.position for c in commands[before:]])
        assert len(held) > 100 and float(np.ptp(held, axis=0).max()) < 1e-9  # nothing moved
        log = rig.control.log()
        for reason in ("nan is not finite", "inf is not finite", "above its upper limit"):
            assert reason in log, reason
    finally:
        probe.close()


# ---------------------------------------------------------------------------- networks
class Link:
    """A network namespace joined to this one by a veth pair (10.231.N.1 here, .2 there)."""

    def __init__(self, tag: int) -> None:
        self.ns = f"tmkit-sec-{tag}"
        self.host_if, self.ns_if = f"tkh{tag}", f"tkn{tag}"
        self.host_ip, self.ns_ip = f"10.231.{tag % 250}.1", f"10.231.{tag % 250}.2"

    def up(self) -> None:
        for command in (
            ["ip", "netns", "add", self.ns],
            ["ip", "link", "add", self.host_if, "type", "veth", "peer", "name", self.ns_if],
            ["ip", "link", "set", self.ns_if, "netns", self.ns],
            ["ip", "addr", "add", f"{self.host_ip}/24", "dev", self.host_if],
            ["ip", "link", "set", self.host_if, "up"],
            ["ip", "-n", self.ns, "addr", "add", f"{self.ns_ip}/24", "dev", self.ns_if],
            ["ip", "-n", self.ns, "link", "set", self.ns_if, "up"],
            ["ip", "-n", self.ns, "link", "set", "lo", "up"],
        ):
            done = subprocess.run(command, capture_output=True, text=True, check=False)
            if done.returncode != 0:
                raise RuntimeError(f"{' '.join(command)}: {done.stderr.strip()}")

    def down(self) -> None:
        subprocess.run(["ip", "link", "del", self.host_if], capture_output=True, check=False)
        subprocess.run(["ip", "netns", "del", self.ns], capture_output=True, check=False)

    def argv(self, argv: list[str]) -> list[str]:
        return ["ip", "netns", "exec", self.ns, *argv]


@pytest.fixture
def link() -> Iterator[Link]:
    if os.geteuid() != 0:
        pytest.skip("network namespaces need root")
    made = Link(os.getpid() % 10000)
    made.down()
    try:
        made.up()
    except RuntimeError as error:
        made.down()
        pytest.skip(f"cannot make a network namespace here: {error}")
    try:
        yield made
    finally:
        made.down()


def opened(env: dict[str, str], peer: str) -> dict[str, str]:
    """Discovery opened to the link: the subnet, the peer named, UDP only (shared memory
    would carry the data past the link between processes of one machine)."""
    return {
        **env,
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",
        "ROS_STATIC_PEERS": peer,
        "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4",
    }


LISTENER = """
import sys, time, rclpy
rclpy.init()
node = rclpy.create_node("listener_in_namespace")
end = time.monotonic() + float(sys.argv[1])
seen = set()
while time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.1)
    seen |= {n for n, _ in node.get_node_names_and_namespaces()}
    if "scene" in seen:
        break
print("SEEN", sorted(seen), flush=True)
"""


def nodes_seen_from(
    link: Link, env: dict[str, str], seconds: float, peer: str | None = None
) -> list[str]:
    """The nodes a participant in the namespace discovers (subnet discovery; unicast to
    ``peer`` too when given)."""
    outsider = opened(env, peer or "")
    if peer is None:
        outsider.pop("ROS_STATIC_PEERS")
    done = subprocess.run(
        link.argv([sys.executable, "-c", LISTENER, str(seconds)]),
        env=outsider,
        capture_output=True,
        text=True,
        timeout=seconds + 60,
        check=False,
    )
    line = next((x for x in done.stdout.splitlines() if x.startswith("SEEN")), None)
    assert line is not None, done.stdout + done.stderr
    return list(eval(line[5:], {"__builtins__": {}}))  # a list of names printed by repr


def test_discovery_stays_on_this_host_unless_opened(
    link: Link, node_env: dict[str, str], tmp_path: Path, processes: list[NodeProcess]
) -> None:
    assert node_env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    env_sh = (REPO_ROOT / "scripts" / "env.sh").read_text()
    assert 'ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"' in env_sh
    scene_args = ["-p", f"scene_files:=['{SUSSMAN_START}']", "-p", "publish_rate:=10.0"]
    local = start_node(
        "tmkit_scene",
        "scene_node",
        {**node_env, "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"},
        tmp_path,
        ros_args=scene_args,
        name="local",
    )
    processes.append(local)
    wait_until(lambda: "scene of" in local.log(), 60.0, "the scene node")
    # a participant on the other side of the link, discovery opened on its side only
    assert "scene" not in nodes_seen_from(link, node_env, 8.0)
    local.stop()
    # the documented switch: the same node with discovery opened to the link is seen
    opened_node = start_node(
        "tmkit_scene",
        "scene_node",
        opened(node_env, link.ns_ip),
        tmp_path,
        ros_args=scene_args,
        name="opened",
    )
    processes.append(opened_node)
    wait_until(lambda: "scene of" in opened_node.log(), 60.0, "the scene node")
    assert "scene" in nodes_seen_from(link, node_env, 30.0, peer=link.host_ip)


@pytest.mark.xfail(
    strict=True,
    reason="LOCALHOST limits where a participant looks for peers, not who may reach it: "
    "an outsider that names this host's address is answered (docs/security.md)",
)
def test_a_localhost_graph_is_not_reached_by_an_outsider_naming_this_host(
    link: Link, node_env: dict[str, str], tmp_path: Path, processes: list[NodeProcess]
) -> None:
    scene_args = ["-p", f"scene_files:=['{SUSSMAN_START}']", "-p", "publish_rate:=10.0"]
    local = start_node(
        "tmkit_scene",
        "scene_node",
        {**node_env, "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"},
        tmp_path,
        ros_args=scene_args,
    )
    processes.append(local)
    wait_until(lambda: "scene of" in local.log(), 60.0, "the scene node")
    assert "scene" not in nodes_seen_from(link, node_env, 8.0, peer=link.host_ip)


@contextlib.contextmanager
def in_namespace(
    link: Link, name: str, package: str, exe: str, env: dict[str, str], log_dir: Path, args: list
) -> Iterator[NodeProcess]:
    from support.ros import executable, start_process

    argv = link.argv([str(executable(package, exe)), "--ros-args", *args])
    process = start_process(name, argv, env, log_dir)
    try:
        yield process
    finally:
        process.stop()


# Slow: discovery over the link and a whole plan and execution take 40 s on a quiet
# machine and minutes on a loaded one (run with --run-slow).
@pytest.mark.slow
def test_the_graph_split_over_a_link_plans_and_executes(
    link: Link,
    node_env: dict[str, str],
    tmp_path: Path,
    processes: list[NodeProcess],
) -> None:
    """Scene and planner in the namespace; simulation and controller here; a client here
    (:mod:`support.split_client`) plans over the link and executes what was planned.
    Discovery opened to the link on both sides (subnet and static peers), data over UDP
    through the veth pair."""
    there = opened(node_env, link.host_ip)
    here = opened(node_env, link.ns_ip)
    scene_args = ["-p", f"scene_files:=['{SUSSMAN_START}']", "-p", "publish_rate:=10.0"]
    planner_args = ["--params-file", str(CONFIG / "planner_node.yaml")]
    with (
        in_namespace(link, "scene", "tmkit_scene", "scene_node", there, tmp_path, scene_args),
        in_namespace(
            link, "planner", "tmkit_planner", "planner_node", there, tmp_path, planner_args
        ) as planner,
    ):
        start_rig(
            here,
            tmp_path,
            tmp_path / "cache",
            control_params=SIM_TIME,
            started=processes,
            with_scene=False,  # the scene node across the link serves the scene
        )
        test_root, python_path = str(REPO_ROOT / "test"), here.get("PYTHONPATH", "")
        # the client runs in a process of its own, with these discovery settings from its
        # start: in this process, after other tests' participants, it never discovered the
        # planner over the link (see support.split_client)
        done = subprocess.run(
            [sys.executable, "-m", "support.split_client", node_env["ROS_DOMAIN_ID"]],
            env={**here, "PYTHONPATH": os.pathsep.join(filter(None, [test_root, python_path]))},
            cwd=test_root,
            capture_output=True,
            text=True,
            timeout=1500,
            check=False,
        )
        print(done.stdout)
        assert done.returncode == 0 and "SPLIT OK" in done.stdout, (
            done.stdout + done.stderr[-3000:] + planner.log()[-2000:]
        )
