"""Figures of ``tmkit render`` on the Baxter: the Sussman anomaly's plan (planned here with
``tmkit plan``, as a user would) replayed and drawn, and a recording read.

    source scripts/env.sh && python bench/bench_render.py [--quick]

Prints ``figure | goal | measured`` rows:

* plan replay time (plan + scene → timeline) and the timeline's length;
* model build with cached meshes (what every render pays first);
* time per picture at 640×480 (the default: 2 antialiasing samples; also 4, MuJoCo's
  default, and none), 320×240, and 640×480 with shadows, the median of repeated pictures
  of states spread over the run (MuJoCo on llvmpipe);
* GIF encoding per frame and the GIF's size per frame;
* the whole default render of the plan (``render_plan_file``: sheet + GIF at 10 frames/s,
  at most 300 frames): wall time, frames, seconds per picture, file sizes;
* reading a recording: joint states per second through ``read_run`` (a gantry recording of
  real serialized messages, 1 kHz joint states).

The machine is shared: expect noise. Times are medians (the best in brackets).
"""

from __future__ import annotations

import argparse
import io
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("MESA_SHADER_CACHE_DISABLE", "true")

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test"))

from tmkit.plan import read_plan  # noqa: E402
from tmkit.render import RenderOptions, View  # noqa: E402
from tmkit.render.frames import FrameRenderer  # noqa: E402
from tmkit.render.gif import GifWriter, palette_of  # noqa: E402
from tmkit.render.job import render_plan_file  # noqa: E402
from tmkit.render.plan_replay import replay_plan  # noqa: E402
from tmkit.render.recorded import RecordingSettings, read_run  # noqa: E402
from tmkit.scene import load_scene  # noqa: E402

SUSSMAN = ROOT / "config" / "domains" / "sussman"
PLAN_INPUTS = [
    SUSSMAN / "sussman-start.robray",
    ROOT / "config" / "domains" / "grid-blocksworld" / "domain.pddl",
    ROOT / "config" / "domains" / "blocks" / "semantics.py",
]
Row = tuple[str, str, str]


def timed(action: Callable[[], object], runs: int) -> tuple[float, float, object]:
    """Median and best wall time (s) of ``runs`` calls, and the last result."""
    times, result = [], None
    for _ in range(runs):
        began = time.perf_counter()
        result = action()
        times.append(time.perf_counter() - began)
    return statistics.median(times), min(times), result


def ms(median: float, best: float) -> str:
    return f"{median * 1000:.1f} ms ({best * 1000:.1f})"


def make_plan(work: Path) -> Path:
    plan = work / "sussman.tmp"
    argv = [sys.executable, "-m", "tmkit.cli.main", "plan", *map(str, PLAN_INPUTS)]
    argv += ["-g", str(SUSSMAN / "sussman-goal.robray"), "-o", str(plan), "--seed", "1"]
    result = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise SystemExit(f"tmkit plan failed:\n{result.stdout}\n{result.stderr}")
    return plan


def picture_figures(rows: list[Row], plan: Path, runs: int) -> None:
    graph = load_scene([SUSSMAN / "sussman-start.robray"], load_meshes=False)
    median, best, timeline = timed(lambda: replay_plan(read_plan(plan), graph), runs)
    rows.append(("plan replay (Sussman, 6 actions)", "< 1 s", f"{ms(median, best)}"))
    rows.append(("  timeline", "-", f"{timeline.duration:.1f} s, {len(timeline.times)} samples"))
    median, best, renderer = timed(lambda: FrameRenderer(graph, timeline.objects, View()), 1)
    rows.append(("model build (meshes cached)", "< 2 s", ms(median, best)))
    renderer.close()
    states = [timeline.state_at(t) for t in np.linspace(0.0, timeline.duration, 12)]
    pictures: list[np.ndarray] = []
    for label, view, goal in (
        ("picture 640×480 (default: 2 samples)", View(), "< 150 ms"),
        ("picture 640×480, 4 samples", View(samples=4), "-"),
        ("picture 640×480, no antialiasing", View(samples=0), "-"),
        ("picture 320×240", View(320, 240), "-"),
        ("picture 640×480, shadows", View(shadows=True), "-"),
    ):
        with FrameRenderer(graph, timeline.objects, view) as r:
            r.fit(states)
            r.render(states[0])
            seconds = []
            for state in states * max(1, runs // 2):
                began = time.perf_counter()
                picture = r.render(state)
                seconds.append(time.perf_counter() - began)
                if view == View():
                    pictures.append(picture)
        rows.append((label, goal, ms(statistics.median(seconds), min(seconds))))
    palette = palette_of(pictures[:4])
    stream = io.BytesIO()
    gif = GifWriter(stream, palette, 10.0)
    began = time.perf_counter()
    for picture in pictures:
        gif.add(picture)
    gif.close()
    per_frame = (time.perf_counter() - began) / len(pictures)
    rows.append(("GIF encoding per frame", "< 20 ms", f"{per_frame * 1000:.1f} ms"))
    rows.append(
        (
            "GIF size per frame (states 1.8 s apart)",
            "-",
            f"{len(stream.getvalue()) / len(pictures) / 1024:.0f} KiB",
        )
    )


def job_figures(rows: list[Row], plan: Path, work: Path) -> None:
    out = work / "render"
    began = time.perf_counter()
    report = render_plan_file(plan, [SUSSMAN / "sussman-start.robray"], out, RenderOptions())
    wall = time.perf_counter() - began
    sizes = {p.name: p.stat().st_size for p in report.outputs}
    rows.append(
        (
            "tmkit render of the plan, defaults (wall)",
            "< 60 s",
            f"{wall:.1f} s: {report.frames} frames + {len(report.key_frames)} key frames",
        )
    )
    rows.append(
        (
            "  per picture (drawn + encoded)",
            "< 150 ms",
            f"{report.seconds_per_picture * 1000:.0f} ms",
        )
    )
    rows.append(("  execution.gif", "< 10 MiB", f"{sizes['execution.gif'] / 2**20:.2f} MiB"))
    rows.append(("  key_frames.png", "-", f"{sizes['key_frames.png'] / 1024:.0f} KiB"))


def recording_figures(rows: list[Row], work: Path, runs: int) -> None:
    from support.render_recordings import DURATION, write_run
    from support.sim_scenes import gantry_scene

    graph = gantry_scene(work)
    recording = write_run(work / "gantry.mcap", graph)
    settings = RecordingSettings(whole=True)
    median, best, _ = timed(lambda: read_run(recording, settings=settings), runs)
    states = int(DURATION * 1000) + 1
    rows.append(
        (
            "read a recording (1 kHz joint states)",
            "> 50 000 joint states/s",
            f"{states / median:,.0f}/s ({states / best:,.0f}); "
            f"{ms(median, best)} for {DURATION:g} s",
        )
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions, no full render")
    args = parser.parse_args(argv)
    runs = 3 if args.quick else 6
    rows: list[Row] = []
    with tempfile.TemporaryDirectory(prefix="tmkit-bench-render-") as tmp:
        work = Path(tmp)
        plan = make_plan(work)
        picture_figures(rows, plan, runs)
        if not args.quick:
            job_figures(rows, plan, work)
        recording_figures(rows, work, runs)
    width = max(len(r[0]) for r in rows)
    goal_width = max(len(r[1]) for r in rows)
    print(f"{'figure':<{width}} | {'goal':<{goal_width}} | measured")
    print(f"{'-' * width}-|-{'-' * goal_width}-|-{'-' * 30}")
    for figure, goal, measured in rows:
        print(f"{figure:<{width}} | {goal:<{goal_width}} | {measured}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
