"""Kinematics of the Baxter scene against Pinocchio loading the URDF directly, and
against finite differences; arm chains (reduced models)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from tmkit.scene import SceneError, SceneGraph
from tmkit.scene.compose import load_scene
from tmkit.scene.kinematics import KinematicModel
from tmkit.scene.packages import default_search_path, resolve

BAXTER = "package://example-robot-data/robots/baxter_description/urdf/baxter.urdf"
SCENE = (
    Path(__file__).resolve().parents[2] / "config" / "scenes" / "baxter" / "baxter-blocks.robray"
)


@pytest.fixture(scope="module")
def graph() -> SceneGraph:
    return load_scene([SCENE], load_meshes=False)


@pytest.fixture(scope="module")
def kinematics(graph: SceneGraph) -> KinematicModel:
    return KinematicModel(graph)


@pytest.fixture(scope="module")
def direct() -> pin.Model:
    return pin.buildModelFromUrdf(str(resolve(BAXTER, Path.cwd(), default_search_path())))


def random_configurations(graph: SceneGraph, count: int, seed: int = 7) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    lower = np.maximum(graph.variables.lower, -np.pi)
    upper = np.minimum(graph.variables.upper, np.pi)
    return [rng.uniform(lower, upper) for _ in range(count)]


def direct_q(direct: pin.Model, graph: SceneGraph, q: np.ndarray) -> np.ndarray:
    """Pinocchio's own configuration, joint by joint by name (Pinocchio orders head,
    left, right; the URDF and our variables head, right, left)."""
    result = np.zeros(direct.nq)
    config = graph.variables.configuration(q)
    for j in range(1, direct.njoints):
        joint = graph[direct.names[j]].joint
        assert joint is not None
        result[direct.joints[j].idx_q] = joint.multiplier * config[joint.variable] + joint.offset
    return result


def direct_dq_dvariables(direct: pin.Model, graph: SceneGraph) -> np.ndarray:
    A = np.zeros((direct.nv, len(graph.variables)))
    for j in range(1, direct.njoints):
        joint = graph[direct.names[j]].joint
        assert joint is not None
        A[direct.joints[j].idx_v, graph.variables.index_of(joint.variable)] = joint.multiplier
    return A


def test_joint_orders_differ_so_mapping_is_by_name(direct: pin.Model, graph: SceneGraph) -> None:
    assert [direct.names[j] for j in (2, 11)] == ["left_s0", "right_s0"]
    assert graph.variables.names.index("right_s0") < graph.variables.names.index("left_s0")


def test_fk_of_every_frame_matches_pinocchio_on_the_urdf(
    graph: SceneGraph, kinematics: KinematicModel, direct: pin.Model
) -> None:
    data = direct.createData()
    urdf_frames = [n for n in graph.names() if direct.existFrame(n)]
    assert len(urdf_frames) == 113
    for q in random_configurations(graph, 25):
        pin.framesForwardKinematics(direct, data, direct_q(direct, graph, q))
        ours = kinematics.transforms(q)
        for name in urdf_frames:
            expected = data.oMf[direct.getFrameId(name)].homogeneous
            assert np.allclose(ours[name], expected, atol=1e-10), name
        # the graph's own chain walk agrees too
        config = graph.variables.configuration(q)
        for name in ("right_gripper", "l_gripper_r_finger", "head", "block_c"):
            assert np.allclose(graph.T_world(name, config), ours[name], atol=1e-10)


def test_jacobians_match_pinocchio_and_finite_differences(
    graph: SceneGraph, kinematics: KinematicModel, direct: pin.Model
) -> None:
    data = direct.createData()
    A = direct_dq_dvariables(direct, graph)
    for q in random_configurations(graph, 10, seed=3):
        for name in ("right_gripper", "left_gripper", "r_gripper_r_finger", "end_effector_grasp"):
            J = kinematics.jacobian(name, q)
            if direct.existFrame(name):
                Jd = pin.computeFrameJacobian(
                    direct,
                    data,
                    direct_q(direct, graph, q),
                    direct.getFrameId(name),
                    pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
                )
                assert np.allclose(J, Jd @ A, atol=1e-10)
            T = kinematics.T_world(name, q)
            h = 1e-6
            for k in range(len(q)):
                dq = np.zeros(len(q))
                dq[k] = h
                Tp = kinematics.T_world(name, q + dq)
                Tm = kinematics.T_world(name, q - dq)
                linear = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
                dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T[:3, :3].T
                angular = np.array([dR[2, 1], dR[0, 2], dR[1, 0]])
                assert np.allclose(J[:3, k], linear, atol=1e-6), (name, k)
                assert np.allclose(J[3:, k], angular, atol=1e-6), (name, k)


def test_an_arm_chain(graph: SceneGraph, kinematics: KinematicModel) -> None:
    chain = kinematics.chain("base", "right_gripper")
    assert chain.variables == (
        "right_s0",
        "right_s1",
        "right_e0",
        "right_e1",
        "right_w0",
        "right_w1",
        "right_w2",
    )
    assert chain.lower[1] == -2.147 and chain.upper[3] == 2.618
    rng = np.random.default_rng(5)
    for _ in range(10):
        q = rng.uniform(chain.lower, chain.upper)
        full = chain.full_vector(q)
        assert np.allclose(chain.fk(q), kinematics.T_world("right_gripper", full), atol=1e-12)
        J = kinematics.jacobian("right_gripper", full)[:, chain.indices]
        assert np.allclose(chain.jacobian(q), J, atol=1e-12)
        assert np.allclose(
            chain.T_root_tip(q),
            graph.T_relative("base", "right_gripper", graph.variables.configuration(full)),
            atol=1e-12,
        )
    copy = chain.copy()
    assert copy.data is not chain.data and np.allclose(copy.fk(q), chain.fk(q))


def test_a_chain_with_a_mimic_joint_maps_its_variable(kinematics: KinematicModel) -> None:
    chain = kinematics.chain("right_gripper_base_link", "r_gripper_r_finger")
    assert chain.variables == ("r_gripper_l_finger_joint",)
    base = kinematics.variables.default()
    for value in (0.0, 0.01, 0.02):
        full = base.with_values({"r_gripper_l_finger_joint": value})
        assert np.allclose(chain.fk([value]), kinematics.T_world("r_gripper_r_finger", full))
        J = kinematics.jacobian("r_gripper_r_finger", full)[:, chain.indices]
        assert np.allclose(chain.jacobian([value]), J)


def test_chain_errors(kinematics: KinematicModel) -> None:
    with pytest.raises(SceneError, match="is not above") as error:
        kinematics.chain("left_gripper", "right_gripper")
    assert "expected one of: base, " in str(error.value)
    with pytest.raises(SceneError, match="no joints"):
        kinematics.chain("right_gripper", "end_effector_grasp")
    with pytest.raises(SceneError, match="unknown frame 'right_hand_x'"):
        kinematics.T_world("right_hand_x", kinematics.variables.default())
