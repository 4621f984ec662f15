"""The constraint of a motion failure, by mode: the operator in its complete state
(informed), the whole plan (naive), or the operator where the colliding blocks are
(collision: every state when no block collided), falling back to informed when the
semantics decline or name a state the operator was not in; and refined scenes are
compared with the task state the plan expects."""

from __future__ import annotations

import pytest
from test_tmp_fixtures import SEMANTICS, make_semantics, problem

from tmkit.semantics import RefinementError, SemanticsError, task_problem
from tmkit.task import ForbidOperator, ForbidPlan, PlannerOptions, planner_named
from tmkit.task.constraints import AtomLiteral, ValueLiteral
from tmkit.tmp import ConstraintMode
from tmkit.tmp.constraints import failure_constraint, literal_holds
from tmkit.tmp.refine import state_mismatch

START = {"a": (-1, -1), "c": "a", "b": (0, 0)}


@pytest.fixture(scope="module")
def planned():
    tmp = problem(START, ["(= (POSITION a) b)"])
    task = task_problem(
        tmp.domain,
        tmp.semantics,
        tmp.start_scene,
        tmp.start_config,
        goal_facts=tmp.goal_facts,
    )
    session = planner_named("smt").start(task, PlannerOptions(max_steps=4))
    plan = session.next_plan().plan
    session.close()
    assert [op.name for op in plan.operators][:2] == ["UNSTACK", "PUT-DOWN"]
    return tmp, task, plan


def choose(planned, mode, frames=(), semantics=SEMANTICS, index=1):
    tmp, task, plan = planned
    failure = RefinementError("no motion", colliding_frames=frames)
    return failure_constraint(mode, task, semantics, plan, index, failure, tmp.start_scene)


def test_informed_forbids_the_operator_in_its_complete_state(planned) -> None:
    chosen = choose(planned, ConstraintMode.INFORMED)
    assert isinstance(chosen.constraint, ForbidOperator)
    assert chosen.constraint.operator == planned[2].steps[1].operator
    assert len(chosen.constraint.state) > 10  # every changing fact
    assert chosen.mode is ConstraintMode.INFORMED


def test_plan_forbids_the_whole_plan(planned) -> None:
    chosen = choose(planned, ConstraintMode.PLAN)
    assert chosen.constraint == ForbidPlan(planned[2].operators)


def test_collision_forbids_the_operator_where_the_colliding_blocks_are(planned) -> None:
    chosen = choose(planned, ConstraintMode.COLLISION, frames=(("c", "b"), ("c", "finger")))
    assert chosen.mode is ConstraintMode.COLLISION
    assert chosen.constraint.state == (ValueLiteral(("position", "b"), "table__0__0"),)


def test_collision_with_no_block_forbids_the_operator_everywhere(planned) -> None:
    chosen = choose(planned, ConstraintMode.COLLISION, frames=(("c", "stub_1_1"),))
    assert chosen.constraint.state == ()
    assert "every state" in chosen.description


def test_collision_falls_back_to_informed(planned) -> None:
    declining = make_semantics()
    declining.collision_constraint(lambda scene, op, frames: None)
    chosen = choose(planned, ConstraintMode.COLLISION, semantics=declining.freeze("d.py"))
    assert chosen.mode is ConstraintMode.INFORMED
    elsewhere = make_semantics()  # a state the operator did not fail in
    elsewhere.collision_constraint(lambda scene, op, frames: [["=", ["POSITION", "c"], "a"]])
    chosen = choose(planned, ConstraintMode.COLLISION, semantics=elsewhere.freeze("e.py"))
    assert chosen.mode is ConstraintMode.INFORMED
    wrong = make_semantics()
    wrong.collision_constraint(lambda scene, op, frames: [["CLAER", "a"]])
    with pytest.raises(SemanticsError, match="collision_constraint gave invalid facts"):
        choose(planned, ConstraintMode.COLLISION, semantics=wrong.freeze("w.py"))


def test_literals_hold_in_states(planned) -> None:
    _, task, plan = planned
    state = plan.steps[0].state  # the start: c on a, hand empty
    assert literal_holds(AtomLiteral(("handempty",), True), state, task)
    assert literal_holds(AtomLiteral(("clear", "a"), False), state, task)
    assert literal_holds(ValueLiteral(("position", "c"), "a"), state, task)
    assert not literal_holds(ValueLiteral(("position", "c"), "b"), state, task)
    assert literal_holds(ValueLiteral(("position", "c"), "b", equal=False), state, task)


def test_refined_scenes_are_compared_with_the_expected_state(planned) -> None:
    tmp, task, plan = planned
    facts = SEMANTICS.scene_state(tmp.start_scene, tmp.start_config)
    assert state_mismatch(task, "t.py", facts, plan.steps[0].state) is None
    wrong = state_mismatch(task, "t.py", facts, plan.steps[1].state)  # c should be held
    assert wrong is not None and "(HOLDING c) should hold" in wrong
    with pytest.raises(SemanticsError, match="invalid facts"):
        state_mismatch(task, "t.py", [["CLAER", "a"]], plan.steps[0].state)
