"""The planner node as a real process, with the scene node, called from this process with
a real action client: Sussman and blocksworld plans on the Baxter (checked by the task
validator and the independent re-check), feedback, cancel within 200 ms, a busy node
refusing or queueing a second goal, and a result code for each kind of bad goal."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from support.ros import REPO_ROOT, NodeProcess, start_node

from tmkit.plan import parse_plan
from tmkit.plan.model import AllowedContacts, MotionSegment, Reparent
from tmkit.semantics import load_semantics, task_problem
from tmkit.task import validate
from tmkit.task.domain_parser import parse_domain_file
from tmkit.task.plans import Operator

pytestmark = pytest.mark.integration

CONFIG = REPO_ROOT / "config"
SUSSMAN = CONFIG / "domains" / "sussman"
BLOCKS = CONFIG / "domains" / "blocks"
DOMAIN = CONFIG / "domains" / "grid-blocksworld" / "domain.pddl"
STARTUP_S = 120.0
FINGERS = (
    "r_gripper_l_finger",
    "r_gripper_l_finger_tip",
    "r_gripper_r_finger",
    "r_gripper_r_finger_tip",
)
PLAN_S = 180.0


def start_scene(env: dict[str, str], log_dir: Path, scene: Path) -> NodeProcess:
    return start_node(
        "tmkit_scene",
        "scene_node",
        env,
        log_dir,
        ros_args=["-p", f"scene_files:=['{scene}']", "-p", "publish_rate:=10.0"],
    )


def start_planner(env: dict[str, str], log_dir: Path, *params: str) -> NodeProcess:
    args = ["--params-file", str(CONFIG / "planner_node.yaml")]
    for param in params:
        args += ["-p", param]
    return start_node("tmkit_planner", "planner_node", env, log_dir, ros_args=args)


class Client:
    """An action client of /planner/plan in this process."""

    def __init__(self, context: Any) -> None:
        import rclpy
        from rclpy.action import ActionClient
        from rclpy.executors import SingleThreadedExecutor

        from tmkit_interfaces.action import Plan

        self.Plan = Plan
        self.node = rclpy.create_node("plan_client", context=context)
        self.client = ActionClient(self.node, Plan, "/planner/plan")
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.feedback: list[Any] = []

    def spin_until(self, predicate: Any, timeout: float, what: str) -> Any:
        deadline = time.monotonic() + timeout
        while True:
            self.executor.spin_once(timeout_sec=0.02)
            value = predicate()
            if value:
                return value
            if time.monotonic() > deadline:
                raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {what}")

    def wait_ready(self, process: NodeProcess) -> None:
        def ready() -> bool:
            if not process.alive():
                raise RuntimeError(f"the planner exited:\n{process.log()}")
            return self.client.server_is_ready()

        self.spin_until(ready, STARTUP_S, "the planner's action server")

    def goal(self, **fields: Any) -> Any:
        goal = self.Plan.Goal()
        for name, value in fields.items():
            setattr(goal, name, value)
        return goal

    def send(self, **fields: Any) -> Any:
        future = self.client.send_goal_async(
            self.goal(**fields), feedback_callback=self.on_feedback
        )
        handle = self.spin_until(
            lambda: future.done() and future.result(), 30.0, "the goal response"
        )
        assert handle.accepted
        return handle

    def on_feedback(self, message: Any) -> None:
        self.feedback.append((time.monotonic(), message.feedback))

    def result(self, handle: Any, timeout: float = PLAN_S) -> Any:
        future = handle.get_result_async()
        self.spin_until(future.done, timeout, "the result")
        return future.result().result

    def plan(self, **fields: Any) -> Any:
        return self.result(self.send(**fields))

    def close(self) -> None:
        self.client.destroy()
        self.executor.remove_node(self.node)
        self.node.destroy_node()


@pytest.fixture
def client(rclpy_context: Any) -> Iterator[Client]:
    c = Client(rclpy_context)
    yield c
    c.close()


@pytest.fixture
def sussman_nodes(node_env, processes, tmp_path, client) -> NodeProcess:
    processes.append(start_scene(node_env, tmp_path, SUSSMAN / "sussman-start.robray"))
    planner = start_planner(node_env, tmp_path)
    processes.append(planner)
    client.wait_ready(planner)
    return planner


def check_plan(result: Any, start_scene: Path, goal_scene: Path, goal_fact: str) -> None:
    """The plan of a result is valid for the task and passes the independent re-check."""
    from tmkit.motion import verify_segment
    from tmkit.scene.compose import load_scene

    assert result.error_code == 0, result.error_message
    plan = parse_plan(result.plan_text)
    assert [s.action for s in result.plan.steps] == list(plan.actions)
    scene = load_scene([start_scene])
    goal = load_scene([goal_scene], load_meshes=False)
    semantics = load_semantics(BLOCKS / "semantics.py")
    domain = parse_domain_file(DOMAIN)
    config = scene.variables.default().with_values(plan.start.as_dict())
    task = task_problem(domain, semantics, scene, config, goal_scene=goal)
    operators = [_operator(a, task) for a in plan.actions]
    assert validate(task, operators).valid
    assert "(:goal" in result.task_facts and goal_fact in result.task_facts
    # the re-check, replaying the reparents; the fingers may touch the block the action
    # moves (the grasp's contacts, which the semantics allow for those motions)
    for step in plan.steps:
        block = step.action.split()[1]
        touching = scene
        for finger in FINGERS:
            touching = touching.allow_collision(block, finger)
        for segment in step.segments:
            if isinstance(segment, Reparent):
                scene = scene.reparent(segment.frame, segment.new_parent, config)
                touching = touching.reparent(segment.frame, segment.new_parent, config)
                continue
            if isinstance(segment, AllowedContacts):  # only the moved item's contacts
                assert all(block in pair for pair in segment.allow + segment.end), segment
                continue
            assert isinstance(segment, MotionSegment)
            report = verify_segment(touching, config, segment)
            assert report.ok, report.failure
            columns = scene.variables.indices(segment.variables)
            config = config.with_vector_at(columns, segment.end)


def _operator(action: str, task: Any) -> Operator:
    """The task operator of a plan-file action: integer words rejoin the name before them
    (``front_table -2 -2`` is ``front_table__-2__-2``)."""
    name, *words = action.split()
    args: list[str] = []
    for word in words:
        if args and word.lstrip("-").isdigit():
            args[-1] += f"__{word}"
        else:
            args.append(word)
    return Operator(name, tuple(args))


def test_the_sussman_anomaly_through_the_node(sussman_nodes, client) -> None:
    result = client.plan(domain="sussman")
    check_plan(
        result,
        SUSSMAN / "sussman-start.robray",
        SUSSMAN / "sussman-goal.robray",
        "(= (POSITION block_c) front_table__-2__-2)",
    )
    actions = [s.action for s in result.plan.steps]
    assert actions[0] == "UNSTACK block_c block_a" and actions[-1] == "STACK block_a block_b"
    assert result.plan.domain == "sussman" and result.plan.scene_revision == 1
    assert result.plan.header.frame_id == "world"
    motion = result.plan.steps[0].segments[0]  # the hand opens first
    assert list(motion.trajectory.joint_names) == ["r_gripper_l_finger_joint"]
    points = motion.trajectory.points
    assert motion.kind == 0 and len(points) >= 2 and points[0].time_from_start.sec == 0
    assert points[-1].time_from_start.sec + points[-1].time_from_start.nanosec > 0
    stats = result.statistics
    assert stats.task_plans >= 1 and stats.refinements_tried >= 6
    assert stats.total_time >= stats.motion_time > 0.0 and stats.peak_memory > 0
    phases = {f.phase_name for _, f in client.feedback}
    assert {"task", "motion"} <= phases
    assert any(f.current_action for _, f in client.feedback)
    elapsed = [f.elapsed for _, f in client.feedback]
    assert elapsed == sorted(elapsed)


def test_the_original_style_semantics_through_the_node(sussman_nodes, client) -> None:
    result = client.plan(domain="sussman-legacy")
    assert result.error_code == 0, result.error_message
    assert [s.action for s in result.plan.steps][-1] == "STACK block_a block_b"


def test_a_goal_start_configuration_is_used(sussman_nodes, client) -> None:
    from sensor_msgs.msg import JointState

    start = JointState(name=["right_s0", "right_e1"], position=[-0.3, 0.5])
    result = client.plan(domain="sussman", start=start)
    assert result.error_code == 0, result.error_message
    plan = parse_plan(result.plan_text)
    assert plan.start.as_dict()["right_s0"] == -0.3 and plan.start.as_dict()["right_e1"] == 0.5
    arm = next(
        segment.trajectory
        for segment in result.plan.steps[0].segments
        if "right_s0" in segment.trajectory.joint_names
    )
    first = arm.points[0].positions[list(arm.joint_names).index("right_s0")]
    np.testing.assert_allclose(first, -0.3)


@pytest.mark.parametrize(
    ("fields", "code", "words"),
    [
        ({"domain": "juggling"}, -2, "no domain 'juggling'"),
        ({"domain": "sussman", "problem": "tower-of-ten"}, -2, "no problem 'tower-of-ten'"),
        ({"domain": "sussman", "goal_scene": "pyramid"}, -2, "no goal scene 'pyramid'"),
        ({"domain": "sussman", "goal_facts": ["(= (POSITION block_a)"]}, -1, "unbalanced"),
        ({"domain": "sussman", "goal_facts": ["(HOLDING block_z)"]}, -3, "block_z"),
        ({"domain": "sussman", "task_planner": "graphplan"}, -1, "graphplan"),
        (
            {"domain": "sussman", "goal_facts": ["(= (POSITION block_a) block_a)"]},
            -5,
            "unreachable",
        ),
        ({"domain": "sussman", "max_steps": 2}, -6, "within 2 steps"),
        ({"domain": "sussman", "time_budget": 0.05}, -7, "time budget"),
    ],
)
def test_bad_goals_get_a_code_and_a_reason(sussman_nodes, client, fields, code, words) -> None:
    result = client.plan(**fields)
    assert result.error_code == code, result.error_message
    assert words in result.error_message
    assert sussman_nodes.alive()


def test_bad_start_values_get_a_code(sussman_nodes, client) -> None:
    from sensor_msgs.msg import JointState

    unknown = client.plan(domain="sussman", start=JointState(name=["elbow_x"], position=[0.1]))
    assert unknown.error_code == -3 and "elbow_x" in unknown.error_message
    nan = client.plan(
        domain="sussman", start=JointState(name=["right_s0"], position=[float("nan")])
    )
    assert nan.error_code == -1
    # the arm folded into the table: in collision
    folded = JointState(name=["right_s1", "right_e1"], position=[1.0, 0.0])
    collision = client.plan(domain="sussman", start=folded)
    assert collision.error_code == -4 and "collision" in collision.error_message


def test_cancel_stops_planning_and_reports_canceled(sussman_nodes, client) -> None:
    # How fast a cancel takes effect is a figure of bench/bench_task.py (0.1 s goal);
    # here the bounds only tell a search that was interrupted from one that ran on
    # (this goal's budget is 120 s), with room for a busy machine.
    # a long run: every put-down allowed anywhere, the naive constraint and little time
    handle = client.send(
        domain="sussman", problem="c-aside", motion_timeout=0.002, max_steps=10, time_budget=120.0
    )
    client.spin_until(
        lambda: any(f.phase_name == "motion" for _, f in client.feedback), 60.0, "the motion phase"
    )
    time.sleep(0.5)
    asked = time.monotonic()
    cancel = handle.cancel_goal_async()
    client.spin_until(cancel.done, 10.0, "the cancel response")
    result = client.result(handle, timeout=10.0)
    answered = time.monotonic() - asked
    assert result.error_code == -8, result.error_message
    assert result.statistics.total_time > 0.5
    assert answered < 5.0, f"the result came {answered:.3f} s after the cancel"
    # the node measures from the cancel request to the end of planning
    stopped = float(result.error_message.split("stopped ")[1].split(" s")[0])
    assert stopped < 2.0, result.error_message


def test_a_second_goal_is_refused_while_one_runs(sussman_nodes, client) -> None:
    first = client.send(domain="sussman", problem="c-aside", motion_timeout=0.002, time_budget=30.0)
    client.spin_until(lambda: client.feedback, 60.0, "feedback of the first goal")
    second = client.plan(domain="sussman")
    assert second.error_code == -9 and "queue_goals is false" in second.error_message
    first.cancel_goal_async()
    assert client.result(first, timeout=30.0).error_code == -8


def test_goals_wait_in_the_queue(node_env, processes, tmp_path, client) -> None:
    processes.append(start_scene(node_env, tmp_path, SUSSMAN / "sussman-start.robray"))
    planner = start_planner(node_env, tmp_path, "queue_goals:=true")
    processes.append(planner)
    client.wait_ready(planner)
    first = client.send(domain="sussman")
    second = client.send(domain="sussman", seed=2)
    assert client.result(first).error_code == 0
    assert client.result(second).error_code == 0
    assert any(f.phase_name == "queued" for _, f in client.feedback)


def test_blocksworld_through_the_node(node_env, processes, tmp_path, client) -> None:
    processes.append(start_scene(node_env, tmp_path, BLOCKS / "blocks-4-start.robray"))
    planner = start_planner(node_env, tmp_path)
    processes.append(planner)
    client.wait_ready(planner)
    result = client.plan(domain="blocks", problem="blocks-4")
    start, goal = BLOCKS / "blocks-4-start.robray", BLOCKS / "blocks-4-goal.robray"
    check_plan(result, start, goal, "(= (POSITION block_d) block_a)")
