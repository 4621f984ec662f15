"""Plan verification catches each way a refined plan can be wrong, naming the operator:
actions out of order (the task validator), a motion through an obstacle (the 1 cm
re-check), a waypoint past a joint limit, a missing reparent (the replayed scene
differs), a gap between motions, a start outside the limits; a correct plan passes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_tmp_fixtures import arm_at, cell_position, problem

from tmkit.motion import MotionPlanner, MotionSettings
from tmkit.plan.model import MotionSegment, Reparent
from tmkit.semantics import RefinementContext, task_problem
from tmkit.task import PlannerOptions, planner_named
from tmkit.tmp.cache import RefinementCache
from tmkit.tmp.refine import PlanRefiner, RefinedStep
from tmkit.tmp.statistics import Counters
from tmkit.tmp.verify import verify_refined

START = {"a": (-1, -1), "c": "a", "b": (0, 0)}
GOAL = {"c": (1, 2), "b": "c", "a": "b"}


@pytest.fixture(scope="module")
def refined():
    tmp = problem(START, GOAL, stubs=[(1, -1)])
    task = task_problem(
        tmp.domain, tmp.semantics, tmp.start_scene, tmp.start_config, goal_scene=tmp.goal_scene
    )
    session = planner_named("smt").start(task, PlannerOptions(max_steps=6))
    plan = session.next_plan().plan
    session.close()
    context = RefinementContext(MotionPlanner(), MotionSettings(verify=False, timeout=10.0))
    refiner = PlanRefiner(
        task,
        tmp.semantics,
        tmp.start_scene,
        tmp.start_config,
        context,
        RefinementCache(),
        Counters(),
        lambda operator, index: None,
    )
    steps = refiner.refine(plan)
    assert isinstance(steps, tuple), steps
    return tmp, task, steps


def verify(refined, steps, config=None):
    tmp, task, _ = refined
    start = config if config is not None else tmp.start_config
    return verify_refined(task, tmp.start_scene, start, steps)


def with_motion(step: RefinedStep, k: int, segment: MotionSegment) -> RefinedStep:
    """``step`` with its ``k``-th motion replaced by ``segment``."""
    records = list(step.fragment.records)
    motions = [i for i, r in enumerate(records) if isinstance(r.segment, MotionSegment)]
    i = motions[k]
    records[i] = dataclasses.replace(records[i], segment=segment)
    fragment = dataclasses.replace(step.fragment, records=tuple(records))
    return dataclasses.replace(step, fragment=fragment)


def test_a_refined_plan_passes(refined) -> None:
    report = verify(refined, refined[2])
    assert report.ok, report.message
    assert report.task.valid and report.segments == sum(len(s.fragment.motions) for s in refined[2])
    assert report.checks > report.segments and 0.0 < report.largest_step <= 0.01 + 1e-9


def test_actions_out_of_order_fail_the_task_validator(refined) -> None:
    steps = list(refined[2])
    steps[0], steps[1] = steps[1], steps[0]
    report = verify(refined, steps)
    assert not report.ok and report.failed_step == 0
    assert report.message.startswith("task:")


def test_a_motion_through_an_obstacle_fails_the_re_check(refined) -> None:
    steps = list(refined[2])
    segment = steps[1].fragment.motions[0]  # PUT-DOWN c: the free motion
    variables = segment.variables
    # a detour through the stub at cell (1, -1): lift 0, arm stretched to (0.55, -0.1)
    through = np.array(segment.waypoints[0])
    index = {n: i for i, n in enumerate(variables)}
    for name, value in {"lift": 0.0, **arm_at(*cell_position(1, -1))}.items():
        through[index[name]] = value
    waypoints = np.vstack([segment.waypoints[0], through, segment.waypoints[1:]])
    steps[1] = with_motion(steps[1], 0, MotionSegment(variables, waypoints))
    report = verify(refined, steps)
    assert not report.ok and report.failed_step == 1
    assert "motion re-check" in report.message and "collision" in report.message


def test_a_waypoint_past_a_joint_limit_fails(refined) -> None:
    steps = list(refined[2])
    segment = steps[2].fragment.motions[0]
    waypoints = np.array(segment.waypoints)
    middle = (waypoints[0] + waypoints[-1]) / 2
    middle[segment.variables.index("lift")] = 0.9  # the lift stops at 0.45 m
    waypoints = np.vstack([waypoints[:1], middle, waypoints[1:]])
    steps[2] = with_motion(steps[2], 0, MotionSegment(segment.variables, waypoints))
    report = verify(refined, steps)
    assert not report.ok and report.failed_step == 2 and "joint limits" in report.message


def test_a_missing_reparent_is_found_by_the_replay(refined) -> None:
    steps = list(refined[2])
    fragment = steps[0].fragment
    records = tuple(r for r in fragment.records if not isinstance(r.segment, Reparent))
    steps[0] = dataclasses.replace(
        steps[0], fragment=dataclasses.replace(fragment, records=records)
    )
    report = verify(refined, steps)
    assert not report.ok and report.failed_step == 0
    assert "replayed from the start differs" in report.message


def test_a_gap_between_motions_is_a_discontinuity(refined) -> None:
    steps = list(refined[2])
    fragment = steps[3].fragment
    records = fragment.records[1:]  # drop the first motion of STACK b c
    steps[3] = dataclasses.replace(
        steps[3], fragment=dataclasses.replace(fragment, records=records)
    )
    report = verify(refined, steps)
    assert not report.ok and report.failed_step == 3 and "starts" in report.message


def test_a_start_outside_the_limits_fails(refined) -> None:
    tmp = refined[0]
    outside = tmp.start_config.with_values({"lift": -0.5})
    report = verify(refined, refined[2], config=outside)
    assert not report.ok and "outside the joint limits" in report.message
