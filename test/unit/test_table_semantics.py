"""The table-setting domain's semantics (config/domains/table/semantics.py): the facts of
its start and goal scenes, the spots and what fits where, which arm reaches which spot
(each its own side, every item's start and goal reachable by one arm), the grasps (every
gripped part fits the fingers, and an open hand at a grasp touches nothing of the item),
the rest heights, the collision constraint, and a task plan of the eight moves."""

from __future__ import annotations

import importlib.util
import math
from functools import cache
from pathlib import Path
from types import ModuleType

import pytest

from tmkit.motion import MotionPlanner, MotionPlanningError
from tmkit.scene.collision import CollisionChecker
from tmkit.scene.compose import load_scene
from tmkit.scene.graph import SceneGraph
from tmkit.semantics import OperatorCall, SemanticsError, load_semantics, task_problem
from tmkit.task import PlannerOptions, planner_named, validate
from tmkit.task.domain_parser import parse_domain_file

TABLE = Path(__file__).resolve().parents[2] / "config" / "domains" / "table"
ITEMS = ("glass_a", "bowl_a", "glass_b", "bowl_b")
SHELF_SLOTS = {f"{side}_shelf_slot_{i}" for side in ("left", "right") for i in (0, 1)}
SETTING_SPOTS = {f"{side}_setting_{k}" for side in ("left", "right") for k in ("glass", "bowl")}
GOAL = {
    "glass_a": "left_setting_glass",
    "bowl_a": "left_setting_bowl",
    "glass_b": "right_setting_glass",
    "bowl_b": "right_setting_bowl",
}


@cache
def module() -> ModuleType:
    spec = importlib.util.spec_from_file_location("table_semantics", TABLE / "semantics.py")
    assert spec is not None and spec.loader is not None
    loaded = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(loaded)
    return loaded


@cache
def semantics():
    return load_semantics(TABLE / "semantics.py")


@cache
def scene(name: str, meshes: bool = False) -> SceneGraph:
    return load_scene([TABLE / f"table-{name}.robray"], load_meshes=meshes)


def facts(name: str) -> list[list[str]]:
    s = scene(name)
    return semantics().scene_state(s, s.variables.default())


def test_the_objects_are_typed() -> None:
    groups = {g[0]: set(g[1:]) for g in semantics().objects(scene("start"))}
    assert groups == {
        "ARM": {"left", "right"},
        "GLASS": {"glass_a", "glass_b"},
        "BOWL": {"bowl_a", "bowl_b"},
        "LOCATION": SHELF_SLOTS | SETTING_SPOTS,
    }


def test_the_start_scene_has_everything_on_the_shelves() -> None:
    state = facts("start")
    at = {f[1]: f[2] for f in state if f[0] == "AT"}
    assert set(at) == set(ITEMS) and set(at.values()) == SHELF_SLOTS
    assert all(at[i].startswith("left_") for i in ("glass_a", "bowl_a"))
    assert all(at[i].startswith("right_") for i in ("glass_b", "bowl_b"))
    assert {f[1] for f in state if f[0] == "CLEAR"} == SETTING_SPOTS
    assert ["HANDEMPTY", "left"] in state and ["HANDEMPTY", "right"] in state
    assert not [f for f in state if f[0] == "HOLDING"]


def test_the_goal_puts_each_item_at_its_setting() -> None:
    g = scene("goal")
    goal = semantics().goal_state(g, g.variables.default())
    assert sorted(goal) == sorted(["AT", item, spot] for item, spot in GOAL.items())
    assert {f[1] for f in facts("goal") if f[0] == "CLEAR"} == SHELF_SLOTS


@pytest.mark.parametrize("name", ["start", "goal"])
def test_each_arm_reaches_the_spots_of_its_own_side(name: str) -> None:
    reaches = {(f[1], f[2]) for f in facts(name) if f[0] == "REACHES"}
    for spot in SHELF_SLOTS | SETTING_SPOTS:
        arms = {arm for arm, s in reaches if s == spot}
        assert arms == {spot.split("_")[0]}, spot  # exactly the arm of its side
    s = scene(name)
    m = module()
    for arm in ("left", "right"):
        shoulder = s.T_world(m.HANDS[arm].shoulder, s.variables.default())[:3, 3]
        for spot in SHELF_SLOTS | SETTING_SPOTS:
            point = s.T_world(spot, s.variables.default())[:3, 3]
            far = math.hypot(*(point - shoulder)[:2]) > m.REACH
            assert not (far and (arm, spot) in reaches)


def test_every_item_starts_and_ends_where_one_arm_reaches() -> None:
    start = {f[1]: f[2] for f in facts("start") if f[0] == "AT"}
    reaches = {(f[1], f[2]) for f in facts("start") if f[0] == "REACHES"}
    for item, spot in GOAL.items():
        assert any(
            (arm, start[item]) in reaches and (arm, spot) in reaches for arm in ("left", "right")
        )


def test_what_fits_where() -> None:
    fits = {(f[1], f[2]) for f in facts("start") if f[0] == "FITS"}
    for item in ITEMS:
        kind = "glass" if item.startswith("glass") else "bowl"
        allowed = {s for s in SHELF_SLOTS | SETTING_SPOTS if s in SHELF_SLOTS or s.endswith(kind)}
        assert {s for i, s in fits if i == item} == allowed


def test_a_held_item_is_held_and_its_hand_is_not_empty() -> None:
    s = scene("start")
    q = s.variables.default()
    held = s.reparent("glass_b", module().HANDS["right"].arm.tip, q)
    state = semantics().scene_state(held, q)
    assert ["HOLDING", "right", "glass_b"] in state
    assert ["HANDEMPTY", "right"] not in state and ["HANDEMPTY", "left"] in state
    assert ["CLEAR", "right_shelf_slot_0"] in state
    assert not [f for f in state if f[0] == "AT" and f[1] == "glass_b"]


def test_an_item_off_the_spots_is_a_clear_error() -> None:
    s = scene("start")
    q = s.variables.default()
    moved = s.reparent("glass_a", "dining_table", q)
    with pytest.raises(SemanticsError, match=r"glass_a.*dining_table.*not a spot"):
        semantics().scene_state(moved, q)


def test_rest_heights_come_from_the_geometry() -> None:
    m, s = module(), scene("start")
    assert m.rest_height(s, "glass_a") == pytest.approx(0.05)
    assert m.rest_height(s, "bowl_a") == pytest.approx(0.004)
    for item in ITEMS:  # each stands 1 mm above its spot in the start scene
        z = s.T_relative(m.position(s, item), item, s.variables.default())[2, 3]
        assert z == pytest.approx(m.rest_height(s, item) + 0.001)


def test_every_grip_fits_between_the_fingers() -> None:
    m, s = module(), scene("start")
    for item in ITEMS:
        grips = m.grips(s, item)
        count = sum(len(yaws) for _, yaws in grips)
        # a square glass across either pair of faces; a bowl's four walls, each two ways
        assert count == (4 if item.startswith("glass") else 8), item
        bottom = s.T_world(item, s.variables.default())[2, 3] - m.rest_height(s, item)
        top = bottom + (0.10 if item.startswith("glass") else 0.06)  # items.robray's sizes
        for point, _ in grips:  # the fingertips' centre GRIP_DEPTH below the rim
            assert point[2] == pytest.approx(top - m.GRIP_DEPTH)
    for frame in s.frames():
        for g in frame.collision_geometry:
            if g.isa("grip"):
                narrow = min(g.shape.dimension[:2])
                assert narrow <= m.MAX_GRIP < 0.048  # the fingertips open to 4.8 cm


@pytest.mark.parametrize(
    ("arm", "item"), [("left", "glass_a"), ("left", "bowl_a"), ("right", "bowl_b")]
)
def test_an_open_hand_at_a_grasp_touches_nothing_of_the_item(arm: str, item: str) -> None:
    m, s = module(), scene("start")
    hand = m.HANDS[arm]
    q = s.variables.default().with_values({hand.finger: s.variables[hand.finger].upper})
    planner = MotionPlanner()
    checker = CollisionChecker(s)
    parts = set(m.parts(s, item))
    tried = 0
    for point, yaws in m.grips(s, item):
        for yaw in yaws[:1]:
            pose = m.top_down(point, yaw)
            try:  # IK keeps only collision-free solutions: the fingers clear the item
                solved = planner.solve_ik(s, q, hand.arm.root, hand.arm.tip, pose)[0]
            except MotionPlanningError as error:
                pytest.fail(f"no open-hand grasp of {item} at yaw {yaw:.2f}: {error.message}")
            pairs = checker.colliding_pairs(solved)
            assert not [p for p in pairs if parts & set(p)], (item, yaw, pairs)
            tried += 1
    assert tried >= 1


def test_the_collision_constraint_names_where_the_others_stand() -> None:
    s = scene("start")
    op = OperatorCall("PICK", ("left", "glass_a", "left_shelf_slot_0"))
    constraint = semantics().collision_constraint(
        s, op, ("bowl_a_wall_nx", "glass_a", "left_upper_forearm", "left_shelf")
    )
    assert constraint == [["AT", "bowl_a", "left_shelf_slot_1"]]
    assert semantics().collision_constraint(s, op, ("dining_table",)) == []


def test_the_task_has_a_plan_of_the_eight_moves() -> None:
    domain = parse_domain_file(TABLE / "domain.pddl")
    start = scene("start")
    task = task_problem(
        domain, semantics(), start, start.variables.default(), goal_scene=scene("goal")
    )
    session = planner_named("smt").start(task, PlannerOptions(max_steps=12))
    try:
        result = session.next_plan(time_budget=60.0)
    finally:
        session.close()
    assert result.found, result.message
    assert result.plan is not None
    ops = [step.operator for step in result.plan.steps]
    assert len(ops) == 8 and validate(task, ops).valid
    for op in ops:  # each arm works on its own side
        assert all(
            not a.startswith(("left_", "right_")) or a.startswith(op.args[0]) for a in op.args[1:]
        )
