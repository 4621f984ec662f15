"""A recording as a timeline: real messages (rclpy-serialized, written by the project's
MCAP writer) decoded by the recording's own schemas; configurations follow /joint_states,
objects the simulation's measured poses (else the scene graph through the reparent events),
key frames sit at the reparent events labelled with the executing step's action (or the
plan's), the span is the execution's; recordings missing what is needed are clear errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support.render_recordings import (
    FEEDBACK_SPAN,
    GRASP_AT,
    MEASURED_OFFSET,
    OVERRUNS,
    PICK,
    PLACE,
    RELEASE_AT,
    STATE_ERROR,
    RunSpec,
    carriage_at,
    kinematic_poses,
    lift_at,
    write_run,
)
from support.sim_scenes import gantry_scene

from tmkit.bag.errors import BagError, NotMcapError
from tmkit.plan import parse_plan
from tmkit.render.decode import decodable_schema
from tmkit.render.errors import RenderError
from tmkit.render.recorded import RecordedRun, RecordingSettings, read_run
from tmkit.render.timeline import KeyKind
from tmkit.scene import SceneGraph
from tmkit.scene.transforms import from_translation_quaternion

MARGIN = 0.5


@pytest.fixture(scope="module")
def graph(tmp_path_factory: pytest.TempPathFactory) -> SceneGraph:
    return gantry_scene(tmp_path_factory.mktemp("gantry"))


@pytest.fixture(scope="module")
def recording(graph: SceneGraph, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_run(tmp_path_factory.mktemp("run") / "run.mcap", graph)


@pytest.fixture(scope="module")
def run(recording: Path) -> RecordedRun:
    return read_run(recording, settings=RecordingSettings(margin=MARGIN))


def _T(pose: np.ndarray) -> np.ndarray:
    return from_translation_quaternion(pose[:3], pose[3:])


def test_the_span_is_the_execution_widened_by_the_margin(run: RecordedRun) -> None:
    timeline = run.timeline
    start = FEEDBACK_SPAN[0] - MARGIN
    assert timeline.duration == pytest.approx(FEEDBACK_SPAN[1] - FEEDBACK_SPAN[0] + 2 * MARGIN)
    assert run.start_ns % 1_000_000_000 == pytest.approx(start * 1e9, abs=1e6)
    steps = np.diff(timeline.times)
    assert np.all(steps > 0) and np.allclose(steps, 0.02, atol=1e-3)


def test_whole_covers_every_joint_state(recording: Path) -> None:
    whole = read_run(recording, settings=RecordingSettings(whole=True))
    assert whole.timeline.duration == pytest.approx(5.0)


def test_configurations_follow_the_joint_states(run: RecordedRun) -> None:
    timeline = run.timeline
    offset = FEEDBACK_SPAN[0] - MARGIN
    carriage = timeline.graph.variables.index_of("carriage")
    lift = timeline.graph.variables.index_of("lift")
    for i in range(0, len(timeline.times), 7):
        t = float(timeline.times[i]) + offset
        assert timeline.configurations[i, carriage] == pytest.approx(carriage_at(t), abs=1e-9)
        assert timeline.configurations[i, lift] == pytest.approx(lift_at(t), abs=1e-9)


def test_key_frames_are_the_reparents_labelled_with_the_executing_action(
    run: RecordedRun,
) -> None:
    keys = run.timeline.key_frames
    offset = FEEDBACK_SPAN[0] - MARGIN
    assert [k.kind for k in keys] == [
        KeyKind.INITIAL,
        KeyKind.GRASP,
        KeyKind.RELEASE,
        KeyKind.FINAL,
    ]
    assert keys[1].time == pytest.approx(GRASP_AT - offset, abs=1e-9)
    assert keys[2].time == pytest.approx(RELEASE_AT - offset, abs=1e-9)
    assert (keys[1].label, keys[1].frame, keys[1].new_parent) == (PICK, "block_a", "grasp")
    assert (keys[2].label, keys[2].frame, keys[2].new_parent) == (PLACE, "block_a", "table")


def test_a_plan_labels_key_frames_where_its_reparents_match(recording: Path) -> None:
    plan = parse_plan("a TAKE block_a\nr block_a grasp\na LEAVE block_a\nr block_a shelf\n")
    keys = read_run(recording, plan=plan).timeline.key_frames
    assert keys[1].label == "TAKE block_a"  # matches the recorded grasp
    assert keys[2].label == PLACE  # the plan's second reparent differs: feedback labels it


def test_objects_follow_the_measured_poses(graph: SceneGraph, run: RecordedRun) -> None:
    timeline = run.timeline
    offset = FEEDBACK_SPAN[0] - MARGIN
    block = timeline.objects.index("block_a")
    for i in range(0, len(timeline.times), 11):
        t = float(timeline.times[i]) + offset
        # the 100 Hz poses are read at or before each sample
        expected = kinematic_poses(graph, np.floor(t * 100 + 1e-6) / 100)["block_a"]
        got = _T(timeline.object_poses[i, block])
        assert got[0, 3] == pytest.approx(expected[0, 3] + MEASURED_OFFSET, abs=1e-9)
        assert np.allclose(got[1:3, 3], expected[1:3, 3], atol=1e-9)


def test_without_measured_poses_objects_follow_the_scene_graph(
    graph: SceneGraph, tmp_path: Path
) -> None:
    path = write_run(tmp_path / "run.mcap", graph, RunSpec(object_poses=False))
    timeline = read_run(path, settings=RecordingSettings(whole=True)).timeline
    block = timeline.objects.index("block_a")
    for i in range(0, len(timeline.times), 9):
        t = float(timeline.times[i])
        # the joint state taken at or after the sample's time drives it: compare at it
        expected = kinematic_poses(graph, t)["block_a"]
        assert np.allclose(_T(timeline.object_poses[i, block]), expected, atol=1e-9)


def test_the_scene_comes_from_the_recording(graph: SceneGraph, run: RecordedRun) -> None:
    recorded = run.timeline.graph
    assert recorded.names() == graph.names()
    assert recorded.variables.names == graph.variables.names
    for name in graph.names():
        a, b = graph[name], recorded[name]
        assert a.parent == b.parent and a.joint == b.joint
        assert np.allclose(a.T_parent_frame, b.T_parent_frame, atol=1e-12)
        assert [g.shape for g in a.geometry] == [g.shape for g in b.geometry]
        assert [g.types for g in a.geometry] == [g.types for g in b.geometry]
    assert recorded.allowed_collisions == graph.allowed_collisions


def test_tracking_and_loop_series_are_decoded(run: RecordedRun) -> None:
    tracking, loop = run.tracking, run.loop
    assert tracking is not None and loop is not None
    assert tracking.joint_names == ("carriage", "lift")
    # while following (inside the feedback span) the largest error is on the carriage
    assert tracking.max_abs_error == pytest.approx(STATE_ERROR, rel=1e-3)
    assert tracking.worst_joint == "carriage"
    assert tracking.max_workspace_error == pytest.approx(0.001 * FEEDBACK_SPAN[1], rel=1e-6)
    assert tracking.holding[0] and not tracking.holding[len(tracking.holding) // 2]
    assert loop.overruns.tolist() == list(OVERRUNS)
    assert loop.overruns_in_run == sum(OVERRUNS) and loop.total_overruns == sum(OVERRUNS)
    assert loop.worst_p99 == pytest.approx(0.0014)
    assert loop.target_period == 0.001 and loop.scheduling == "SCHED_OTHER (test)"


def test_reading_is_deterministic(recording: Path, run: RecordedRun) -> None:
    again = read_run(recording, settings=RecordingSettings(margin=MARGIN))
    assert np.array_equal(again.timeline.configurations, run.timeline.configurations)
    assert np.array_equal(again.timeline.object_poses, run.timeline.object_poses)
    assert again.timeline.key_frames == run.timeline.key_frames


def test_a_recording_without_joint_states_says_so(graph: SceneGraph, tmp_path: Path) -> None:
    path = write_run(tmp_path / "run.mcap", graph, RunSpec(joint_states=False))
    with pytest.raises(RenderError) as caught:
        read_run(path)
    text = str(caught.value)
    assert str(path) in text and "has no /joint_states messages" in text
    assert "/scene/graph" in text  # what it does hold


def test_a_recording_without_the_scene_needs_scene_files(graph: SceneGraph, tmp_path: Path) -> None:
    path = write_run(tmp_path / "run.mcap", graph, RunSpec(scene_graph=False))
    with pytest.raises(RenderError, match="has no /scene/graph message") as caught:
        read_run(path)
    assert "--scene FILES" in str(caught.value)
    assert read_run(path, scene=graph).timeline.graph is graph


def test_joint_states_of_another_robot_are_refused(graph: SceneGraph, tmp_path: Path) -> None:
    path = write_run(tmp_path / "run.mcap", graph, RunSpec(joint_names=("elbow", "wrist")))
    with pytest.raises(RenderError, match="name none of the scene's variables") as caught:
        read_run(path)
    assert "carriage, lift" in str(caught.value)


def test_files_that_are_not_recordings_are_bag_errors(tmp_path: Path) -> None:
    with pytest.raises(BagError, match="no such file"):
        read_run(tmp_path / "missing.mcap")
    text = tmp_path / "plan.mcap"
    text.write_text("a PICK-UP\n")
    with pytest.raises(NotMcapError, match="not an MCAP file"):
        read_run(text)


def test_action_type_names_are_made_decodable() -> None:
    name, text = decodable_schema(
        "tmkit_interfaces/action/Execute_FeedbackMessage",
        "unique_identifier_msgs/UUID goal_id\nExecute_Feedback feedback\n"
        + "=" * 80
        + "\nMSG: tmkit_interfaces/Execute_Feedback\nuint32 step\nstring action\n",
    )
    assert name == "tmkit_interfaces/action/ExecuteFeedbackMessage"
    assert "ExecuteFeedback feedback" in text and "MSG: tmkit_interfaces/ExecuteFeedback" in text
    assert "unique_identifier_msgs/UUID goal_id" in text  # other names untouched
    assert decodable_schema("std_msgs/msg/String", "string data\n") == (
        "std_msgs/msg/String",
        "string data\n",
    )


def test_a_recorded_baxter_scene_is_drawn_with_its_meshes(tmp_path: Path) -> None:
    from support.render_recordings import write_snapshot
    from support.sim_scenes import BAXTER_SCENE

    from tmkit.render.frames import FrameRenderer, View
    from tmkit.scene import load_scene

    graph = load_scene([BAXTER_SCENE], load_meshes=False)
    run = read_run(write_snapshot(tmp_path / "baxter.mcap", graph))
    recorded = run.timeline.graph
    assert len(recorded) == len(graph) and recorded.variables.names == graph.variables.names
    meshes = [g.shape for f in recorded.frames() for g in f.geometry if g.shape.kind.name == "MESH"]
    assert meshes and all(m.uri.startswith("package://") for m in meshes)
    with FrameRenderer(recorded, run.timeline.objects, View(160, 120)) as renderer:
        state = run.timeline.state_at(0.0)
        renderer.fit([state])
        picture = renderer.render(state)
    red = (picture[..., 0] > 120) & (picture[..., 1] < 60) & (picture[..., 2] < 60)
    assert red.sum() > 200  # the Baxter's red arms, drawn from its meshes
