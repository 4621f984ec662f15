"""``tmkit render``: the pictures of a run from a plan file or an MCAP recording, without
running the graph.

    tmkit render PLAN.tmp --scene FILES... [-o DIR]
    tmkit render RUN.mcap [-o DIR] [--plan PLAN.tmp] [--scene FILES...]

writes ``key_frames.png`` (the contact sheet of the key frames), ``execution.gif`` (unless
``--no-video``), and from a recording ``tracking_error.png`` and ``loop_timing.png``, to DIR
(default: the input's directory). See :mod:`tmkit.render.job`.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

MCAP_MAGIC = b"\x89MCAP0\r\n"


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "render",
        help="draw a plan file or a recording: video, key-frame sheet, plots",
        description="Draw the pictures of a run from a plan file (replayed over its scene) "
        "or from an MCAP recording of the graph (the scene comes from its /scene/graph): a "
        "contact sheet of the key frames (key_frames.png), an animated GIF of the execution "
        "(execution.gif), and for recordings plots of the tracking error and loop timing.",
    )
    parser.add_argument("input", type=Path, help="a plan file (.tmp) or an MCAP recording")
    parser.add_argument(
        "--scene",
        nargs="+",
        default=[],
        metavar="FILE",
        help="scene files the plan starts in (required for a plan; for a recording they "
        "replace the recorded scene)",
    )
    parser.add_argument(
        "-o",
        "--out",
        type=Path,
        default=None,
        metavar="DIR",
        help="output directory (default: the input's directory)",
    )
    parser.add_argument(
        "--plan",
        type=Path,
        default=None,
        metavar="PLAN.tmp",
        help="for a recording: the executed plan, whose actions label the key frames",
    )
    parser.add_argument("--fps", type=float, default=10.0, help="video frames per second (10)")
    parser.add_argument("--size", default="640x480", help="picture size WxH (640x480)")
    parser.add_argument(
        "--camera",
        default="fit",
        help="fit (the overview direction, everything in view; default), overview (the "
        "simulation's), or another camera of the model",
    )
    parser.add_argument(
        "--max-frames",
        type=int,
        default=300,
        help="at most this many video frames; longer runs become a time-lapse (300)",
    )
    parser.add_argument("--no-video", action="store_true", help="only the sheet and plots")
    parser.add_argument("--shadows", action="store_true", help="cast shadows (about 3x slower)")
    parser.add_argument(
        "--samples",
        type=int,
        default=4,
        help="antialiasing samples per pixel, 0..8 (4; 0 is faster, with jagged edges)",
    )
    parser.add_argument(
        "--whole",
        action="store_true",
        help="for a recording: draw all of it, not only the execution",
    )
    parser.add_argument("--columns", type=int, default=4, help="key frames per sheet row (4)")
    parser.add_argument(
        "--package-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="a directory searched for package:// URIs",
    )
    parser.set_defaults(run=run)


def is_recording(path: Path) -> bool:
    """Whether ``path`` names an MCAP file (by its magic bytes, or its suffix)."""
    if path.suffix.lower() == ".mcap":
        return True
    try:
        with path.open("rb") as handle:
            return handle.read(len(MCAP_MAGIC)) == MCAP_MAGIC
    except OSError:
        return False


def _progress(what: str, done: int, total: int) -> None:
    step = max(1, total // 10)
    if done == total or done % step == 0:
        print(f"[render] {what}: {done}/{total}", flush=True)


def run(args: argparse.Namespace) -> int:
    # Offscreen rendering on the CPU: chosen before MuJoCo is first imported.
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("MESA_SHADER_CACHE_DISABLE", "true")
    from tmkit.render import RenderOptions, SheetLayout, View, render_plan_file, render_recording
    from tmkit.render.errors import RenderError
    from tmkit.render.frames import parse_size

    width, height = parse_size(args.size)
    if args.max_frames < 1:
        raise RenderError(f"--max-frames {args.max_frames}", expected="at least 1")
    options = RenderOptions(
        fps=args.fps,
        max_frames=args.max_frames,
        view=View(width, height, args.camera, args.shadows, args.samples),
        video=not args.no_video,
        sheet=SheetLayout(columns=args.columns),
    )
    source: Path = args.input
    out = args.out if args.out is not None else (source.parent if str(source.parent) else Path("."))
    if is_recording(source):
        print(f"[render] recording {source}", flush=True)
        report = render_recording(
            source,
            out,
            options,
            scene_files=args.scene,
            plan_path=args.plan,
            package_dirs=args.package_dir,
            whole=args.whole,
            progress=_progress,
        )
    else:
        if args.plan is not None:
            raise RenderError(
                f"--plan is for recordings, and {source} is a plan file",
                expected="tmkit render PLAN.tmp --scene FILES...",
            )
        print(f"[render] plan {source}", flush=True)
        report = render_plan_file(
            source, args.scene, out, options, package_dirs=args.package_dir, progress=_progress
        )
    print(f"[render] {len(report.key_frames)} key frames, {report.duration:.1f} s of execution:")
    for key in report.key_frames:
        print(f"[render]   {key.time:7.2f} s  {key.event:40s} {key.label}")
    if report.frames:
        print(
            f"[render] video: {report.frames} frames at {options.fps:g} frames/s "
            f"({report.speedup:.2g}x real time)"
        )
    print(
        f"[render] model {report.model_seconds:.2f} s, {report.seconds_per_picture * 1000:.0f} ms "
        "per picture"
    )
    if report.max_tracking_error is not None:
        print(
            f"[render] largest tracking error {report.max_tracking_error * 1000:.2f} mrad, "
            f"end effector {(report.max_workspace_error or 0.0) * 1000:.2f} mm"
        )
    if report.worst_period_p99 is not None:
        print(
            f"[render] loop: worst p99 period {report.worst_period_p99 * 1000:.3f} ms, "
            f"{report.overruns} overruns"
        )
    for note in report.notes:
        print(f"[render] note: {note}")
    for path in report.outputs:
        print(f"[render] wrote {path}")
    sys.stdout.flush()
    return 0
