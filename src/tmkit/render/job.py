"""The pictures of a run, written to a directory: what ``tmkit render`` and ``tmkit demo`` call.

From a :class:`~tmkit.render.timeline.Timeline` (:func:`render_timeline`), a plan file and
its scene files (:func:`render_plan_file`), or an MCAP recording (:func:`render_recording`),
the job writes, each file atomically:

- ``key_frames.png``: the contact sheet of the key frames (initial state, every grasp and
  release, final state), in the manner of the TMKit paper's Fig. 9;
- ``execution.gif`` (unless ``video`` is off): the run as an animated GIF, at ``fps`` in
  real time, or as a time-lapse of ``max_frames`` frames when that would be more;
- for recordings, ``tracking_error.png`` (from ``/control/state``) and ``loop_timing.png``
  (from ``/control/statistics``) when those were recorded.

The same input gives byte-identical files. ``progress(what, done, total)`` is called as
pictures are drawn (``what``: ``key frames`` or ``video``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt

from tmkit.render.errors import RenderError
from tmkit.render.files import atomic_output, ensure_directory
from tmkit.render.frames import FrameRenderer, Image, View
from tmkit.render.series import LoopSeries, TrackingSeries
from tmkit.render.sheet import SheetLayout, captions, contact_sheet
from tmkit.render.timeline import KeyFrame, SceneState, Timeline, frame_schedule

Progress = Callable[[str, int, int], None]

VIDEO_NAME = "execution.gif"
SHEET_NAME = "key_frames.png"
TRACKING_NAME = "tracking_error.png"
LOOP_NAME = "loop_timing.png"


@dataclass(frozen=True)
class RenderOptions:
    """What the job draws: ``fps`` (frames/s of the video), at most ``max_frames`` frames,
    the ``view`` (size, camera, shadows), whether to write the ``video``, the contact
    sheet's ``sheet`` layout; ``cache_dir`` for the simulation's meshes and models
    (``None``: its default); ``movable_type`` the objects' geometry type."""

    fps: float = 10.0
    max_frames: int = 300
    view: View = field(default_factory=View)
    video: bool = True
    sheet: SheetLayout = field(default_factory=SheetLayout)
    cache_dir: Path | None = None
    movable_type: str = "moveable"


@dataclass(frozen=True)
class RenderReport:
    """What the job wrote and measured: the ``outputs`` (paths), the video's ``frames`` and
    its ``speedup`` over real time, the ``key_frames``, the run's ``duration`` (s), the time
    to build the model (s) and to draw and encode one picture (s, mean over every picture),
    and from a recording the largest joint tracking error (rad), end-effector error (m),
    worst loop-period p99 (s) and overruns in the run; ``notes`` says what was left out."""

    outputs: tuple[Path, ...]
    frames: int
    speedup: float
    key_frames: tuple[KeyFrame, ...]
    duration: float
    model_seconds: float
    seconds_per_picture: float
    max_tracking_error: float | None = None
    max_workspace_error: float | None = None
    worst_period_p99: float | None = None
    overruns: int | None = None
    notes: tuple[str, ...] = ()


def render_timeline(
    timeline: Timeline,
    out_dir: Path,
    options: RenderOptions | None = None,
    *,
    tracking: TrackingSeries | None = None,
    loop: LoopSeries | None = None,
    search_path: Iterable[str | Path] = (),
    progress: Progress | None = None,
) -> RenderReport:
    """Draw ``timeline`` into ``out_dir`` (see the module docstring)."""
    from tmkit.scene.packages import default_search_path

    options = options or RenderOptions()
    out_dir = ensure_directory(Path(out_dir))
    schedule = frame_schedule(timeline.duration, options.fps, options.max_frames)
    began = time.perf_counter()
    renderer = FrameRenderer(
        timeline.graph,
        timeline.objects,
        options.view,
        movable_type=options.movable_type,
        cache_dir=options.cache_dir,
        search_path=default_search_path(search_path),
    )
    outputs: list[Path] = []
    notes: list[str] = []
    with renderer:
        model_seconds = time.perf_counter() - began
        began = time.perf_counter()
        key_states = timeline.key_states()
        frame_states = [timeline.state_at(t) for t in schedule.times] if options.video else []
        renderer.fit([*key_states, *frame_states])
        keys = []
        for i, state in enumerate(key_states):
            keys.append(renderer.render(state))
            if progress:
                progress("key frames", i + 1, len(key_states))
        sheet = contact_sheet(keys, captions(timeline.key_frames), options.sheet)
        outputs.append(_save_image(sheet, out_dir / SHEET_NAME))
        pictures = len(keys)
        if options.video:
            outputs.append(_write_video(renderer, frame_states, keys, out_dir, options, progress))
            pictures += len(frame_states)
        per_picture = (time.perf_counter() - began) / max(pictures, 1)
    report = RenderReport(
        outputs=(),
        frames=len(frame_states),
        speedup=_speedup(schedule.times, options.fps),
        key_frames=timeline.key_frames,
        duration=timeline.duration,
        model_seconds=model_seconds,
        seconds_per_picture=per_picture,
    )
    return _with_plots(report, outputs, notes, timeline, tracking, loop, out_dir)


def _speedup(times: npt.NDArray[np.float64], fps: float) -> float:
    """How much faster than real time the GIF plays: frame spacing over the frame delay."""
    from tmkit.render.gif import delay_centiseconds

    if len(times) < 2:
        return 1.0
    return float(times[1] - times[0]) / (delay_centiseconds(fps) / 100.0)


def _save_image(image: object, path: Path) -> Path:
    with atomic_output(path) as temporary:
        image.save(temporary, format="PNG")  # type: ignore[attr-defined]
    return path


def _write_video(
    renderer: FrameRenderer,
    states: Sequence[SceneState],
    keys: Sequence[Image],
    out_dir: Path,
    options: RenderOptions,
    progress: Progress | None,
) -> Path:
    from tmkit.render.gif import GifWriter, palette_of

    path = out_dir / VIDEO_NAME
    palette = palette_of(list(keys))
    with atomic_output(path) as temporary, temporary.open("wb") as stream:
        gif = GifWriter(stream, palette, options.fps)
        for i, state in enumerate(states):
            gif.add(renderer.render(state))
            if progress:
                progress("video", i + 1, len(states))
        gif.close()
    return path


def _with_plots(
    report: RenderReport,
    outputs: list[Path],
    notes: list[str],
    timeline: Timeline,
    tracking: TrackingSeries | None,
    loop: LoopSeries | None,
    out_dir: Path,
) -> RenderReport:
    from tmkit.render.plots import loop_figure, save_png, tracking_figure

    if tracking is not None and len(tracking.times):
        save_png(tracking_figure(tracking, timeline.key_frames), out_dir / TRACKING_NAME)
        outputs.append(out_dir / TRACKING_NAME)
        report = replace(
            report,
            max_tracking_error=tracking.max_abs_error,
            max_workspace_error=tracking.max_workspace_error,
        )
    elif tracking is not None:
        notes.append("no /control/state message in the run's span: no tracking plot")
    if loop is not None and len(loop.times):
        save_png(loop_figure(loop), out_dir / LOOP_NAME)
        outputs.append(out_dir / LOOP_NAME)
        report = replace(report, worst_period_p99=loop.worst_p99, overruns=loop.overruns_in_run)
    elif loop is not None:
        notes.append("no /control/statistics message in the run's span: no loop-timing plot")
    return replace(report, outputs=tuple(outputs), notes=(*report.notes, *notes))


def render_plan_file(
    plan_path: str | Path,
    scene_files: Sequence[str | Path],
    out_dir: Path,
    options: RenderOptions | None = None,
    *,
    package_dirs: Sequence[str | Path] = (),
    progress: Progress | None = None,
) -> RenderReport:
    """The pictures of the plan file at ``plan_path`` replayed over the scene composed of
    ``scene_files`` (see :mod:`tmkit.render.plan_replay`). Plots need a recording: the
    report's notes say so."""
    from tmkit.plan.text import read_plan
    from tmkit.render.plan_replay import ReplaySettings, replay_plan
    from tmkit.scene.compose import load_scene

    options = options or RenderOptions()
    if not scene_files:
        raise RenderError(
            f"{plan_path}: a plan is drawn over its scene, and no scene files were given",
            expected="the plan's start scene files (--scene FILES), e.g. the robot and objects",
        )
    plan = read_plan(plan_path)  # PlanError for a missing or malformed file
    text = Path(plan_path).read_text(encoding="utf-8")  # read_plan checked it is text
    graph = load_scene(list(scene_files), package_dirs=package_dirs, load_meshes=False)
    timeline = replay_plan(
        plan,
        graph,
        source=str(plan_path),
        text=text,
        settings=ReplaySettings(movable_type=options.movable_type),
    )
    report = render_timeline(
        timeline, out_dir, options, search_path=package_dirs, progress=progress
    )
    note = "plots of tracking error and loop timing need a recording of an execution"
    return replace(report, notes=(*report.notes, note))


def render_recording(
    recording_path: str | Path,
    out_dir: Path,
    options: RenderOptions | None = None,
    *,
    scene_files: Sequence[str | Path] = (),
    plan_path: str | Path | None = None,
    package_dirs: Sequence[str | Path] = (),
    whole: bool = False,
    progress: Progress | None = None,
) -> RenderReport:
    """The pictures of the run recorded at ``recording_path`` (see
    :mod:`tmkit.render.recorded`): the scene from the recording unless ``scene_files`` are
    given; key frames labelled from ``plan_path`` where its reparents match; ``whole``
    draws the whole recording rather than the execution."""
    from tmkit.plan.text import read_plan
    from tmkit.render.recorded import RecordingSettings, read_run
    from tmkit.scene.compose import load_scene

    options = options or RenderOptions()
    scene = (
        load_scene(list(scene_files), package_dirs=package_dirs, load_meshes=False)
        if scene_files
        else None
    )
    plan = read_plan(plan_path) if plan_path is not None else None
    run = read_run(
        recording_path,
        scene=scene,
        plan=plan,
        settings=RecordingSettings(whole=whole, movable_type=options.movable_type),
    )
    report = render_timeline(
        run.timeline,
        out_dir,
        options,
        tracking=run.tracking,
        loop=run.loop,
        search_path=package_dirs,
        progress=progress,
    )
    notes = [
        f"the recording has no {topic} messages: no {plot} plot"
        for topic, plot, series in (
            ("/control/state", "tracking-error", run.tracking),
            ("/control/statistics", "loop-timing", run.loop),
        )
        if series is None
    ]
    return replace(report, notes=(*report.notes, *notes))
