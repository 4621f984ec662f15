"""Timelines: states between samples are the samples' blend (configurations linear, poses
by position and the shorter quaternion arc), clamped outside; bad samples are refused;
frame schedules play in real time when they can and spread max_frames evenly when not."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from support.sim_scenes import gantry_scene

from tmkit.render.errors import RenderError
from tmkit.render.timeline import (
    KeyFrame,
    KeyKind,
    Timeline,
    blend_poses,
    frame_schedule,
)
from tmkit.scene import SceneGraph
from tmkit.scene.transforms import quaternion_to_matrix


@pytest.fixture(scope="module")
def graph(tmp_path_factory: pytest.TempPathFactory) -> SceneGraph:
    return gantry_scene(tmp_path_factory.mktemp("gantry"))


def _unit(q: np.ndarray) -> np.ndarray:
    return q / np.linalg.norm(q)


def _timeline(graph: SceneGraph, n: int = 5, seed: int = 0) -> Timeline:
    rng = np.random.default_rng(seed)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.01, 0.5, n - 1)])
    q = rng.uniform(-0.5, 0.0, (n, len(graph.variables)))
    poses = np.zeros((n, 2, 7))
    poses[:, :, :3] = rng.normal(size=(n, 2, 3))
    poses[:, :, 3:] = np.apply_along_axis(_unit, 2, rng.normal(size=(n, 2, 4)))
    keys = (KeyFrame(0.0, KeyKind.INITIAL, "initial state"),)
    return Timeline(graph, times, q, ("block_a", "block_b"), poses, keys, "test")


def test_states_at_sample_times_are_the_samples(graph: SceneGraph) -> None:
    timeline = _timeline(graph)
    for i, t in enumerate(timeline.times):
        state = timeline.state_at(float(t))
        assert np.allclose(state.configuration, timeline.configurations[i])
        assert np.allclose(state.object_poses[:, :3], timeline.object_poses[i, :, :3])
        # the same rotation (a quaternion and its negative are one rotation)
        for k in range(2):
            R = quaternion_to_matrix(state.object_poses[k, 3:])
            assert np.allclose(R, quaternion_to_matrix(timeline.object_poses[i, k, 3:]))


@given(u=st.floats(0.0, 1.0), seed=st.integers(0, 1000))
def test_poses_blend_by_position_and_the_shorter_arc(u: float, seed: int) -> None:
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=(2, 3, 7))
    a[:, 3:] = np.apply_along_axis(_unit, 1, a[:, 3:])
    b[:, 3:] = np.apply_along_axis(_unit, 1, b[:, 3:])
    blended = blend_poses(a, b, u)
    assert np.allclose(blended[:, :3], (1 - u) * a[:, :3] + u * b[:, :3])
    assert np.allclose(np.linalg.norm(blended[:, 3:], axis=1), 1.0)
    # along the shorter arc: never further (in angle) from both ends than they are apart
    for k in range(3):
        ends = abs(float(np.dot(a[k, 3:], b[k, 3:])))
        to_a = abs(float(np.dot(blended[k, 3:], a[k, 3:])))
        to_b = abs(float(np.dot(blended[k, 3:], b[k, 3:])))
        assert to_a >= ends - 1e-9 and to_b >= ends - 1e-9


def test_interpolated_configuration_lies_between_neighbours(graph: SceneGraph) -> None:
    timeline = _timeline(graph, n=8, seed=3)
    t0, t1 = float(timeline.times[2]), float(timeline.times[3])
    for u in (0.25, 0.5, 0.75):
        state = timeline.state_at(t0 + u * (t1 - t0))
        expected = (1 - u) * timeline.configurations[2] + u * timeline.configurations[3]
        assert np.allclose(state.configuration, expected)


def test_times_outside_the_timeline_clamp_to_its_ends(graph: SceneGraph) -> None:
    timeline = _timeline(graph)
    assert np.array_equal(timeline.state_at(-5.0).configuration, timeline.configurations[0])
    assert np.array_equal(timeline.state_at(1e9).configuration, timeline.configurations[-1])
    assert timeline.state_at(1e9).time == timeline.duration


def test_arrays_are_read_only(graph: SceneGraph) -> None:
    timeline = _timeline(graph)
    with pytest.raises(ValueError):
        timeline.configurations[0, 0] = 1.0
    with pytest.raises(ValueError):
        timeline.times[0] = 1.0


@pytest.mark.parametrize(
    ("times", "what"),
    [([0.0, 0.0, 1.0], "start at 0 and increase"), ([0.5, 1.0, 2.0], "start at 0")],
)
def test_bad_sample_times_are_refused(graph: SceneGraph, times: list[float], what: str) -> None:
    good = _timeline(graph, n=3)
    with pytest.raises(RenderError, match=what):
        Timeline(
            graph, np.array(times), good.configurations, good.objects, good.object_poses, (), "x"
        )


def test_shapes_must_match_the_scene(graph: SceneGraph) -> None:
    good = _timeline(graph, n=3)
    with pytest.raises(RenderError, match="one value per variable"):
        Timeline(
            graph, good.times, good.configurations[:, :1], good.objects, good.object_poses, (), "x"
        )
    with pytest.raises(RenderError, match=r"\(3, 1, 7\)"):
        Timeline(graph, good.times, good.configurations, ("block_a",), good.object_poses, (), "x")
    bad = np.array(good.configurations)
    bad[1, 0] = math.nan
    with pytest.raises(RenderError, match="not finite"):
        Timeline(graph, good.times, bad, good.objects, good.object_poses, (), "x")


@given(duration=st.floats(0.0, 200.0), fps=st.floats(0.5, 30.0), max_frames=st.integers(1, 500))
def test_frame_schedules(duration: float, fps: float, max_frames: int) -> None:
    schedule = frame_schedule(duration, fps, max_frames)
    times = schedule.times
    assert 1 <= len(times) <= max_frames
    assert times[0] == 0.0 and times[-1] <= duration + 1e-9
    if len(times) > 1:
        steps = np.diff(times)
        assert np.allclose(steps, steps[0])
    real_time = math.floor(duration * fps + 1e-9) + 1 <= max_frames
    if real_time:  # every 1/fps s, to the end
        assert schedule.speedup == pytest.approx(1.0) or len(times) == 1
        assert duration - times[-1] < 1.0 / fps + 1e-9
    else:  # a time-lapse of exactly max_frames frames ending at the end
        assert len(times) == max_frames
        if max_frames > 1:
            assert times[-1] == pytest.approx(duration)
            assert schedule.speedup > 1.0 - 1e-9


@pytest.mark.parametrize(
    ("args", "what"),
    [
        ((10.0, 0.0, 10), "frame rate"),
        ((10.0, 500.0, 10), "frame rate"),
        ((10.0, 10.0, 0), "max_frames"),
        ((math.inf, 10.0, 10), "duration"),
        ((10.0, 60.0, 10), "fps <= 50"),
    ],
)
def test_bad_schedules_name_what_is_wrong(args: tuple[float, float, int], what: str) -> None:
    with pytest.raises(RenderError, match=what):
        frame_schedule(*args)


def test_key_frame_events_say_what_happens() -> None:
    grasp = KeyFrame(
        1.0, KeyKind.GRASP, "PICK-UP glass_1 shelf 0 1", "glass_1", "end_effector_grasp"
    )
    assert grasp.event == "grasp glass_1 (end_effector_grasp)"
    assert KeyFrame(0.0, KeyKind.INITIAL, "initial state").event == "initial state"
