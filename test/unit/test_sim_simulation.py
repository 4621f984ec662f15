"""Stepping the simulation: the Baxter holds its pose under gravity, the servos track
targets (mimic fingers included), grasps carry objects within a millimetre and release
them where they are put, a reset restores the start, readings allocate nothing."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from support.sim_scenes import (
    GANTRY_GAINS,
    UNTUCKED,
    baxter_ik,
    baxter_scene,
    gantry_scene,
    relative,
)

from tmkit.scene.transforms import from_translation_rpy
from tmkit.sim import SimError, SimModel, SimOptions, Simulation, build_model
from tmkit.sim.options import parse_gains


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("sim-cache")


@pytest.fixture(scope="module")
def baxter(cache: Path) -> SimModel:
    return build_model(baxter_scene(), SimOptions(cache_dir=cache))


@pytest.fixture(scope="module")
def gantry(tmp_path_factory: pytest.TempPathFactory, cache: Path) -> SimModel:
    graph = gantry_scene(tmp_path_factory.mktemp("gantry"))
    return build_model(graph, SimOptions(cache_dir=cache, gains=parse_gains(GANTRY_GAINS)))


def joints(sim: Simulation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n = len(sim.joint_names)
    p, v, e = np.zeros(n), np.zeros(n), np.zeros(n)
    sim.read_joints(p, v, e)
    return p, v, e


def test_holds_its_pose_under_gravity_without_commands(baxter: SimModel) -> None:
    sim = Simulation(baxter)
    start, _, _ = joints(sim)
    worst = 0.0
    for _ in range(20):
        sim.step(100)
        p, v, _ = joints(sim)
        worst = max(worst, float(np.abs(p - start).max()))
    assert worst < 1e-3
    assert float(np.abs(v).max()) < 1e-3
    assert sim.time == pytest.approx(2.0) and sim.steps == 2000


def test_an_untucked_pose_is_held_too(baxter: SimModel, cache: Path) -> None:
    pose = UNTUCKED
    model = build_model(
        baxter.graph, SimOptions(cache_dir=cache, start_positions=tuple(pose.items()))
    )
    sim = Simulation(model)
    start, _, _ = joints(sim)
    index = {n: i for i, n in enumerate(sim.joint_names)}
    assert start[index["right_s1"]] == pytest.approx(-0.55)
    sim.step(2000)
    p, _, efforts = joints(sim)
    assert float(np.abs(p - start).max()) < 1e-3
    # the effort is what the motor exerts: mostly holding the arm up against gravity
    assert abs(efforts[index["right_s1"]]) > 10.0


def test_servos_track_targets_and_mimic_fingers_follow(baxter: SimModel) -> None:
    sim = Simulation(baxter)
    index = {n: i for i, n in enumerate(sim.joint_names)}
    sim.set_targets(
        sim.targets_of({"right_s0": 0.4, "left_e1": 1.0, "r_gripper_l_finger_joint": 0.015})
    )
    sim.step(3000)
    p, v, _ = joints(sim)
    assert p[index["right_s0"]] == pytest.approx(0.4, abs=2e-3)
    assert p[index["left_e1"]] == pytest.approx(1.0, abs=2e-3)
    assert p[index["r_gripper_l_finger_joint"]] == pytest.approx(0.015, abs=1e-4)
    assert p[index["r_gripper_r_finger_joint"]] == pytest.approx(-0.015, abs=1e-4)
    assert float(np.abs(v).max()) < 1e-2


def test_targets_are_clamped_to_the_limits(baxter: SimModel) -> None:
    sim = Simulation(baxter)
    sim.set_targets(sim.targets_of({"right_e1": 5.0, "right_s1": -9.0}))
    table = baxter.graph.variables
    assert sim.targets[table.index["right_e1"]] == table["right_e1"].upper
    assert sim.targets[table.index["right_s1"]] == table["right_s1"].lower
    with pytest.raises(SimError, match="unknown variable 'right_e9'"):
        sim.targets_of({"right_e9": 0.0})


def test_velocity_feedforward_reduces_the_tracking_lag(baxter: SimModel) -> None:
    errors = []
    for feedforward in (False, True):
        sim = Simulation(baxter)
        index = baxter.graph.variables.index["right_s0"]
        worst = 0.0
        for k in range(1, 1001):
            t = k * 0.001
            positions = sim.targets_of({"right_s0": 0.5 * t})
            velocities = np.zeros(len(positions))
            velocities[index] = 0.5
            sim.set_targets(positions, velocities if feedforward else None)
            sim.step(1)
            if k > 300:
                p, _, _ = joints(sim)
                worst = max(worst, abs(p[sim.joint_names.index("right_s0")] - 0.5 * t))
        errors.append(worst)
    assert errors[1] < 0.5 * errors[0]


def lerp_targets(
    sim: Simulation, start: np.ndarray, goal: np.ndarray, steps: int, check: object = None
) -> None:
    for k in range(1, steps + 1):
        sim.set_targets(start + (goal - start) * (k / steps))
        sim.step(1)
        if callable(check):
            check()


def test_baxter_carries_a_block_and_releases_it(baxter: SimModel) -> None:
    sim = Simulation(baxter)
    graph = baxter.graph
    table = graph.variables
    finger = table.index["r_gripper_l_finger_joint"]
    down = from_translation_rpy((0.0, 0.0, 0.0), (np.pi, 0.0, 0.0))[:3, :3]

    def pose_at(x: float, y: float, z: float) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = down, (x, y, z)
        return T

    block = graph.T_world("block_a")[:3, 3]
    q = np.array(sim.targets)
    seed = sim.targets_of(UNTUCKED)
    above = baxter_ik(
        graph, "end_effector_grasp", pose_at(block[0], block[1], block[2] + 0.12), seed
    )
    at = baxter_ik(graph, "end_effector_grasp", pose_at(*block), above)
    place = np.array([0.6, -0.2, block[2]])
    over = baxter_ik(graph, "end_effector_grasp", pose_at(place[0], place[1], place[2] + 0.12), at)
    down_at = baxter_ik(graph, "end_effector_grasp", pose_at(*place), over)
    for target in (above, at, over, down_at):
        target[finger] = 0.020833  # open
    lerp_targets(sim, q, above, 2000)
    lerp_targets(sim, above, at, 1500)
    sim.step(300)
    closed = at.copy()
    closed[finger] = 0.0  # squeeze: the fingers stop on the block
    sim.set_targets(closed)
    sim.step(500)
    assert sim.grasp("block_a", "end_effector_grasp") == "right_w2"
    assert sim.attached("block_a") == "right_w2"
    held = relative(sim.frame_pose("end_effector_grasp"), sim.frame_pose("block_a"))
    assert np.linalg.norm(held[:3, 3]) < 0.01  # between the fingertips
    drift = [0.0]

    def follows() -> None:
        T = relative(sim.frame_pose("end_effector_grasp"), sim.frame_pose("block_a"))
        drift[0] = max(drift[0], float(np.linalg.norm(T[:3, 3] - held[:3, 3])))

    for first, last in ((at, above), (above, over), (over, down_at)):
        a, b = first.copy(), last.copy()
        a[finger] = b[finger] = 0.0  # closed
        lerp_targets(sim, a, b, 1500, follows)
    for _ in range(300):  # settle on the table
        sim.step(1)
        follows()
    lifted_block = sim.frame_pose("block_a")[:3, 3]
    assert drift[0] < 1e-3
    assert np.linalg.norm(lifted_block[:2] - place[:2]) < 5e-3
    assert sim.follow_parent("block_a", "front_table") == "released block_a (now under front_table)"
    assert sim.attached("block_a") is None
    released = sim.frame_pose("block_a")
    # the fingertips open to 4.8 cm around a 5 cm block: until the hand is clear, the
    # block ignores it (it would be pinched and lifted)
    assert sim.separating() == ("block_a",)
    sim.set_targets(down_at)  # open the fingers, then go up
    sim.step(500)
    lerp_targets(sim, down_at, over, 1500)
    sim.step(1000)
    assert sim.separating() == ()
    after = sim.frame_pose("block_a")
    assert np.linalg.norm(after[:3, 3] - released[:3, 3]) < 1e-3
    assert np.linalg.norm(sim.object_velocity("block_a")) < 1e-3


def test_gantry_grasp_follows_the_scene_parent(gantry: SimModel) -> None:
    sim = Simulation(gantry)
    table = gantry.graph.variables
    start = np.array(sim.targets)
    reach = start.copy()
    reach[table.index["carriage"]] = 0.1
    reach[table.index["lift"]] = -0.39
    lerp_targets(sim, start, reach, 1500)
    sim.step(500)
    assert sim.follow_parent("block_a", "grasp") == "grasped block_a with lift (now under grasp)"
    assert sim.follow_parent("block_a", "hand") is None  # the same link: nothing changes
    held = relative(sim.frame_pose("grasp"), sim.frame_pose("block_a"))
    carry = reach.copy()
    carry[table.index["carriage"]] = -0.3
    carry[table.index["lift"]] = -0.2
    drift = [0.0]

    def follows() -> None:
        T = relative(sim.frame_pose("grasp"), sim.frame_pose("block_a"))
        drift[0] = max(drift[0], float(np.linalg.norm(T[:3, 3] - held[:3, 3])))

    lerp_targets(sim, reach, carry, 1000, follows)
    put = carry.copy()
    put[table.index["lift"]] = -0.39
    lerp_targets(sim, carry, put, 1000, follows)
    sim.step(200)
    assert drift[0] < 1e-3
    assert sim.follow_parent("block_a", "table").startswith("released block_a")
    released = sim.frame_pose("block_a")
    lerp_targets(sim, put, carry, 1000)
    sim.step(1000)
    assert np.linalg.norm(sim.frame_pose("block_a")[:3, 3] - released[:3, 3]) < 1e-3
    # grasping by a frame off the robot is refused, naming the frames that can grasp
    with pytest.raises(SimError, match="not on the robot's moving links") as error:
        sim.grasp("block_b", "table")
    assert "grasp" in str(error.value)
    with pytest.raises(SimError, match="not a movable object"):
        sim.follow_parent("table", "grasp")
    with pytest.raises(SimError, match="unknown parent frame 'nowhere'"):
        sim.follow_parent("block_b", "nowhere")


def test_objects_start_grasped_when_the_scene_has_them_in_hand(
    gantry: SimModel, cache: Path
) -> None:
    graph = gantry.graph.reparent("block_b", "grasp")
    model = build_model(graph, SimOptions(cache_dir=cache, gains=parse_gains(GANTRY_GAINS)))
    sim = Simulation(model)
    assert sim.attached("block_b") == "lift"
    before = relative(sim.frame_pose("grasp"), sim.frame_pose("block_b"))
    sim.step(1000)  # hanging in the air: the weld holds it against gravity
    after = relative(sim.frame_pose("grasp"), sim.frame_pose("block_b"))
    assert np.linalg.norm(after[:3, 3] - before[:3, 3]) < 1e-3


def test_reset_restores_the_start(gantry: SimModel) -> None:
    sim = Simulation(gantry)
    poses0 = np.zeros((2, 7))
    sim.read_objects(poses0)
    p0, _, _ = joints(sim)
    sim.set_targets(sim.targets_of({"carriage": 0.3}))
    sim.grasp("block_b", "grasp")
    sim.step(500)
    sim.reset()
    p, v, _ = joints(sim)
    poses = np.zeros((2, 7))
    sim.read_objects(poses)
    np.testing.assert_array_equal(p, p0)
    np.testing.assert_array_equal(poses, poses0)
    assert not v.any() and sim.time == 0.0 and sim.steps == 0
    assert sim.attached("block_b") is None
    np.testing.assert_array_equal(sim.targets, gantry.start.vector)
    # poses are rows x y z qx qy qz qw in the root frame
    T = gantry.graph.T_world("block_a")
    np.testing.assert_allclose(poses[0, :3], T[:3, 3])
    np.testing.assert_allclose(poses[0, 3:], [0, 0, 0, 1])


def test_readings_and_stepping_allocate_nothing(baxter: SimModel) -> None:
    sim = Simulation(baxter)
    n = len(sim.joint_names)
    p, v, e = np.zeros(n), np.zeros(n), np.zeros(n)
    poses = np.zeros((len(sim.object_names), 7))
    targets = np.array(sim.targets)
    for _ in range(10):  # warm up
        sim.set_targets(targets)
        sim.step(1)
        sim.read_joints(p, v, e)
        sim.read_objects(poses)
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for _ in range(500):
        sim.set_targets(targets)
        sim.step(1)
        sim.read_joints(p, v, e)
        sim.read_objects(poses)
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    grown = sum(s.size_diff for s in after.compare_to(before, "filename") if s.size_diff > 0)
    assert grown < 4096


def test_joints_with_an_offset_report_their_variable(tmp_path: Path) -> None:
    from tmkit.scene.compose import load_scene

    scene = tmp_path / "offset.robray"
    scene.write_text(
        "frame post { translation [0, 0, 0.5];\n"
        "    geometry { shape box; dimension [0.1, 0.1, 0.1]; } }\n"
        "frame hinge { parent post; type revolute; axis [0, 0, 1]; offset 0.1; limits [-1, 1];\n"
        "    translation [0, 0, 0.1]; geometry { shape box; dimension [0.3, 0.02, 0.02]; } }\n"
        "frame tip { parent hinge; translation [0.15, 0, 0]; }\n"
    )
    graph = load_scene([scene], load_meshes=False)
    sim = Simulation(build_model(graph, SimOptions(cache_dir=tmp_path / "c")))
    sim.set_targets(sim.targets_of({"hinge": 0.3}))
    sim.step(2000)
    p, _, _ = joints(sim)
    assert p[0] == pytest.approx(0.3, abs=1e-3)  # the variable, not the angle (0.4)
    hinge = sim.model.tables.joints[0]
    assert sim.data.qpos[hinge.qpos] == pytest.approx(0.4, abs=1e-3)
    expected = graph.T_world("tip", graph.variables.configuration({"hinge": float(p[0])}))
    np.testing.assert_allclose(sim.frame_pose("tip"), expected, atol=1e-6)
