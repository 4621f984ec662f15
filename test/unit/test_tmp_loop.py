"""The task–motion loop on the SCARA world, with real task and motion planners: plans
are valid, verified and repeatable; failed operators are forbidden and alternatives
found under each constraint mode; when the horizon grows failed operators are retried
with more time; every way a run ends is its own outcome; cancel and the time budget
stop a run promptly; progress is reported; semantics bugs surface."""

from __future__ import annotations

import dataclasses
import threading
import time

import numpy as np
import pytest
from test_tmp_fixtures import all_cells, arm_at, cell_position, make_semantics, problem

from tmkit.plan import format_plan, parse_plan
from tmkit.plan.model import AllowedContacts, MotionSegment, Reparent
from tmkit.semantics import SemanticsError
from tmkit.task import validate
from tmkit.task.plans import Operator
from tmkit.tmp import ConstraintMode, Outcome, Phase, Progress, TmpOptions, plan

START = {"a": (-1, -1), "c": "a", "b": (0, 0)}
GOAL = {"c": (1, 2), "b": "c", "a": "b"}
POSTS = [(0.55, 0.25)]
#: Cells where c could be put down without a stub: few, so most choices fail.
FREE = {(-1, -1), (0, 0), (2, 0), (-2, 2), (1, -2)}
STUBS = [c for c in all_cells() if c not in FREE]
C_ASIDE = ["(= (POSITION a) b)"]  # c must go somewhere first: a free choice of cell


def check_plan(result, tmp) -> None:
    """What every returned plan satisfies, checked on its own terms."""
    assert result.outcome is Outcome.SUCCESS and result.plan is not None
    plan_value, task_plan = result.plan, result.task_plan
    operators = [Operator(s.operator.name, s.operator.args) for s in task_plan.steps]
    assert validate(result.problem, operators).valid
    assert len(plan_value.actions) == len(operators)
    assert plan_value.start is not None
    assert plan_value.start.variables == tmp.start_scene.variables.names
    # the motions join up from the start, within the limits, and one block at a time is held
    position = dict(zip(plan_value.start.variables, plan_value.start.values, strict=True))
    table = tmp.start_scene.variables
    held: set[str] = set()
    allowed = set(tmp.start_scene.allowed_collisions)
    for step in plan_value.steps:
        for segment in step.segments:
            if isinstance(segment, AllowedContacts):
                assert not set(segment.allow) & allowed  # only new pairs are allowed
                assert set(segment.end) <= allowed  # only allowed pairs end
                allowed = set(segment.applied_to(frozenset(allowed)))
                continue
            if isinstance(segment, Reparent):
                if segment.new_parent == "hand":
                    assert not held
                    held.add(segment.frame)
                else:
                    held.discard(segment.frame)
                continue
            assert isinstance(segment, MotionSegment) and segment.times is not None
            start = np.array([position[n] for n in segment.variables])
            np.testing.assert_allclose(segment.start, start, atol=1e-9)
            columns = table.indices(segment.variables)
            assert np.all(segment.waypoints >= table.lower[columns] - 1e-9)
            assert np.all(segment.waypoints <= table.upper[columns] + 1e-9)
            position.update(zip(segment.variables, segment.end, strict=True))
    # every contact a grasp allowed has ended with the plan
    assert allowed == set(tmp.start_scene.allowed_collisions)
    # the plan file round-trips
    again = parse_plan(format_plan(plan_value))
    assert again.actions == plan_value.actions
    assert again.contact_changes() == plan_value.contact_changes()
    assert [m.variables for m in again.motions()] == [m.variables for m in plan_value.motions()]


def test_a_plan_is_found_verified_and_valid() -> None:
    tmp = problem(START, GOAL, POSTS)
    result = plan(tmp, TmpOptions(motion_timeout=10.0))
    check_plan(result, tmp)
    assert result.plan.actions == (
        "UNSTACK c a",
        "PUT-DOWN c table 1 2",
        "PICK-UP b table 0 0",
        "STACK b c",
        "PICK-UP a table -1 -1",
        "STACK a b",
    )
    stats = result.statistics
    # (a motion may fail for want of time on a loaded machine: then another plan is tried)
    assert stats.task_plans == stats.refinements_failed + stats.verification_failures + 1
    assert stats.constraints == stats.task_plans - 1
    assert stats.refinements_tried >= 6 - stats.cache_hits
    assert stats.verify_time > 0.0 and stats.task_time > 0.0 and stats.motion_time > 0.0
    assert stats.ground_actions > 0 and stats.peak_memory > 0
    names = [s.name for s in stats.stages.stages]
    assert names[:5] == ["setup", "facts", "ground", "loop", "verify"]
    assert any(n.startswith("task:") for n in names)


def test_runs_repeat_with_the_seed() -> None:
    tmp = problem(START, GOAL, POSTS)
    first = plan(tmp, TmpOptions(seed=7)).plan
    second = plan(tmp, TmpOptions(seed=7)).plan
    assert first is not None and second is not None
    assert format_plan(first) == format_plan(second)


def test_failed_operators_are_forbidden_and_alternatives_found() -> None:
    stubs = [c for c in STUBS if c[0] <= 0]  # every free cell of columns -2 to 0 but one
    tmp = problem(START, C_ASIDE, stubs=stubs)
    result = plan(tmp, TmpOptions(motion_timeout=1.0))
    check_plan(result, tmp)
    stats = result.statistics
    assert stats.refinements_failed >= 1
    assert stats.constraints == stats.refinements_failed + stats.verification_failures
    assert stats.cache_hits >= 1  # UNSTACK c a is refined once, then reused
    assert stats.task_plans == stats.refinements_failed + 1
    for action in result.plan.actions:
        if action.startswith("PUT-DOWN"):
            i, j = (int(v) for v in action.split()[-2:])
            assert (i, j) not in stubs
    assert all("stub_" in f or "cannot" in f or "motion" in f for f in result.failures)


@pytest.mark.parametrize(
    "mode",
    [
        ConstraintMode.INFORMED,
        ConstraintMode.COLLISION,
        # the naive constraint forbids the plans one at a time: a long run
        pytest.param(ConstraintMode.PLAN, marks=pytest.mark.slow),
    ],
)
def test_every_constraint_mode_finds_a_plan_after_failures(mode: ConstraintMode) -> None:
    tmp = problem(START, GOAL, POSTS)  # the first motions get too little time
    options = TmpOptions(
        constraint=mode, motion_timeout=0.002, motion_timeout_growth=20.0, max_steps=8
    )
    result = plan(tmp, options)
    check_plan(result, tmp)
    assert result.statistics.refinements_failed >= 1


def test_the_collision_constraint_generalizes_failures() -> None:
    tmp = problem(START, C_ASIDE, stubs=[(0, 1)])  # the cell the task planner likes first
    informed = plan(tmp, TmpOptions(constraint=ConstraintMode.INFORMED))
    collision = plan(tmp, TmpOptions(constraint=ConstraintMode.COLLISION))
    check_plan(informed, tmp)
    check_plan(collision, tmp)
    # the stub is no block: the failed PUT-DOWN is forbidden in every state at once
    assert collision.statistics.refinements_failed == 1
    assert informed.statistics.refinements_failed >= collision.statistics.refinements_failed


def test_failed_operators_are_retried_with_more_time_as_the_horizon_grows() -> None:
    tmp = problem(START, GOAL, POSTS)
    options = TmpOptions(motion_timeout=0.002, motion_timeout_growth=20.0, max_steps=8)
    result = plan(tmp, options)
    check_plan(result, tmp)
    stats = result.statistics
    assert stats.refinements_failed >= 1
    assert stats.motion_timeout > options.motion_timeout  # it grew with the horizon
    assert stats.horizon > 3  # the horizon a plan first appears at
    failed = {f.split(":")[0] for f in result.failures}
    assert failed & set(result.plan.actions) or any(
        f.replace("__", " ") in result.plan.actions for f in failed
    )


def test_a_task_without_a_plan_within_the_steps() -> None:
    result = plan(problem(START, GOAL, POSTS), TmpOptions(max_steps=1))
    assert result.outcome is Outcome.NO_PLAN_WITHIN_STEPS
    assert "no plan within 1 steps" in result.message
    assert result.problem is not None and result.plan is None


def test_an_unreachable_goal() -> None:
    result = plan(problem(START, ["(= (POSITION a) a)"]), TmpOptions())
    assert result.outcome is Outcome.UNREACHABLE_GOAL


def test_an_invalid_start() -> None:
    # the finger stands in block a (and c above it)
    inside_a = arm_at(*cell_position(-1, -1))
    in_collision = plan(problem(START, GOAL, lift=0.0, **inside_a), TmpOptions())
    assert in_collision.outcome is Outcome.INVALID_START
    assert "collision" in in_collision.message and "finger" in in_collision.message
    outside = plan(problem(START, GOAL, lift=0.9), TmpOptions())
    assert outside.outcome is Outcome.INVALID_START
    assert "lift = 0.9" in outside.message


def test_the_time_budget_ends_a_run() -> None:
    tmp = problem(START, C_ASIDE, stubs=STUBS)
    began = time.monotonic()
    result = plan(tmp, TmpOptions(constraint=ConstraintMode.PLAN, time_budget=0.8))
    assert result.outcome is Outcome.TIMED_OUT
    assert time.monotonic() - began < 0.8 + 1.0
    assert "time budget" in result.message


def test_cancel_stops_a_run() -> None:
    # The latency itself is a figure of bench/bench_task.py; this bound only tells an
    # interrupted run from one that goes on (it has no budget), on a busy machine too.
    from tmkit.motion import CancelToken

    tmp = problem(START, C_ASIDE, stubs=STUBS)
    token = CancelToken()
    reports: list[Progress] = []
    box: dict[str, object] = {}

    def work() -> None:
        box["result"] = plan(
            tmp, TmpOptions(constraint=ConstraintMode.PLAN), cancel=token, progress=reports.append
        )

    worker = threading.Thread(target=work)
    worker.start()
    deadline = time.monotonic() + 30.0
    while not any(r.phase is Phase.MOTION for r in reports) and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.3)
    cancelled = time.monotonic()
    token.cancel()
    worker.join(5.0)
    stopped = time.monotonic() - cancelled
    assert not worker.is_alive()
    assert box["result"].outcome is Outcome.CANCELED  # type: ignore[attr-defined]
    assert stopped < 2.0, f"stopped {stopped:.3f} s after the cancel"


def test_progress_is_reported_in_order() -> None:
    reports: list[Progress] = []
    result = plan(problem(START, GOAL, POSTS), TmpOptions(), progress=reports.append)
    assert result.found
    phases = [r.phase for r in reports]
    assert phases[0] is Phase.SETUP and phases[-1] is Phase.VERIFY
    assert Phase.TASK in phases and Phase.MOTION in phases
    elapsed = [r.elapsed for r in reports]
    assert elapsed == sorted(elapsed)
    refined = [r.refined for r in reports]
    assert refined == sorted(refined)
    actions = [r.action for r in reports if r.phase is Phase.MOTION]
    assert actions[0] == "UNSTACK c a" and len(actions) == 6
    assert "refined" in reports[-1].line()


def test_the_fast_downward_planner_inside_the_loop() -> None:
    tmp = problem(START, GOAL, POSTS)
    result = plan(tmp, TmpOptions(task_planner="fast-downward"))
    check_plan(result, tmp)


def test_a_bug_in_a_refinement_is_raised_not_retried() -> None:
    semantics = make_semantics()

    def broken(scene, config, op):
        return 1 / 0

    semantics.refine("UNSTACK")(broken)
    tmp = problem(START, GOAL, POSTS, semantics=semantics.freeze("broken.py"))
    with pytest.raises(SemanticsError, match="ZeroDivisionError"):
        plan(tmp, TmpOptions())


def test_a_refinement_that_misses_its_task_state_fails() -> None:
    semantics = make_semantics()
    put_down = semantics.refiners["put-down"]

    def off_by_one(scene, config, op):
        surface, i, j = op.parts(2)
        shifted = dataclasses.replace(op, args=(op[1], f"{surface}__{i + 1}__{j}"))
        return put_down(scene, config, shifted)

    semantics.refine("PUT-DOWN")(off_by_one)
    tmp = problem(
        {"a": (0, 0), "b": "a"},
        ["(= (POSITION b) table__-1__1)"],
        semantics=semantics.freeze("shifted.py"),
    )
    result = plan(tmp, TmpOptions(max_steps=2))
    assert result.outcome is Outcome.NO_PLAN_WITHIN_STEPS
    assert result.statistics.refinements_failed >= 1
    assert "ends in another task state" in result.message
    assert "(POSITION b) should be table__-1__1, is table__0__1" in result.message


def test_a_start_just_outside_the_limits_is_planned_from_inside_them() -> None:
    tmp = problem(START, GOAL, POSTS)
    table = tmp.start_scene.variables
    k = table.index_of("lift")
    vector = tmp.start_config.vector.copy()
    vector[k] = table.upper[k] + 1e-3  # a measured start: within the tolerance, not the limits
    outside = dataclasses.replace(tmp, start_config=table.configuration(vector))
    result = plan(outside, TmpOptions(motion_timeout=10.0))
    check_plan(result, outside)
    assert result.plan is not None and result.plan.start is not None
    assert result.plan.start.values[k] == table.upper[k]
