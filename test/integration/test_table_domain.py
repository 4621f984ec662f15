"""The table-setting domain served by the real planner node (with the scene node), called
from this process with a real action client: the plan of `table` is valid for the task,
passes the independent collision re-check, and leaves each glass and bowl at its
setting, where the goal scene puts it."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
import test_planner_node as planner_tests
from support.ros import REPO_ROOT, NodeProcess

from tmkit.motion import verify_segment
from tmkit.plan import parse_plan
from tmkit.plan.model import AllowedContacts, MotionSegment, Reparent
from tmkit.scene.compose import load_scene
from tmkit.semantics import load_semantics, task_problem
from tmkit.task import validate
from tmkit.task.domain_parser import parse_domain_file
from tmkit.task.plans import Operator

pytestmark = pytest.mark.integration

TABLE = REPO_ROOT / "config" / "domains" / "table"
START = TABLE / "table-start.robray"
GOAL = TABLE / "table-goal.robray"
GOAL_SPOTS = {
    "glass_a": "left_setting_glass",
    "bowl_a": "left_setting_bowl",
    "glass_b": "right_setting_glass",
    "bowl_b": "right_setting_bowl",
}
FINGERS = {
    "left": tuple(f"l_gripper_{s}_finger{t}" for s in "lr" for t in ("", "_tip")),
    "right": tuple(f"r_gripper_{s}_finger{t}" for s in "lr" for t in ("", "_tip")),
}
RELEASE_CLEARANCE = 0.002  # m: the semantics release an item this far above its spot


@pytest.fixture
def client(rclpy_context: Any) -> Iterator[Any]:
    c = planner_tests.Client(rclpy_context)
    yield c
    c.close()


@pytest.fixture
def table_nodes(node_env, processes, tmp_path, client) -> NodeProcess:
    processes.append(planner_tests.start_scene(node_env, tmp_path, START))
    planner = planner_tests.start_planner(node_env, tmp_path)
    processes.append(planner)
    client.wait_ready(planner)
    return planner


def test_the_table_is_set_through_the_node(table_nodes, client) -> None:
    result = client.plan(domain="table")
    assert result.error_code == 0, result.error_message
    plan = parse_plan(result.plan_text)
    actions = [s.action for s in result.plan.steps]
    assert actions == list(plan.actions) and len(actions) == 8
    assert {a.split()[2] for a in actions} == set(GOAL_SPOTS)
    assert "(:goal" in result.task_facts and "(AT glass_b right_setting_glass)" in result.task_facts

    scene = load_scene([START])
    semantics = load_semantics(TABLE / "semantics.py")
    domain = parse_domain_file(TABLE / "domain.pddl")
    config = scene.variables.default().with_values(plan.start.as_dict())
    goal = load_scene([GOAL], load_meshes=False)
    task = task_problem(domain, semantics, scene, config, goal_scene=goal)
    assert validate(task, [Operator(a.split()[0], tuple(a.split()[1:])) for a in actions]).valid

    # the re-check, replaying the reparents; the fingers of the arm that acts may touch
    # the item it moves (from its grasp to its release, as the semantics allow)
    for step in plan.steps:
        _, arm, item, _ = step.action.split()
        parts = (item, *scene.descendants(item))
        touching = scene
        for part in parts:
            for finger in FINGERS[arm]:
                touching = touching.allow_collision(part, finger)
        for segment in step.segments:
            if isinstance(segment, Reparent):
                scene = scene.reparent(segment.frame, segment.new_parent, config)
                touching = touching.reparent(segment.frame, segment.new_parent, config)
                continue
            if isinstance(segment, AllowedContacts):  # only the moved item's contacts
                assert all(set(pair) & set(parts) for pair in segment.allow + segment.end), segment
                continue
            assert isinstance(segment, MotionSegment)
            report = verify_segment(touching, config, segment)
            assert report.ok, (step.action, report.failure)
            columns = scene.variables.indices(segment.variables)
            config = config.with_vector_at(columns, segment.end)

    # where the plan leaves each item: on its setting's spot, as the goal scene has it
    goal_config = goal.variables.default()
    for item, spot in GOAL_SPOTS.items():
        assert scene[item].parent == spot
        T_final = scene.T_world(item, config)
        T_goal = goal.T_world(item, goal_config)
        # the goal scene stands items 1 mm above their spots, the release 2 mm
        offset = T_final[:3, 3] - T_goal[:3, 3]
        np.testing.assert_allclose(offset[:2], 0.0, atol=1e-3)
        assert abs(offset[2] - (RELEASE_CLEARANCE - 0.001)) < 1e-3
        assert T_final[2, 2] > 0.9999  # upright
    stats = result.statistics
    assert stats.task_plans >= 1 and stats.refinements_tried >= 8
    assert stats.total_time >= stats.motion_time > 0.0
