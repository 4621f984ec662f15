"""Pictures of scene states (MuJoCo, EGL on the CPU): joints and objects go where the state
puts them, the fitted camera keeps every drawn point in view at any aspect and is tight,
pictures are deterministic, unknown cameras and sizes name what is valid."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support.sim_scenes import gantry_scene

from tmkit.render.camera import drawn_points, fitted_view
from tmkit.render.errors import RenderError
from tmkit.render.frames import FrameRenderer, View, parse_size
from tmkit.render.plan_replay import movable_objects, pose_row
from tmkit.render.timeline import SceneState
from tmkit.scene import SceneGraph
from tmkit.scene.transforms import from_translation_rpy, quaternion_to_matrix
from tmkit.sim.camera import look_at


@pytest.fixture(scope="module")
def graph(tmp_path_factory: pytest.TempPathFactory) -> SceneGraph:
    return gantry_scene(tmp_path_factory.mktemp("gantry"))


@pytest.fixture(scope="module")
def renderer(graph: SceneGraph, tmp_path_factory: pytest.TempPathFactory) -> FrameRenderer:
    objects = movable_objects(graph, "moveable")
    r = FrameRenderer(graph, objects, View(320, 240), cache_dir=tmp_path_factory.mktemp("cache"))
    yield r
    r.close()


def _state(
    graph: SceneGraph, carriage: float, lift: float, block_T: np.ndarray | None
) -> SceneState:
    q = graph.variables.configuration({"carriage": carriage, "lift": lift})
    objects = movable_objects(graph, "moveable")
    poses = np.array([pose_row(graph.T_world(n, q)) for n in objects])
    if block_T is not None:
        poses[objects.index("block_a")] = pose_row(block_T)
    return SceneState(0.0, q.vector, poses)


def _red(picture: np.ndarray) -> np.ndarray:
    return (picture[..., 0] > 150) & (picture[..., 1] < 80) & (picture[..., 2] < 80)


def test_joints_and_objects_go_where_the_state_puts_them(
    graph: SceneGraph, renderer: FrameRenderer
) -> None:
    import mujoco

    T_block = from_translation_rpy((0.3, -0.2, 0.7), (0.3, -0.2, 1.1))
    state = _state(graph, 0.25, -0.4, T_block)
    m = renderer.model.mj_model
    data = mujoco.MjData(m)
    data.qpos[:] = renderer.qpos(state)
    mujoco.mj_kinematics(m, data)
    tables = renderer.model.tables
    body = tables.bodies["block_a"]
    assert np.allclose(data.xpos[body], T_block[:3, 3], atol=1e-12)
    assert np.allclose(data.xmat[body].reshape(3, 3), T_block[:3, :3], atol=1e-9)
    # the grasp frame's site is where the scene graph has it at that configuration
    site = tables.sites["grasp"]
    expected = graph.T_world("grasp", graph.variables.configuration(state.configuration))
    assert np.allclose(data.site_xpos[site], expected[:3, 3], atol=1e-9)


def test_moving_the_block_moves_its_pixels(graph: SceneGraph, renderer: FrameRenderer) -> None:
    here = _state(graph, 0.0, 0.0, None)
    lifted = np.array(graph.T_world("block_a", graph.variables.default()))
    lifted[2, 3] += 0.25
    there = _state(graph, 0.0, 0.0, lifted)
    renderer.fit([here, there])
    a, b = renderer.render(here), renderer.render(there)
    assert a.shape == (240, 320, 3) and a.dtype == np.uint8
    rows_a, rows_b = np.nonzero(_red(a))[0], np.nonzero(_red(b))[0]
    assert rows_a.size > 10 and rows_b.size > 10
    assert rows_b.mean() < rows_a.mean() - 5  # higher in the picture


def test_pictures_are_deterministic(graph: SceneGraph, renderer: FrameRenderer) -> None:
    state = _state(graph, 0.2, -0.3, None)
    first = renderer.render(state)
    assert np.array_equal(first, renderer.render(state))
    other = FrameRenderer(graph, movable_objects(graph, "moveable"), View(320, 240))
    try:
        other.fit([_state(graph, 0.0, 0.0, None)])
        renderer.fit([_state(graph, 0.0, 0.0, None)])
        assert np.array_equal(other.render(state), renderer.render(state))
    finally:
        other.close()


def test_the_fitted_camera_sees_an_object_far_out(
    graph: SceneGraph, renderer: FrameRenderer
) -> None:
    far = np.array(graph.T_world("block_a", graph.variables.default()))
    far[:3, 3] = (1.5, -1.0, 0.5)
    states = [_state(graph, 0.0, 0.0, None), _state(graph, 0.0, 0.0, far)]
    renderer.fit(states)
    assert _red(renderer.render(states[1])).sum() > 3
    points = drawn_points(renderer.model.mj_model, (renderer.qpos(s) for s in states))
    assert points.shape[1] == 3 and np.all(np.isfinite(points))


def _in_view(
    points: np.ndarray, eye: np.ndarray, quat_wxyz: np.ndarray, fovy: float, aspect: float
) -> np.ndarray:
    w, x, y, z = quat_wxyz
    R = quaternion_to_matrix((x, y, z, w))
    local = (points - eye) @ R  # camera coordinates: x right, y up, z back
    depth = -local[:, 2]
    tan_y = math.tan(math.radians(fovy) / 2)
    return np.stack(
        [local[:, 0] / (depth * tan_y * aspect), local[:, 1] / (depth * tan_y), depth], 1
    )


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 10**6),
    width=st.integers(50, 1920),
    height=st.integers(50, 1080),
    fovy=st.floats(20.0, 90.0),
)
def test_fitted_views_hold_every_point_and_are_tight(
    seed: int, width: int, height: int, fovy: float
) -> None:
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(rng.integers(1, 200), 3)) * rng.uniform(0.01, 5.0, 3)
    eye, quat = fitted_view(points, fovy, width, height, margin=1.0)
    view = _in_view(points, eye, quat, fovy, width / height)
    assert np.all(view[:, 2] > 0)  # in front of the camera
    assert np.all(np.abs(view[:, :2]) <= 1 + 1e-9)
    # tight: some point touches the edge of the binding axis (unless the near limit binds)
    assert np.max(np.abs(view[:, :2])) == pytest.approx(1.0, abs=1e-6) or np.min(view[:, 2]) < 0.06
    # looking along the simulation's overview direction
    w, x, y, z = quat
    back = quaternion_to_matrix((x, y, z, w))[:, 2]
    assert np.allclose(back, look_at((1.6, 1.0, 1.1), (0, 0, 0))[:, 2])


def test_a_margin_leaves_room_at_the_edges() -> None:
    points = np.random.default_rng(1).normal(size=(50, 3))
    eye, quat = fitted_view(points, 45.0, 640, 480, margin=1.2)
    view = _in_view(points, eye, quat, 45.0, 640 / 480)
    assert np.max(np.abs(view[:, :2])) == pytest.approx(1 / 1.2, rel=1e-6)


def test_unknown_cameras_list_the_cameras(graph: SceneGraph) -> None:
    with pytest.raises(RenderError, match="unknown camera 'side'") as caught:
        FrameRenderer(graph, (), View(camera="side"))
    assert "fit" in str(caught.value) and "overview" in str(caught.value)


def test_the_overview_camera_is_the_simulations(graph: SceneGraph) -> None:
    r = FrameRenderer(graph, movable_objects(graph, "moveable"), View(160, 120, "overview"))
    try:
        before = np.array(r.model.mj_model.cam_pos)
        r.fit([_state(graph, 0.3, -0.5, None)])  # no effect for a named camera
        assert np.array_equal(before, r.model.mj_model.cam_pos)
        assert r.render(_state(graph, 0.0, 0.0, None)).shape == (120, 160, 3)
    finally:
        r.close()


@pytest.mark.parametrize(
    ("text", "size"),
    [("640x480", (640, 480)), ("320×240", (320, 240)), ("1920X1080", (1920, 1080))],
)
def test_sizes_parse(text: str, size: tuple[int, int]) -> None:
    assert parse_size(text) == size


@pytest.mark.parametrize("text", ["640", "axb", "0x10", "4000x3000", "640x480x3"])
def test_bad_sizes_say_what_is_expected(text: str) -> None:
    with pytest.raises(RenderError):
        parse_size(text)


def test_antialiasing_samples_are_checked_and_reach_the_model(graph: SceneGraph) -> None:
    with pytest.raises(RenderError, match="samples per pixel"):
        View(samples=9)
    with pytest.raises(RenderError, match="samples per pixel"):
        View(samples=-1)
    r = FrameRenderer(graph, (), View(80, 60, samples=0))
    try:
        assert r.model.mj_model.vis.quality.offsamples == 0
        assert r.render(_state(graph, 0.0, 0.0, None)).shape == (60, 80, 3)
    finally:
        r.close()
