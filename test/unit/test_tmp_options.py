"""Planning options are checked when made; the motion time budget grows with the
horizon, up to its cap; constraint modes are found by name."""

from __future__ import annotations

import pytest

from tmkit.tmp import ConstraintMode, TmpError, TmpOptions


def test_defaults_are_the_originals() -> None:
    options = TmpOptions()
    assert options.max_steps == 10 and options.motion_timeout == 3.0
    assert options.task_planner == "smt" and options.motion_planner == "RRTConnect"
    assert options.constraint is ConstraintMode.INFORMED and options.verify


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"task_planner": "graphplan"}, "unknown task planner 'graphplan'"),
        ({"motion_planner": "RRT*"}, "unknown motion planner 'RRT\\*'"),
        ({"max_steps": -1}, "max_steps"),
        ({"seed": 1.5}, "seed"),
        ({"motion_timeout": 0.0}, "motion_timeout"),
        ({"motion_timeout": float("nan")}, "motion_timeout"),
        ({"motion_timeout_growth": 0.5}, "motion_timeout_growth"),
        ({"time_budget": -2.0}, "time_budget"),
        ({"constraint": "informed"}, "constraint"),
    ],
)
def test_bad_options_are_refused(changes: dict, message: str) -> None:
    with pytest.raises(TmpError, match=message):
        TmpOptions(**changes)


def test_with_checks_names_and_values() -> None:
    assert TmpOptions().with_(seed=4).seed == 4
    with pytest.raises(TmpError, match="unknown planning option 'sead'"):
        TmpOptions().with_(sead=4)
    with pytest.raises(TmpError):
        TmpOptions().with_(max_steps=-3)


def test_the_motion_budget_grows_geometrically_up_to_the_cap() -> None:
    options = TmpOptions(motion_timeout=1.0, motion_timeout_growth=2.0, motion_timeout_max=5.0)
    assert [options.motion_timeout_after(n) for n in range(5)] == [1.0, 2.0, 4.0, 5.0, 5.0]
    small_cap = TmpOptions(motion_timeout=8.0, motion_timeout_max=5.0)
    assert small_cap.motion_timeout_after(3) == 8.0  # never below the first budget


def test_constraint_modes_by_name() -> None:
    assert ConstraintMode.named("collision") is ConstraintMode.COLLISION
    with pytest.raises(TmpError, match="unknown constraint mode 'smart'"):
        ConstraintMode.named("smart")
