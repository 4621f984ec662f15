"""Trajectories checked and turned into motions: every rejection names the point and
the joint, untimed trajectories are timed within the limits, interpolation follows
ros2_control's rule (or is quintic through the points), and a late first point
starts from the current reference."""

from __future__ import annotations

import math

import numpy as np
import pytest
from support.control_scenes import arm_graph

from tmkit.control.codes import ResultCode
from tmkit.control.errors import GoalRejectedError
from tmkit.control.interpolation import Interpolation as Kind
from tmkit.control.joints import JointSet
from tmkit.control.motion import Interpolation, build_motion
from tmkit.control.trajectory import trajectory_spec


@pytest.fixture(scope="module")
def joints() -> JointSet:
    return JointSet.from_graph(arm_graph(), acceleration=4.0)


def velocities_along(motion, samples: int = 400) -> np.ndarray:
    n = len(motion.indices) + 10
    p, v = np.zeros(n), np.zeros(n)
    out = []
    for t in np.linspace(0.0, motion.duration, samples):
        motion.evaluate(float(t), p, v)
        out.append(v[motion.indices].copy())
    return np.array(out)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(positions=[[0.0, math.nan]]), "point 0, position 1: nan is not finite"),
        (dict(positions=[[0.0, 0.0], [0.1]]), "point 1 has 1 positions for 2 joints"),
        (dict(positions=[[0.0, 0.0], [0.1, 0.1]], times=[0.5, 0.5]), "point 1 is at 0.5 s"),
        (dict(positions=[[0.0, 0.0]], times=[-1.0]), "negative time"),
        (
            dict(positions=[[0.0, 0.0]], accelerations=[[0.0, 0.0]]),
            "accelerations but no velocities",
        ),
        (dict(positions=[]), "has no points"),
    ],
)
def test_malformed_trajectories(kwargs, message) -> None:
    with pytest.raises(GoalRejectedError, match=message) as caught:
        trajectory_spec(["j0", "j1"], what="the goal", **kwargs)
    assert caught.value.code is ResultCode.INVALID_GOAL


def test_limits_and_speed(joints) -> None:
    spec = trajectory_spec(["j0", "j3"], [[0.0, 0.0], [0.1, 2.6]])
    with pytest.raises(
        GoalRejectedError, match=r"point 1, joint j3 at 2\.6 is above its upper limit 2\.5"
    ):
        build_motion(spec, joints, interpolation=Interpolation.QUINTIC)
    fast = trajectory_spec(["j0"], [[0.0], [1.0]], times=[0.0, 0.1])
    with pytest.raises(
        GoalRejectedError, match=r"joint j0 would move at .* above its velocity limit 1\.5"
    ):
        build_motion(fast, joints, interpolation=Interpolation.AS_GIVEN)
    unknown = trajectory_spec(["j0", "wrist"], [[0.0, 0.0]])
    with pytest.raises(GoalRejectedError) as caught:
        build_motion(unknown, joints, interpolation=Interpolation.QUINTIC)
    assert caught.value.code is ResultCode.INVALID_JOINTS


def test_untimed_motion_is_timed_within_the_limits(joints) -> None:
    spec = trajectory_spec(["j0", "j1", "j3"], [[0.0, 0.0, 0.0], [1.0, -0.5, 0.4], [0.2, 0.3, 1.5]])
    motion = build_motion(spec, joints, interpolation=Interpolation.QUINTIC)
    assert motion.interpolator.interpolation is Kind.QUINTIC
    speeds = np.abs(velocities_along(motion))
    assert speeds.max() <= 1.5 + 1e-9 and speeds.max() > 1.0  # fast, but within limits
    np.testing.assert_allclose(motion.start, [0.0, 0.0, 0.0])
    np.testing.assert_allclose(motion.end, [0.2, 0.3, 1.5])


@pytest.mark.parametrize(
    ("velocities", "accelerations", "kind"),
    [(False, False, Kind.LINEAR), (True, False, Kind.CUBIC), (True, True, Kind.QUINTIC)],
)
def test_as_given_follows_ros2_control(joints, velocities, accelerations, kind) -> None:
    points = [[0.0], [0.5], [0.2]]
    spec = trajectory_spec(
        ["j2"],
        points,
        times=[0.0, 1.0, 2.0],
        velocities=[[0.0], [0.1], [0.0]] if velocities else None,
        accelerations=[[0.0], [0.0], [0.0]] if accelerations else None,
    )
    motion = build_motion(spec, joints, interpolation=Interpolation.AS_GIVEN)
    assert motion.interpolator.interpolation is kind
    quintic = build_motion(spec, joints, interpolation=Interpolation.QUINTIC)
    assert quintic.interpolator.interpolation is Kind.QUINTIC


def test_a_late_first_point_starts_from_the_reference(joints) -> None:
    spec = trajectory_spec(["j4"], [[0.5]], times=[1.0])
    motion = build_motion(spec, joints, interpolation=Interpolation.AS_GIVEN, start=np.array([0.1]))
    assert motion.duration == 1.0
    np.testing.assert_allclose(motion.start, [0.1])
    np.testing.assert_allclose(motion.end, [0.5])
    with pytest.raises(GoalRejectedError, match=r"first point is at 1\.0 s"):
        build_motion(spec, joints, interpolation=Interpolation.AS_GIVEN)
