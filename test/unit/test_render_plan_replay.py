"""A plan replayed kinematically: timed as the planner times motions and interpolated as the
controller does, within the velocity limits; a grasped object keeps its pose in the grasp
frame until released and then stays put; key frames sit at the reparents and carry the
step's action; a plan naming what the scene lacks is an error at its line and column."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support.sim_scenes import gantry_scene

from tmkit.control.interpolation import TrajectoryInterpolator, TrajectoryPoints
from tmkit.motion.result import timing_limits
from tmkit.motion.settings import MotionSettings
from tmkit.motion.timing import time_parametrize
from tmkit.plan import parse_plan
from tmkit.render.errors import RenderError
from tmkit.render.plan_replay import ReplaySettings, replay_plan
from tmkit.render.timeline import KeyKind, Timeline
from tmkit.scene import SceneGraph
from tmkit.scene.transforms import from_translation_quaternion, inverse

#: The gantry picks block_a from the table and puts it down 0.4 m further in -x.
PLAN = """\
# Start configuration
m carriage lift
p 0 0
a PICK-UP block_a table 1 0
m carriage lift
p 0 0
p 0.1 0
p 0.1 -0.39
r block_a grasp
m carriage lift
p 0.1 -0.39
p 0.1 -0.2
p -0.3 -0.2
a PUT-DOWN block_a table -3 0
m carriage lift
p -0.3 -0.2
p -0.3 -0.39
r block_a table
m carriage lift
p -0.3 -0.39
p -0.3 0
"""


@pytest.fixture(scope="module")
def graph(tmp_path_factory: pytest.TempPathFactory) -> SceneGraph:
    return gantry_scene(tmp_path_factory.mktemp("gantry"))


@pytest.fixture(scope="module")
def timeline(graph: SceneGraph) -> Timeline:
    return replay_plan(parse_plan(PLAN, "pick.tmp"), graph, source="pick.tmp", text=PLAN)


def _T(pose: np.ndarray) -> np.ndarray:
    return from_translation_quaternion(pose[:3], pose[3:])


def test_key_frames_are_the_reparents_labelled_with_their_actions(timeline: Timeline) -> None:
    keys = timeline.key_frames
    assert [k.kind for k in keys] == [
        KeyKind.INITIAL,
        KeyKind.GRASP,
        KeyKind.RELEASE,
        KeyKind.FINAL,
    ]
    assert keys[1].label == "PICK-UP block_a table 1 0"
    assert (keys[1].frame, keys[1].new_parent) == ("block_a", "grasp")
    assert keys[2].label == "PUT-DOWN block_a table -3 0"
    assert (keys[2].frame, keys[2].new_parent) == ("block_a", "table")
    assert keys[0].time == 0.0 and keys[-1].time == timeline.duration
    assert keys[0].time < keys[1].time < keys[2].time < keys[3].time


def test_a_grasped_object_moves_with_the_grasp_frame_and_stays_where_released(
    graph: SceneGraph, timeline: Timeline
) -> None:
    grasp_t, release_t = timeline.key_frames[1].time, timeline.key_frames[2].time
    table = graph.variables
    block = timeline.objects.index("block_a")
    held, before, after = [], [], []
    for t in np.linspace(0.0, timeline.duration, 400):
        state = timeline.state_at(float(t))
        T_block = _T(state.object_poses[block])
        if grasp_t <= t <= release_t:
            T_grasp = graph.T_world("grasp", table.configuration(state.configuration))
            held.append(inverse(T_grasp) @ T_block)
        elif t < grasp_t:
            before.append(T_block)
        else:
            after.append(T_block)
    assert len(held) > 50 and before and after
    assert max(np.abs(T - held[0]).max() for T in held) < 1e-9
    assert max(np.abs(T - before[0]).max() for T in before) < 1e-12
    assert max(np.abs(T - after[0]).max() for T in after) < 1e-12
    # it moved 0.4 m in -x, and the other block never moved
    assert after[0][0, 3] - before[0][0, 3] == pytest.approx(-0.4, abs=1e-9)
    other = timeline.object_poses[:, timeline.objects.index("block_b")]
    assert np.abs(other - other[0]).max() < 1e-12


def test_motions_are_timed_and_interpolated_as_planner_and_controller_do(
    graph: SceneGraph, timeline: Timeline
) -> None:
    plan = parse_plan(PLAN)
    settings = ReplaySettings()
    names = ("carriage", "lift")
    v_max, a_max = timing_limits(graph.variables, names, MotionSettings())
    t, checked = 0.0, 0
    for step in plan.steps:
        for segment in step.segments:
            if not hasattr(segment, "waypoints"):
                t += settings.reparent_pause
                continue
            timed = time_parametrize(segment.waypoints, v_max, a_max)
            zeros = np.zeros_like(timed.positions)
            reference = TrajectoryInterpolator(
                TrajectoryPoints(timed.times, timed.positions, zeros, zeros)
            )
            p, v, a = np.zeros(2), np.zeros(2), np.zeros(2)
            for s in np.linspace(0.0, timed.duration, 13):
                reference.evaluate(float(s), p, v, a)
                got = timeline.state_at(t + float(s)).configuration
                assert np.allclose(got, p, atol=2e-4)  # samples 20 ms apart, linear between
                checked += 1
            # every waypoint is passed exactly at its time
            for when, point in zip(timed.times, timed.positions, strict=True):
                i = int(np.argmin(np.abs(timeline.times - (t + when))))
                assert timeline.times[i] == pytest.approx(t + when, abs=1e-9)
                assert np.allclose(timeline.configurations[i], point, atol=1e-12)
            t += timed.duration
    assert checked > 50
    assert timeline.duration == pytest.approx(t + settings.final_hold)


def test_velocities_stay_within_the_limits(graph: SceneGraph, timeline: Timeline) -> None:
    v_max, _ = timing_limits(graph.variables, ("carriage", "lift"), MotionSettings())
    speed = np.abs(np.diff(timeline.configurations, axis=0)) / np.diff(timeline.times)[:, None]
    assert np.all(speed <= v_max * 1.001)


def test_a_motion_that_starts_elsewhere_first_moves_there(graph: SceneGraph) -> None:
    text = "m carriage lift\np 0 0\na MOVE\nm carriage lift\np 0.4 -0.3\np 0.4 -0.1\n"
    timeline = replay_plan(parse_plan(text), graph)
    speed = np.abs(np.diff(timeline.configurations, axis=0)) / np.diff(timeline.times)[:, None]
    assert np.all(speed <= 1.001)  # no jump: the default 1 m/s limit holds throughout
    assert np.allclose(timeline.configurations[-1], [0.4, -0.1])


def test_a_plan_without_start_starts_at_the_scene_defaults(graph: SceneGraph) -> None:
    timeline = replay_plan(parse_plan("a WAIT\nr block_b grasp\n"), graph)
    assert np.array_equal(timeline.configurations[0], graph.variables.default().vector)
    assert [k.kind for k in timeline.key_frames] == [KeyKind.INITIAL, KeyKind.GRASP, KeyKind.FINAL]


def test_replays_are_deterministic(graph: SceneGraph, timeline: Timeline) -> None:
    again = replay_plan(parse_plan(PLAN, "pick.tmp"), graph, source="pick.tmp", text=PLAN)
    assert np.array_equal(again.times, timeline.times)
    assert np.array_equal(again.configurations, timeline.configurations)
    assert np.array_equal(again.object_poses, timeline.object_poses)
    assert again.key_frames == timeline.key_frames


@pytest.mark.parametrize(
    ("edit", "message", "line", "column", "expected"),
    [
        (("p 0 0\na PICK", "p 0 0\na PICK"), None, 0, 0, None),  # unchanged: no error
        (
            ("m carriage lift\np 0 0\na", "m carriage elbow\np 0 0\na"),
            "start configuration names variable 'elbow'",
            2,
            12,
            "carriage, lift",
        ),
        (
            (
                "m carriage lift\np 0.1 -0.39\np 0.1 -0.2",
                "m carriage wrist\np 0.1 -0.39\np 0.1 -0.2",
            ),
            "a motion names variable 'wrist'",
            10,
            12,
            "carriage, lift",
        ),
        (
            ("r block_a grasp", "r block_z grasp"),
            "step 1 reparents frame 'block_z'",
            9,
            3,
            "block_a",
        ),
        (
            ("r block_a table", "r block_a shelf"),
            "under 'shelf', a frame the scene does not have",
            18,
            11,
            "world",
        ),
        (
            ("r block_a grasp", "r lift grasp"),
            "cannot reparent 'lift' under 'grasp'",
            9,
            3,
            "fixed",
        ),
    ],
)
def test_plans_naming_what_the_scene_lacks_are_errors_at_their_place(
    graph: SceneGraph,
    edit: tuple[str, str],
    message: str | None,
    line: int,
    column: int,
    expected: str | None,
) -> None:
    text = PLAN.replace(*edit)
    assert text != PLAN or message is None
    plan = parse_plan(text, "bad.tmp")
    if message is None:
        replay_plan(plan, graph, source="bad.tmp", text=text)
        return
    with pytest.raises(RenderError) as caught:
        replay_plan(plan, graph, source="bad.tmp", text=text)
    error = caught.value
    assert message in error.message
    assert error.location is not None
    assert (error.location.file, error.location.line, error.location.column) == (
        "bad.tmp",
        line,
        column,
    )
    assert expected is not None and expected in str(error)


def test_without_the_text_errors_still_name_the_file(graph: SceneGraph) -> None:
    plan = parse_plan(PLAN.replace("r block_a grasp", "r block_z grasp"))
    with pytest.raises(RenderError, match=r"^pick.tmp: step 1 reparents frame 'block_z'"):
        replay_plan(plan, graph, source="pick.tmp")


def test_bad_settings_are_refused() -> None:
    with pytest.raises(RenderError, match="sample_period"):
        ReplaySettings(sample_period=0.0)
    with pytest.raises(RenderError, match="velocity_scale"):
        ReplaySettings(velocity_scale=1.5)


def test_files_read_from_disk_replay_the_same(graph: SceneGraph, tmp_path: Path) -> None:
    from tmkit.plan import read_plan

    path = tmp_path / "pick.tmp"
    path.write_text(PLAN)
    timeline = replay_plan(read_plan(path), graph, source=str(path), text=PLAN)
    assert len(timeline.key_frames) == 4
