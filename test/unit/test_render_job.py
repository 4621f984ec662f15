"""The render job end to end on the gantry: from a plan file and from a recording it writes
the contact sheet, the GIF (as many frames as the schedule, played at its rate) and, for
recordings, the plots; the same input gives the same bytes; a failure leaves earlier
outputs as they were and no partial files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from support.render_recordings import write_run
from support.sim_scenes import GANTRY
from test_render_plan_replay import PLAN

from tmkit.render import RenderError, RenderOptions, SheetLayout, View
from tmkit.render.frames import FrameRenderer
from tmkit.render.job import render_plan_file, render_recording
from tmkit.scene import load_scene

OPTIONS = RenderOptions(
    fps=5.0, max_frames=40, view=View(160, 120), sheet=SheetLayout(tile_width=120)
)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    directory = tmp_path_factory.mktemp("inputs")
    (directory / "gantry.robray").write_text(GANTRY)
    (directory / "pick.tmp").write_text(PLAN)
    return directory / "pick.tmp", directory / "gantry.robray"


def _frames(path: Path) -> list[tuple[np.ndarray, int]]:
    image = Image.open(path)
    out = []
    for i in range(image.n_frames):
        image.seek(i)
        out.append((np.array(image.convert("RGB")), int(image.info["duration"])))
    return out


def test_a_plan_file_becomes_a_sheet_and_a_video(inputs: tuple[Path, Path], tmp_path: Path) -> None:
    plan, scene = inputs
    seen: list[tuple[str, int, int]] = []
    report = render_plan_file(plan, [scene], tmp_path, OPTIONS, progress=lambda *a: seen.append(a))
    assert [p.name for p in report.outputs] == ["key_frames.png", "execution.gif"]
    assert len(report.key_frames) == 4 and report.frames == min(40, int(report.duration * 5) + 1)
    frames = _frames(tmp_path / "execution.gif")
    assert sum(d for _, d in frames) == report.frames * 200  # 5 frames/s: 200 ms each
    spacing = report.duration / (report.frames - 1) if report.frames == 40 else 0.2
    assert report.speedup == pytest.approx(spacing / 0.2)
    assert frames[0][0].shape == (120, 160, 3)
    sheet = Image.open(tmp_path / "key_frames.png")
    assert sheet.size[0] == 4 * (120 + 10) + 10
    assert seen[-1] == ("video", report.frames, report.frames)
    assert ("key frames", 4, 4) in seen
    assert any("need a recording" in note for note in report.notes)
    assert report.seconds_per_picture > 0 and report.max_tracking_error is None


def test_the_first_video_frame_is_the_initial_key_frame(
    inputs: tuple[Path, Path], tmp_path: Path
) -> None:
    plan, scene = inputs
    render_plan_file(plan, [scene], tmp_path, OPTIONS)
    first = _frames(tmp_path / "execution.gif")[0][0]
    graph = load_scene([scene], load_meshes=False)
    from tmkit.plan import read_plan
    from tmkit.render.plan_replay import replay_plan

    timeline = replay_plan(read_plan(plan), graph)
    with FrameRenderer(graph, timeline.objects, OPTIONS.view) as renderer:
        from tmkit.render.timeline import frame_schedule

        schedule = frame_schedule(timeline.duration, OPTIONS.fps, OPTIONS.max_frames)
        renderer.fit([*timeline.key_states(), *(timeline.state_at(t) for t in schedule.times)])
        picture = renderer.render(timeline.state_at(0.0))
    assert np.abs(first.astype(int) - picture).mean() < 3.0  # the same picture, up to the palette


def test_the_same_input_gives_the_same_bytes(inputs: tuple[Path, Path], tmp_path: Path) -> None:
    plan, scene = inputs
    render_plan_file(plan, [scene], tmp_path / "one", OPTIONS)
    render_plan_file(plan, [scene], tmp_path / "two", OPTIONS)
    for name in ("key_frames.png", "execution.gif"):
        assert (tmp_path / "one" / name).read_bytes() == (tmp_path / "two" / name).read_bytes()


def test_a_recording_also_gives_the_plots(tmp_path: Path, inputs: tuple[Path, Path]) -> None:
    _, scene = inputs
    recording = write_run(tmp_path / "run.mcap", load_scene([scene], load_meshes=False))
    out = tmp_path / "out"
    report = render_recording(recording, out, OPTIONS)
    assert [p.name for p in report.outputs] == [
        "key_frames.png",
        "execution.gif",
        "tracking_error.png",
        "loop_timing.png",
    ]
    assert report.max_tracking_error == pytest.approx(0.002, rel=1e-3)
    assert report.overruns == 4 and report.notes == ()
    again = render_recording(recording, tmp_path / "again", OPTIONS)
    for path in report.outputs:
        assert path.read_bytes() == (tmp_path / "again" / path.name).read_bytes()
    assert again.key_frames == report.key_frames


def test_a_failure_leaves_earlier_outputs_and_no_partial_files(
    inputs: tuple[Path, Path], tmp_path: Path
) -> None:
    plan, scene = inputs
    render_plan_file(plan, [scene], tmp_path, OPTIONS)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}

    def interrupt(what: str, done: int, total: int) -> None:
        if what == "video" and done == 3:
            raise KeyboardInterrupt

    slower = RenderOptions(fps=2.0, max_frames=40, view=View(200, 150), sheet=OPTIONS.sheet)
    with pytest.raises(KeyboardInterrupt):
        render_plan_file(plan, [scene], tmp_path, slower, progress=interrupt)
    after = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert set(after) == set(before)  # no temporary files left behind
    assert after["execution.gif"] == before["execution.gif"]  # the old video is intact
    # the sheet was finished (and replaced) before the video was interrupted
    assert after["key_frames.png"] != before["key_frames.png"]


def test_a_plan_needs_its_scene(inputs: tuple[Path, Path], tmp_path: Path) -> None:
    plan, _ = inputs
    with pytest.raises(RenderError, match="no scene files were given"):
        render_plan_file(plan, [], tmp_path, OPTIONS)
    assert list(tmp_path.iterdir()) == []
