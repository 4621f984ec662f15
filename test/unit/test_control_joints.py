"""The controller's joints: limits from the scene (mimics share their variable),
velocity and acceleration settings, and unknown names rejected with what is known."""

from __future__ import annotations

import numpy as np
import pytest
from support.control_scenes import ARM_JOINTS, FINGER, arm_graph

from tmkit.control.codes import ResultCode
from tmkit.control.errors import ControlError, GoalRejectedError
from tmkit.control.joints import JointSet


def test_from_graph_takes_the_scene_limits() -> None:
    graph = arm_graph()
    joints = JointSet.from_graph(graph, acceleration={"*": 4.0, FINGER: 1.0}, velocity_scale=0.5)
    assert joints.names == (*ARM_JOINTS, FINGER)  # the mimic shares the finger's variable
    np.testing.assert_array_equal(joints.lower, graph.variables.lower)
    np.testing.assert_allclose(joints.velocity, [0.75] * 7 + [0.1])
    np.testing.assert_allclose(joints.acceleration, [4.0] * 7 + [1.0])
    assert not joints.lower.flags.writeable


def test_unknown_and_repeated_names_are_invalid_joints() -> None:
    joints = JointSet.from_graph(arm_graph(), acceleration=4.0)
    with pytest.raises(GoalRejectedError) as caught:
        joints.indices(["j0", "elbow"], "segment 3")
    assert caught.value.code is ResultCode.INVALID_JOINTS
    assert "segment 3 names joint(s) the controller does not drive: elbow" in str(caught.value)
    assert "expected one of: finger, j0" in str(caught.value)
    with pytest.raises(GoalRejectedError, match="twice: j1"):
        joints.indices(["j1", "j1"])
    np.testing.assert_array_equal(joints.indices(["j3", "j0"]), [3, 0])


def test_bad_limits_are_errors() -> None:
    with pytest.raises(ControlError, match="lower limit above"):
        JointSet(("a",), np.array([1.0]), np.array([0.0]), np.array([1.0]), np.array([1.0]))
    with pytest.raises(ControlError, match="velocity limit"):
        JointSet(("a",), np.array([0.0]), np.array([1.0]), np.array([0.0]), np.array([1.0]))
    with pytest.raises(ControlError, match="not in the scene"):
        JointSet.from_graph(arm_graph(), acceleration=1.0, names=["nope"])
