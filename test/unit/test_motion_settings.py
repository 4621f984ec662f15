"""Settings, goals and cancel tokens: bad values are refused naming the field and what
was expected; goals measure their errors as documented; cancel hooks run once."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest

from tmkit.motion import CancelToken, MotionError, MotionSettings, Orientation, PoseGoal
from tmkit.motion.cancel import Budget
from tmkit.motion.errors import MotionCancelledError, MotionPlanningError
from tmkit.motion.goals import pose_goal
from tmkit.scene.transforms import rpy_to_matrix


@pytest.mark.parametrize(
    ("field", "value", "expected"),
    [
        ("timeout", 0.0, "a finite number > 0"),
        ("resolution", -0.01, "a finite number > 0"),
        ("timeout", math.inf, "a finite number > 0"),
        ("velocity_scale", 1.5, "a number in (0, 1]"),
        ("seed", -1, "an integer ≥ 0"),
        ("seed", 1.5, "an integer ≥ 0"),
        ("ik_restarts", 0, "an integer ≥ 1"),
        ("planner_range", 0.0, "a finite number > 0"),
        ("cartesian_step", True, "a finite number > 0"),
    ],
)
def test_bad_settings_name_the_field(field: str, value: object, expected: str) -> None:
    with pytest.raises(MotionError) as caught:
        MotionSettings(**{field: value})  # type: ignore[arg-type]
    assert field in caught.value.message and caught.value.expected == expected


def test_with_changes_and_checks_the_settings() -> None:
    settings = MotionSettings().with_(planner="SBL", seed=9)
    assert (settings.planner, settings.seed) == ("SBL", 9)
    with pytest.raises(MotionError, match="unknown motion setting 'speed'"):
        MotionSettings().with_(speed=2.0)
    with pytest.raises(MotionError, match="unknown motion planner"):
        MotionSettings().with_(planner="A*")


def pose(rpy=(0.0, 0.0, 0.0), xyz=(0.5, 0.0, 0.2)) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rpy_to_matrix(rpy)
    T[:3, 3] = xyz
    return T


def test_goal_errors_by_orientation_kind() -> None:
    target = pose()
    yawed = pose((0.0, 0.0, 1.0), (0.5, 0.0, 0.203))  # turned about z, 3 mm higher
    tilted = pose((0.3, 0.0, 0.0))
    full = PoseGoal(target)
    assert full.errors(yawed) == pytest.approx((0.003, 1.0))
    about_z = PoseGoal(target, Orientation.ABOUT_Z)
    assert about_z.errors(yawed) == pytest.approx((0.003, 0.0), abs=1e-9)
    assert about_z.errors(tilted)[1] == pytest.approx(0.3)
    position = PoseGoal(target, Orientation.POSITION, position_tolerance=0.005)
    assert position.satisfied_by(tilted @ np.diag([1.0, 1.0, 1.0, 1.0]))
    assert position.satisfied_by(yawed) and not full.satisfied_by(yawed)
    assert pose_goal(target).orientation is Orientation.FULL
    assert pose_goal(full) is full


@pytest.mark.parametrize(
    "T",
    [np.eye(3), np.diag([1.0, 1.0, -1.0, 1.0]), np.full((4, 4), np.nan), 2.0 * np.eye(4)],
)
def test_goals_refuse_what_is_not_a_rigid_transform(T: np.ndarray) -> None:
    with pytest.raises(MotionError):
        PoseGoal(T)


def test_goals_refuse_bad_tolerances() -> None:
    with pytest.raises(MotionError, match="position_tolerance"):
        PoseGoal(np.eye(4), position_tolerance=0.0)
    with pytest.raises(MotionError, match="orientation"):
        PoseGoal(np.eye(4), "full")  # type: ignore[arg-type]


def test_a_goal_is_read_only() -> None:
    goal = PoseGoal(pose())
    with pytest.raises(ValueError):
        goal.T_world_tip[0, 3] = 1.0


def test_cancel_runs_each_hook_once_and_late_hooks_at_once() -> None:
    token = CancelToken()
    calls: list[str] = []
    with token.on_cancel(lambda: calls.append("a")):
        threads = [threading.Thread(target=token.cancel) for _ in range(4)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
    assert calls == ["a"] and token.cancelled
    with token.on_cancel(lambda: calls.append("late")):
        pass
    assert calls == ["a", "late"]
    with token.on_cancel(lambda: calls.append("gone")):
        pass
    other = CancelToken()
    with other.on_cancel(lambda: calls.append("unregistered")):
        pass
    other.cancel()
    assert "unregistered" not in calls


def test_a_budget_expires_and_reports_cancellation() -> None:
    budget = Budget(1e-9)
    assert budget.expired() and budget.remaining() == 0.0
    budget.check()  # only a cancel raises
    token = CancelToken()
    token.cancel()
    with pytest.raises(MotionCancelledError):
        Budget(10.0, token).check()


def test_planning_errors_pickle_with_their_frames() -> None:
    import pickle

    error = MotionPlanningError("blocked", colliding_frames=(("a", "b"),))
    again = pickle.loads(pickle.dumps(error))
    assert isinstance(again, MotionPlanningError)
    assert again.colliding_frames == (("a", "b"),) and again.message == "blocked"
