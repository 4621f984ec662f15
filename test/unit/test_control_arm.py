"""The end-effector kinematics of the control loop: equal to Pinocchio's pose and
Jacobian (mimic, prismatic and locked joints included), written in place, and
allocating nothing per update even on a wide joint vector."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
from support.control_scenes import ARM_JOINTS, BAXTER_SCENE, FINGER, arm_graph

from tmkit.control.arm import ArmKinematics
from tmkit.control.errors import ControlError
from tmkit.control.joints import JointSet
from tmkit.scene.compose import load_scene
from tmkit.scene.kinematics import KinematicModel


@pytest.fixture(scope="module")
def baxter():
    return load_scene([BAXTER_SCENE], load_meshes=False)


def random_q(joints: JointSet, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(np.maximum(joints.lower, -3.0), np.minimum(joints.upper, 3.0))


@pytest.mark.parametrize(
    "tip", ["end_effector_grasp", "left_end_effector_grasp", "r_gripper_r_finger_tip"]
)
def test_matches_pinocchio_on_baxter(baxter, tip: str) -> None:
    joints = JointSet.from_graph(baxter, acceleration=10.0)
    arm = ArmKinematics(baxter, joints, tip)
    model = KinematicModel(baxter)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = random_q(joints, rng)
        arm.update(q)
        np.testing.assert_allclose(arm.T_world_tip, model.T_world(tip, q), atol=1e-12)
        J = model.jacobian(tip, q)
        np.testing.assert_allclose(arm.jacobian, J[:, arm.indices], atol=1e-12)
        others = np.delete(J, arm.indices, axis=1)
        assert np.all(others == 0.0)  # every column that moves the tip is in the arm


def test_jacobian_is_the_derivative_of_the_pose() -> None:
    graph = arm_graph()
    joints = JointSet.from_graph(graph, acceleration=5.0)
    arm = ArmKinematics(graph, joints, "finger_mimic")  # prismatic mimic at the tip
    assert [joints.names[i] for i in arm.indices] == [*ARM_JOINTS, FINGER]
    rng = np.random.default_rng(5)
    q = random_q(joints, rng)
    arm.update(q)
    J = arm.jacobian.copy()
    p0 = arm.T_world_tip[:3, 3].copy()
    h = 1e-7
    for column, k in enumerate(arm.indices):
        dq = np.zeros_like(q)
        dq[k] = h
        arm.update(q + dq, with_jacobian=False)
        np.testing.assert_allclose((arm.T_world_tip[:3, 3] - p0) / h, J[:3, column], atol=1e-5)


def test_joints_not_driven_are_locked_at_their_default() -> None:
    graph = arm_graph()
    driven = JointSet.from_graph(graph, acceleration=5.0, names=ARM_JOINTS[2:])
    arm = ArmKinematics(graph, driven, "ee")
    assert len(arm) == len(ARM_JOINTS) - 2
    q = np.full(len(driven), 0.3)
    arm.update(q)
    full = graph.variables.default().vector.copy()
    full[graph.variables.indices(ARM_JOINTS[2:])] = 0.3
    np.testing.assert_allclose(
        arm.T_world_tip, graph.T_world("ee", graph.variables.configuration(full)), atol=1e-12
    )


def test_unknown_or_unmoved_tip_is_an_error() -> None:
    graph = arm_graph()
    joints = JointSet.from_graph(graph, acceleration=5.0)
    with pytest.raises(ControlError, match="unknown frame 'nope'"):
        ArmKinematics(graph, joints, "nope")
    with pytest.raises(ControlError, match="no joint the controller drives"):
        ArmKinematics(graph, joints, "table")


def test_update_allocates_nothing() -> None:
    # A hand on a wide joint vector (2000 joints, 16 kB): the chain's own arrays are
    # small, so check that nothing proportional to the vector is made either.
    graph = arm_graph(extra=2000)
    joints = JointSet.from_graph(graph, acceleration=5.0)
    arm = ArmKinematics(graph, joints, "ee")
    q = random_q(joints, np.random.default_rng(1))
    pose, jacobian = arm.T_world_tip, arm.jacobian
    for _ in range(50):
        arm.update(q)  # numpy's first-call caches (einsum)
    tracemalloc.start()
    start = tracemalloc.get_traced_memory()[0]
    tracemalloc.reset_peak()
    for _ in range(500):
        arm.update(q)
    current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert arm.T_world_tip is pose and arm.jacobian is jacobian
    assert current - start < 1024
    assert peak - start < 8192 < q.nbytes
