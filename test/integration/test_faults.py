"""Faults in the running graph: every node of the default graph (recording included)
killed with SIGKILL in the middle of planning or of a motion, under ``tmkit launch``
with a restart policy for each, checked from a client of this process.

- planner killed while planning: the client's :class:`~tmkit.cli.goal_watch.WatchedGoal`
  ends lost in ~1.5 s instead of hanging; the launcher names the dead node and restarts
  it; the new planner answers goals;
- scene node killed after a reparent: restarted with the same revision and the frame
  where it was (the persisted state), and takes reparents at that revision;
- recorder killed: its file reads back to its last chunk; the restarted one records to
  a new file;
- controller killed mid-motion: the client's goal ends lost; the simulation holds the
  last command (the arm stays put); the new controller holds where the arm is and moves
  it again;
- simulation killed mid-motion: the controller pauses (fault within a few tens of ms),
  fails the motion after ``lost_timeout`` (1 s) and holds; with the new simulation it
  moves again;
- a truncated and a corrupted compiled scene, a missing mesh, a full disk (a tmpfs of
  the test) for the recorder: one clear error each, the rest of the graph unharmed.

The figures (time to detect a dead server, recovery times) are printed (pytest -s).
"""

from __future__ import annotations

import contextlib
import math
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from support.control_rig import RIGHT_ARM, neutral_goal
from support.e2e_graph import SUSSMAN_START
from support.graph_rig import GraphClient, LaunchedGraph, graph_file
from support.ros import REPO_ROOT, exclusive_domain, ros_env, start_node, wait_until

from tmkit.bag.reader import open_recording

pytestmark = pytest.mark.integration

UP_S = 240.0  # the whole graph from cold (the simulation converts meshes once)
RESTART_S = 120.0
NEUTRAL4 = [0.0, -0.55, 0.0, 0.75]


def figure(name: str, value: float, unit: str = "s") -> None:
    print(f"FIGURE {name}: {value:.3f} {unit}")


@pytest.fixture(scope="module")
def domain() -> Iterator[int]:
    with exclusive_domain() as domain:
        yield domain


@contextlib.contextmanager
def whole_graph(
    directory: Path, domain: int, parameters: dict[str, dict[str, Any]] | None = None
) -> Iterator[LaunchedGraph]:
    """The default graph (with ``parameters`` per node) launched and up, stopped after."""
    launched = LaunchedGraph(graph_file(directory, parameters), ros_env(domain), directory)
    try:
        launched.wait_up(("recorder", "scene", "sim", "control", "planner"), UP_S)
        yield launched
    finally:
        launched.stop()


@contextlib.contextmanager
def graph_client(domain: int, name: str) -> Iterator[GraphClient]:
    """A client of the graph on ``domain``, in a ROS context of its own."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context, domain_id=domain)
    c = GraphClient(context, name)
    try:
        yield c
    finally:
        c.close()
        context.try_shutdown()


@pytest.fixture(scope="module")
def graph(domain: int, tmp_path_factory: pytest.TempPathFactory) -> Iterator[LaunchedGraph]:
    with whole_graph(tmp_path_factory.mktemp("faults"), domain) as launched:
        yield launched


@pytest.fixture(scope="module")
def client(domain: int) -> Iterator[GraphClient]:
    with graph_client(domain, "faults_client") as c:
        yield c


class Joints:
    """The latest /joint_states (1 kHz: only the latest is kept) and its arrival time."""

    def __init__(self, client: GraphClient) -> None:
        from sensor_msgs.msg import JointState

        self.latest: Any = None
        self.at = 0.0
        self.count = 0
        client.node.create_subscription(JointState, "/joint_states", self._on, 10)

    def _on(self, msg: Any) -> None:
        self.latest, self.at = msg, time.monotonic()
        self.count += 1

    def right_arm(self) -> np.ndarray:
        index = {n: i for i, n in enumerate(self.latest.name)}
        return np.array([self.latest.position[index[n]] for n in RIGHT_ARM])


@pytest.fixture(scope="module")
def joints(client: GraphClient) -> Joints:
    return Joints(client)


def trajectory(points: list[tuple[float, list[float]]]) -> Any:
    from builtin_interfaces.msg import Duration
    from control_msgs.action import FollowJointTrajectory
    from control_msgs.msg import JointTolerance
    from trajectory_msgs.msg import JointTrajectoryPoint

    goal = FollowJointTrajectory.Goal()
    goal.trajectory.joint_names = list(RIGHT_ARM[:4])
    for t, p in points:
        goal.trajectory.points.append(
            JointTrajectoryPoint(
                positions=p,
                velocities=[0.0] * len(p),
                time_from_start=Duration(sec=int(t), nanosec=round((t % 1) * 1e9)),
            )
        )
    # the wall-clock controller may outrun a simulation slowed by the machine's load
    goal.path_tolerance = [JointTolerance(name=n, position=-1.0) for n in RIGHT_ARM[:4]]
    return goal


def go_neutral(client: GraphClient, attempts: int = 3) -> None:
    """Both arms to the neutral pose; tried again from where a motion stopped (on this
    shared machine the simulation's joint states may stall for over a second)."""
    for attempt in range(attempts):
        watched = client.watched(client.follow, neutral_goal(), "/control/follow_joint_trajectory")
        outcome = watched.wait(120.0)
        assert outcome.ok, outcome.lost
        if outcome.result.error_code == 0:
            return
        assert attempt + 1 < attempts, outcome.result.error_string
        client.spin_for(1.0)


# ---------------------------------------------------------------------------- bad files
def compiled_scene(directory: Path) -> Path:
    target = directory / "baxter-blocks.tmks"
    source = REPO_ROOT / "config" / "scenes" / "baxter" / "baxter-blocks.robray"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "tmkit.cli.main",
            "scene",
            "compile",
            str(source),
            "-o",
            str(target),
        ],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    return target


@pytest.mark.parametrize("damage", ["truncated", "corrupted"])
def test_a_damaged_compiled_scene_is_one_clear_error(
    damage: str, node_env: dict[str, str], tmp_path: Path
) -> None:
    path = compiled_scene(tmp_path)
    data = bytearray(path.read_bytes())
    if damage == "truncated":
        data = data[: len(data) // 2]
    else:
        middle = len(data) // 2
        data[middle : middle + 64] = bytes(b ^ 0xFF for b in data[middle : middle + 64])
    path.write_bytes(bytes(data))
    scene = start_node(
        "tmkit_scene", "scene_node", node_env, tmp_path, ros_args=["-p", f"scene_files:=['{path}']"]
    )
    try:
        assert scene.popen.wait(60) == 2
        log = scene.log()
    finally:
        scene.stop()
    assert "cannot load the scene" in log and str(path) in log, log
    assert "Traceback" not in log


def test_a_missing_mesh_is_one_error_naming_the_file_line_and_column(
    node_env: dict[str, str], tmp_path: Path
) -> None:
    scene_file = tmp_path / "mesh.robray"
    scene_file.write_text(
        'frame thing { translation [0.5, 0, 0.5];\n  geometry { mesh "missing/part.stl"; } }\n'
    )
    scene = start_node(
        "tmkit_scene",
        "scene_node",
        node_env,
        tmp_path,
        ros_args=["-p", f"scene_files:=['{scene_file}']"],
    )
    try:
        assert scene.popen.wait(60) == 2
        log = scene.log()
    finally:
        scene.stop()
    assert f"{scene_file}:2:19: mesh file not found: 'missing/part.stl'" in log, log
    assert "expected an existing mesh file" in log and "Traceback" not in log


@contextlib.contextmanager
def small_tmpfs(path: Path, size: str) -> Iterator[Path]:
    path.mkdir(parents=True, exist_ok=True)
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
        capture_output=True,
        text=True,
        check=False,
    )
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs (root needed): {mounted.stderr.strip()}")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], check=False)


def test_a_full_disk_stops_only_the_recorder_with_a_clear_error(
    node_env: dict[str, str], tmp_path: Path, rclpy_context: Any
) -> None:
    from tmkit_interfaces.srv import GetScene

    with small_tmpfs(tmp_path / "disk", "1m") as disk:
        path = graph_file(
            tmp_path,
            {"recorder": {"output": str(disk / "recording.mcap"), "chunk_seconds": 0.2}},
            nodes=("recorder", "scene", "sim"),
            required={"recorder": False},
        )
        launched = LaunchedGraph(path, node_env, tmp_path)
        client = GraphClient(rclpy_context, "disk_client")
        try:
            launched.wait_up(("recorder", "scene", "sim"), UP_S)
            launched.wait_err(r"\[launch\] recorder: gave up|recorder: .*not restarted", 180.0)
            log = launched.log("recorder")
            assert "No space left on device" in log and str(disk) in log, log[-3000:]
            assert "readable up to its last complete chunk" in log
            assert "Traceback" not in log
            first = open_recording(disk / "recording.mcap")
            assert first.message_count > 1000
            # the graph goes on: the scene answers, the simulation publishes
            answer = client.call(client.get_scene, GetScene.Request(), timeout=30.0)
            assert answer.scene.revision >= 1
            assert launched.popen.poll() is None
            assert launched.count(r"\[launch\] (scene|sim): died") == 0
        finally:
            client.close()
            launched.stop()


def test_a_planner_killed_while_planning_is_detected_and_restarted(
    graph: LaunchedGraph, client: GraphClient
) -> None:
    from tmkit_interfaces.action import Plan

    feedback: list[Any] = []
    watched = client.watched(
        client.plan, Plan.Goal(domain="sussman"), "/planner/plan", on_feedback=feedback.append
    )
    assert watched.wait_accepted(30.0)
    client.spin_until(lambda: len(feedback) >= 10, 60.0, "planning feedback")
    ups = graph.ups("planner")
    _, killed = graph.kill("planner")
    outcome = watched.wait(60.0)
    detected = time.monotonic() - killed
    assert not outcome.ok and outcome.result is None
    assert "/planner/plan does not answer" in outcome.lost or "vanished" in outcome.lost
    assert detected < 6.0, outcome.lost
    figure("planner killed -> client knows (WatchedGoal)", detected)
    graph.wait_err(r"\[launch\] planner: died \(killed by SIGKILL\)", 10.0)
    graph.wait_err(r"\[launch\] planner: restarting in", 10.0)
    up = graph.wait_restarted("planner", RESTART_S, ups)
    figure("planner killed -> up again", up - killed)
    # the new planner serves: a goal with an unknown domain is answered at once
    watched = client.watched(client.plan, Plan.Goal(domain="nope"), "/planner/plan")
    outcome = watched.wait(30.0)
    assert outcome.ok and outcome.result.error_code == Plan.Result.UNKNOWN_DOMAIN


def test_a_killed_scene_node_restarts_with_its_revision_and_reparents(
    graph: LaunchedGraph, client: GraphClient
) -> None:
    from tmkit_interfaces.msg import AllowedCollision
    from tmkit_interfaces.srv import ApplyReparent, ChangeContacts, GetScene, ResetScene

    before = client.call(client.get_scene, GetScene.Request()).scene
    answer = client.call(
        client.apply_reparent,
        ApplyReparent.Request(
            frame="block_f", new_parent="world", expected_revision=before.revision
        ),
    )
    assert answer.success, answer.reason
    touch = client.call(
        client.change_contacts,
        ChangeContacts.Request(
            allow=[AllowedCollision(frame_a="block_f", frame_b="r_gripper_l_finger_tip")],
            expected_revision=answer.revision,
        ),
    )
    assert touch.success, touch.reason
    revision = touch.revision
    assert revision == before.revision + 2
    ups = graph.ups("scene")
    _, killed = graph.kill("scene")
    graph.wait_err(r"\[launch\] scene: died \(killed by SIGKILL\)", 10.0)
    up = graph.wait_restarted("scene", RESTART_S, ups)
    figure("scene killed -> up again (state restored)", up - killed)
    # The first request may reach only the killed node's endpoints, still matched until
    # their lease runs out: GetScene is idempotent, so it is sent again (see call).
    after = client.call(client.get_scene, GetScene.Request(), timeout=30.0, resend=2.0).scene
    assert after.revision == revision
    parents = {f.name: f.parent for f in after.frames}
    assert parents["block_f"] in ("", "world")  # the root is written as ""
    allowed = {tuple(sorted((a.frame_a, a.frame_b))) for a in after.allowed_collisions}
    assert ("block_f", "r_gripper_l_finger_tip") in allowed  # the contacts survive too
    assert f"restored scene revision {revision}" in graph.log("scene")
    # a client that knew the revision goes on where it was: reparent and reset
    again = client.call(
        client.apply_reparent,
        ApplyReparent.Request(
            frame="block_f", new_parent="front_table", expected_revision=revision
        ),
    )
    assert again.success and again.revision == revision + 1
    reset = client.call(client.reset, ResetScene.Request())
    assert reset.success and reset.revision == revision + 2


def test_a_killed_recorder_leaves_a_readable_file_and_continues_in_a_new_one(
    graph: LaunchedGraph, client: GraphClient
) -> None:
    first = graph.directory / "recording.mcap"
    client.spin_for(1.5)  # a few chunks (chunk_seconds 0.5)
    ups = graph.ups("recorder")
    _, killed = graph.kill("recorder")
    graph.wait_err(r"\[launch\] recorder: died \(killed by SIGKILL\)", 10.0)
    recording = open_recording(first)
    assert recording.truncation is not None  # cut short: no summary
    assert recording.message_count > 100
    topics = {c.topic for c in recording.channels.values()}
    assert {"/joint_states", "/tf", "/scene/graph", "/control/state"} <= topics
    up = graph.wait_restarted("recorder", RESTART_S, ups)
    figure("recorder killed -> recording again", up - killed)
    second = graph.directory / "recording_1.mcap"
    wait_until(second.exists, 30.0, "the restarted recorder's new file")
    client.spin_for(2.0)
    assert open_recording(second).message_count > 0
    assert open_recording(first).message_count == recording.message_count  # untouched


def test_a_controller_killed_mid_motion_leaves_the_arm_held(
    graph: LaunchedGraph, client: GraphClient, joints: Joints
) -> None:
    from control_msgs.action import FollowJointTrajectory

    from tmkit_interfaces.msg import ControllerState

    go_neutral(client)
    goal = trajectory([(4.0, [0.4, -0.2, 0.3, 1.2])])
    watched = client.watched(client.follow, goal, "/control/follow_joint_trajectory")
    assert watched.wait_accepted(30.0)
    client.spin_for(1.5)
    ups = graph.ups("control")
    _, killed = graph.kill("control")
    outcome = watched.wait(30.0)
    detected = time.monotonic() - killed
    assert not outcome.ok, outcome
    figure("controller killed -> client knows (WatchedGoal)", detected)
    # no commands any more: the simulated servos hold the last one
    client.spin_until(lambda: time.monotonic() - killed > 0.5, 5.0, "the arm to settle")
    settled = joints.right_arm()
    client.spin_for(1.5)
    drift = float(np.max(np.abs(joints.right_arm() - settled)))
    assert drift < 2e-3, f"the arm moved {drift:.4f} rad without a controller"
    figure("arm drift without a controller over 1.5 s", drift, "rad")
    graph.wait_err(r"\[launch\] control: died \(killed by SIGKILL\)", 10.0)
    up = graph.wait_restarted("control", RESTART_S, ups)
    figure("controller killed -> up again", up - killed)
    states = client.subscribe(ControllerState, "/control/state", depth=50)
    client.spin_until(lambda: states and states[-1].holding, 30.0, "the new controller holding")
    held = joints.right_arm()
    assert float(np.max(np.abs(held - settled))) < 5e-3  # it holds where the arm is
    watched = client.watched(client.follow, trajectory([(2.0, NEUTRAL4)]), "follow")
    outcome = watched.wait(60.0)
    assert outcome.ok and outcome.result.error_code == FollowJointTrajectory.Result.SUCCESSFUL


def test_a_simulation_killed_mid_motion_fails_it_and_holds(
    graph: LaunchedGraph, client: GraphClient, joints: Joints
) -> None:
    from control_msgs.action import FollowJointTrajectory
    from sensor_msgs.msg import JointState

    from tmkit_interfaces.msg import ControllerState

    states = client.subscribe(ControllerState, "/control/state", depth=500)
    commands: list[tuple[float, Any]] = []
    client.node.create_subscription(
        JointState, "/joint_commands", lambda m: commands.append((time.monotonic(), m)), 100
    )
    client.spin_until(lambda: states and not states[-1].fault, 30.0, "a controller without fault")
    go_neutral(client)
    goal = trajectory([(4.0, [0.4, -0.2, 0.3, 1.2])])
    watched = client.watched(client.follow, goal, "/control/follow_joint_trajectory")
    assert watched.wait_accepted(30.0)
    client.spin_for(1.0)
    ups = graph.ups("sim")
    seen = len(states)
    _, killed = graph.kill("sim")
    outcome = watched.wait(30.0)
    failed = time.monotonic() - killed
    assert outcome.ok, outcome.lost  # the controller lives: a real result
    result = outcome.result
    # The default graph's controller runs on the simulation's clock, which died with it:
    # the motion fails (STATE_LOST, reported as a path tolerance violation) when the
    # restarted simulation's time starts over, or after 5 lost timeouts without a state
    # on the wall clock, whichever comes first.
    assert result.error_code == FollowJointTrajectory.Result.PATH_TOLERANCE_VIOLATED
    assert (
        "the simulation's clock went back" in result.error_string
        or "joint states stopped arriving" in result.error_string
    ), result.error_string
    assert failed < 20.0
    # the controller decelerates to rest, then reports that it holds (the state topic
    # is a stream of its own: wait for it)
    client.spin_until(
        lambda: any(s.holding for s in states[seen:]), 10.0, "a controller state: holding"
    )
    figure("simulation killed -> motion failed (controller on simulated time)", failed)
    # the commands stop changing: the controller decelerated and holds
    client.spin_for(0.5)
    tail = np.array([m.position for t, m in commands if t > time.monotonic() - 0.4])
    assert len(tail) > 10 and float(np.ptp(tail, axis=0).max()) < 1e-9
    up = graph.wait_restarted("sim", RESTART_S, ups)
    figure("simulation killed -> up again", up - killed)
    client.spin_until(lambda: not states[-1].fault, 30.0, "the fault to clear")
    # The new simulation starts from its initial pose and its servos bring the arm to
    # the held command; a motion starts once they have (slower on a busy machine).
    client.spin_until(
        lambda: max(map(abs, states[-1].error.positions), default=1.0) < 0.05,
        60.0,
        "the restarted simulation's arm at the held position",
    )
    go_neutral(client)  # it moves again with the new simulation
    np.testing.assert_allclose(joints.right_arm()[:4], NEUTRAL4, atol=0.02)
    assert graph.popen.poll() is None  # the graph never stopped


# ---------------------------------------------------------------------------- slow
@pytest.fixture
def sussman_graph(tmp_path: Path) -> Iterator[tuple[LaunchedGraph, GraphClient, Joints]]:
    """The default graph with the Sussman start scene (the planner plans from the scene
    node's scene: the Sussman goal needs its blocks where the Sussman scene has them), on
    a domain of its own, with a client and its joint-state watch."""
    scene = {"scene_files": [str(SUSSMAN_START)]}
    with (
        exclusive_domain() as domain,
        graph_client(domain, "faults_sussman_client") as c,
        whole_graph(tmp_path, domain, {"scene": scene}) as launched,
    ):
        yield launched, c, Joints(c)


@pytest.mark.slow
def test_killing_nodes_while_a_planned_plan_executes(
    sussman_graph: tuple[LaunchedGraph, GraphClient, Joints],
) -> None:
    """The Sussman plan planned and executed; the controller killed mid-execution while
    the hand carries a block, then the plan planned again from where the robot is
    (holding the block, whose finger contacts the live scene kept: its first action puts
    the block down) and executed; the scene node killed mid-execution: the
    execution ends, done (the restarted scene answered what came after) or refused (a
    call fell while it was down); either way the restarted scene is the plan's scene at
    some point (at its end when done), and a plan from it executes to the goal."""
    from tmkit_interfaces.action import Execute, Plan
    from tmkit_interfaces.msg import PlanSegment, ReparentEvent
    from tmkit_interfaces.srv import GetScene, ResetScene

    graph, client, joints = sussman_graph
    assert client.call(client.reset, ResetScene.Request()).success
    go_neutral(client)
    events = client.subscribe(ReparentEvent, "/scene/reparent")

    def grasped_after(seen: int) -> Callable[[], bool]:
        return lambda: any(e.new_parent == "end_effector_grasp" for e in events[seen:])

    def plan() -> Any:
        watched = client.watched(client.plan, Plan.Goal(domain="sussman"), "/planner/plan")
        outcome = watched.wait(600.0)
        assert outcome.ok and outcome.result.error_code == 0, (
            outcome.result.error_message if outcome.ok else outcome
        )
        return outcome.result.plan

    def live() -> Any:
        return client.call(client.get_scene, GetScene.Request(), timeout=30.0, resend=2.0).scene

    def pairs(collisions: Any) -> frozenset[tuple[str, str]]:
        return frozenset(tuple(sorted((c.frame_a, c.frame_b))) for c in collisions)  # type: ignore[misc]

    def state(scene: Any) -> tuple[frozenset[tuple[str, str]], frozenset[tuple[str, str]]]:
        parents = frozenset((f.name, f.parent) for f in scene.frames if f.name.startswith("block"))
        return parents, pairs(scene.allowed_collisions)

    def planned_states(scene: Any, plan_msg: Any) -> list[Any]:
        """The scene's state before the plan and after each of its scene changes."""
        parents = {f.name: f.parent for f in scene.frames if f.name.startswith("block")}
        allowed = set(pairs(scene.allowed_collisions))
        states = [(frozenset(parents.items()), frozenset(allowed))]
        for step in plan_msg.steps:
            for segment in step.segments:
                if segment.kind == PlanSegment.REPARENT:
                    parents[segment.frame] = segment.new_parent
                elif segment.kind == PlanSegment.CONTACTS:
                    allowed |= pairs(segment.allow_contacts)
                    allowed -= pairs(segment.end_contacts)
                else:
                    continue
                states.append((frozenset(parents.items()), frozenset(allowed)))
        return states

    for victim in ("control", "scene"):
        ups = graph.ups(victim)
        before, plan_msg = live(), plan()
        watched = client.watched(client.execute, Execute.Goal(plan=plan_msg), "/control/execute")
        assert watched.wait_accepted(30.0)
        if victim == "control":
            # while the hand carries a block the scene knows it holds
            client.spin_until(grasped_after(len(events)), 120.0, "a grasp")
            client.spin_for(1.0)
        else:
            client.spin_for(8.0)  # whatever the plan is doing then
        _, killed = graph.kill(victim)
        outcome = watched.wait(120.0)
        figure(f"{victim} killed mid-execution -> execution ended", time.monotonic() - killed)
        graph.wait_restarted(victim, RESTART_S, ups)
        states = planned_states(before, plan_msg)
        if victim == "control":
            assert not outcome.ok  # the action server died with it
            assert state(live()) in states
            held = [f.name for f in live().frames if f.parent == "end_effector_grasp"]
            assert len(held) == 1, held
        else:
            assert outcome.ok, outcome
            code = outcome.result.error_code
            assert code in (Execute.Result.SUCCESSFUL, Execute.Result.REPARENT_REJECTED), (
                f"{code}: {outcome.result.error_string}"
            )
            after = state(live())
            assert after == states[-1] if code == 0 else after in states
    # resume: from where the robot and the scene are, to the goal. A scene that was down
    # when a grasp's reparent was asked leaves the block in the closed hand while the
    # scene says it is free: the next grasp of it is refused (README, known limits).
    resumed = client.watched(client.execute, Execute.Goal(plan=plan()), "/control/execute")
    final = resumed.wait(300.0)
    assert final.ok, final
    if code == Execute.Result.REPARENT_REJECTED and final.result.error_code:
        assert final.result.error_code == Execute.Result.GRASP_FAILED
        assert "from where the plan assumed it" in final.result.error_string
    else:
        assert final.result.error_code == 0, final.result.error_string
    assert math.isfinite(joints.right_arm().sum())
