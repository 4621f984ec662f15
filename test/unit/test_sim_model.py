"""The MuJoCo model built from a scene: every scene frame's pose agrees with the scene
graph at random configurations (Baxter and a small gantry), servos carry the URDF's
limits and efforts, the robot's masses are the URDF's, welds and exclusions are in
place, the floor is under the scene, and a second build comes from the caches."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from support.sim_scenes import GANTRY_GAINS, baxter_scene, gantry_scene

from tmkit.scene import SceneGraph
from tmkit.sim import SimError, SimModel, SimOptions, build_model
from tmkit.sim.mjcf import FLOOR, weld_name
from tmkit.sim.options import parse_gains


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("sim-cache")


@pytest.fixture(scope="module")
def baxter_graph() -> SceneGraph:
    return baxter_scene()


@pytest.fixture(scope="module")
def baxter(baxter_graph: SceneGraph, cache: Path) -> SimModel:
    return build_model(baxter_graph, SimOptions(cache_dir=cache))


@pytest.fixture(scope="module")
def gantry(tmp_path_factory: pytest.TempPathFactory, cache: Path) -> SimModel:
    graph = gantry_scene(tmp_path_factory.mktemp("gantry"))
    return build_model(graph, SimOptions(cache_dir=cache, gains=parse_gains(GANTRY_GAINS)))


def qpos_of(model: SimModel, vector: np.ndarray) -> np.ndarray:
    """MuJoCo positions for a configuration vector (objects at their start)."""
    m = model.mj_model
    qpos = np.array(m.key_qpos[0])
    for joint in model.tables.joints:
        qpos[joint.qpos] = joint.multiplier * vector[joint.variable_index] + joint.offset
    return qpos


def site_pose(m: object, d: object, site: int) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = d.site_xmat[site].reshape(3, 3)  # type: ignore[attr-defined]
    T[:3, 3] = d.site_xpos[site]  # type: ignore[attr-defined]
    return T


@pytest.mark.parametrize("which", ["baxter", "gantry"])
def test_every_frame_pose_matches_the_scene(which: str, request: pytest.FixtureRequest) -> None:
    model: SimModel = request.getfixturevalue(which)
    graph, m = model.graph, model.mj_model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    table = graph.variables
    lower, upper = np.maximum(table.lower, -3.0), np.minimum(table.upper, 3.0)
    objects = set(model.layout.objects)
    for _ in range(5):
        vector = rng.uniform(lower, upper)
        config = table.configuration(vector)
        d.qpos[:] = qpos_of(model, vector)
        mujoco.mj_kinematics(m, d)
        for name in graph.names():
            if name in objects or any(a in objects for a in graph.ancestors(name)):
                continue  # objects are free bodies at their start pose
            T = site_pose(m, d, model.tables.sites[name])
            np.testing.assert_allclose(T, graph.T_world(name, config), atol=1e-9, err_msg=name)


def test_a_start_configuration_puts_every_frame_where_the_scene_has_it(
    baxter_graph: SceneGraph, cache: Path
) -> None:
    start = {
        "right_s1": -0.55,
        "right_e1": 0.75,
        "right_w1": 1.26,
        "left_s0": 0.3,
        "head_pan": -0.2,
        "r_gripper_l_finger_joint": 0.015,
    }
    model = build_model(
        baxter_graph, SimOptions(cache_dir=cache, start_positions=tuple(start.items()))
    )
    m = model.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_kinematics(m, d)
    config = baxter_graph.variables.configuration(start)
    for name in baxter_graph.names():
        if name in model.layout.objects:
            continue
        T = site_pose(m, d, model.tables.sites[name])
        np.testing.assert_allclose(T, baxter_graph.T_world(name, config), atol=1e-9, err_msg=name)


def test_objects_start_where_the_scene_has_them(baxter: SimModel) -> None:
    m, graph = baxter.mj_model, baxter.graph
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_kinematics(m, d)
    assert baxter.layout.objects == (
        "block_a",
        "block_b",
        "block_c",
        "block_d",
        "block_e",
        "block_f",
    )
    for name in baxter.layout.objects:
        T = site_pose(m, d, baxter.tables.sites[name])
        np.testing.assert_allclose(T, graph.T_world(name), atol=1e-12)
        body = baxter.tables.bodies[name]
        assert m.body_dofnum[body] == 6  # a free body
        assert m.body_mass[body] == pytest.approx(700.0 * 0.05**3)


def test_servos_limits_and_gains(baxter: SimModel) -> None:
    m = baxter.mj_model
    joints = {j.name: j for j in baxter.tables.joints}
    assert set(joints) == {f.name for f in baxter.graph.frames() if f.joint is not None}
    assert len(joints) == 19 and m.nu == 19
    for name, kp, kv, effort in [
        ("right_s1", 800, 40, 50),
        ("left_e0", 600, 30, 50),
        ("right_w1", 200, 8, 15),
        ("left_w2", 100, 4, 15),
        ("r_gripper_r_finger_joint", 2000, 20, 20),
    ]:
        a = joints[name].actuator
        assert m.actuator_gainprm[a, 0] == kp and m.actuator_biasprm[a, 2] == -kv
        np.testing.assert_allclose(m.actuator_forcerange[a], [-effort, effort])
        assert m.actuator_forcelimited[a]
        jnt = m.actuator_trnid[a, 0]
        limits = baxter.graph[name].joint.limits
        np.testing.assert_allclose(m.jnt_range[jnt], [limits.lower, limits.upper])
        assert m.dof_armature[m.jnt_dofadr[jnt]] == pytest.approx(0.01)
    mimic = joints["r_gripper_r_finger_joint"]
    assert mimic.variable == "r_gripper_l_finger_joint" and mimic.multiplier == -1.0


def test_robot_masses_are_the_urdf_masses_with_gravity_compensation(baxter: SimModel) -> None:
    m, graph = baxter.mj_model, baxter.graph
    urdf_mass = sum(f.inertial.mass for f in graph.frames() if f.inertial is not None)
    robot = [
        baxter.tables.bodies[b.name]
        for b in baxter.layout.bodies
        if b.robot or (b.kind.value == "static" and b.name == "base")
    ]
    assert sum(m.body_mass[robot]) == pytest.approx(urdf_mass, rel=1e-9)
    links = [baxter.tables.bodies[b.name] for b in baxter.layout.bodies if b.robot]
    assert np.all(m.body_gravcomp[links] == 1.0)
    objects = [o.body for o in baxter.tables.objects]
    assert np.all(m.body_gravcomp[objects] == 0.0)


def test_welds_exclusions_and_no_contacts_at_the_start(baxter: SimModel) -> None:
    m = baxter.mj_model
    assert list(baxter.tables.welds) == list(baxter.layout.objects) and m.neq == 6
    assert not m.eq_active0.any()
    weld = baxter.tables.welds["block_a"]
    assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_EQUALITY, weld) == weld_name("block_a")
    assert m.eq_obj2id[weld] == baxter.tables.bodies["block_a"]
    np.testing.assert_allclose(m.eq_solref[weld], (0.002, 1.0))
    assert m.nexclude == len(baxter.layout.excluded) > 0
    for a, b in baxter.layout.excluded:  # only robot bodies are excluded from contact
        assert (
            baxter.layout.body(a).kind.value != "object"
            and baxter.layout.body(b).kind.value != "object"
        )
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    penetrating = [i for i in range(d.ncon) if d.contact[i].dist < -1e-6]
    assert penetrating == []


def test_grasp_frames_map_to_the_hand_links(baxter: SimModel, gantry: SimModel) -> None:
    layout = baxter.layout
    assert layout.grasp_body("end_effector_grasp") == "right_w2"
    assert layout.grasp_body("left_gripper") == "left_w2"
    assert layout.grasp_body("r_gripper_l_finger_tip") == "r_gripper_l_finger_joint"
    for static in ("front_table", "torso", "base", "block_a"):
        assert layout.grasp_body(static) is None
    assert gantry.layout.grasp_body("grasp") == "lift"
    assert gantry.layout.grasp_body("table") is None


def test_floor_lies_under_the_static_scene(baxter: SimModel) -> None:
    m = baxter.mj_model
    floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, FLOOR)
    # the table legs stand on the floor 0.92 m below the robot's base
    assert m.body_pos[floor][2] == pytest.approx(-0.92, abs=0.01)


def test_second_build_uses_the_caches(baxter_graph: SceneGraph, tmp_path: Path) -> None:
    options = SimOptions(cache_dir=tmp_path)
    cold = build_model(baxter_graph, options)
    assert cold.report.meshes_converted == 17 and not cold.report.model_cached
    stl = list((tmp_path / "mujoco").rglob("*.stl"))
    assert len(stl) == 17 and not list(tmp_path.rglob("*.tmp"))
    warm = build_model(baxter_graph, options)
    assert warm.report.meshes_converted == 0 and warm.report.meshes_reused == 17
    assert warm.report.model_cached and warm.report.model_key == cold.report.model_key
    np.testing.assert_array_equal(warm.mj_model.key_qpos, cold.mj_model.key_qpos)
    np.testing.assert_array_equal(warm.mj_model.cam_pos, cold.mj_model.cam_pos)
    # another setting is another model (the meshes stay cached)
    other = build_model(baxter_graph, SimOptions(cache_dir=tmp_path, armature=0.02))
    assert not other.report.model_cached and other.report.meshes_converted == 0


def test_start_positions_and_their_errors(gantry: SimModel, cache: Path) -> None:
    graph = gantry.graph
    model = build_model(
        graph,
        SimOptions(
            cache_dir=cache, start_positions=(("lift", -0.2),), gains=parse_gains(GANTRY_GAINS)
        ),
    )
    assert model.start["lift"] == -0.2
    lift = next(j for j in model.tables.joints if j.name == "lift")
    assert model.mj_model.key_qpos[0][lift.qpos] == -0.2
    with pytest.raises(SimError, match="not a variable") as error:
        build_model(graph, SimOptions(cache_dir=cache, start_positions=(("lfit", 0.0),)))
    assert "carriage" in str(error.value) and "lift" in str(error.value)
    with pytest.raises(SimError, match="outside its limits"):
        build_model(graph, SimOptions(cache_dir=cache, start_positions=(("lift", 0.5),)))


def test_missing_mesh_names_the_frame(tmp_path: Path) -> None:
    from tmkit.scene.compose import load_scene

    mesh = tmp_path / "part.stl"
    mesh.write_bytes(b"solid x\nendsolid x\n")
    scene = tmp_path / "scene.robray"
    scene.write_text('frame part { translation [0, 0, 1]; geometry { mesh "part.stl"; } }\n')
    graph = load_scene([scene], load_meshes=False)
    mesh.unlink()
    with pytest.raises(SimError, match="frame 'part' geometry 0") as error:
        build_model(graph, SimOptions(cache_dir=tmp_path / "cache"))
    assert "part.stl" in str(error.value)
