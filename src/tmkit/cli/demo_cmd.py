"""``tmkit demo [NAME]``: run a shipped demo end to end, as any ROS client would.

It starts the demo's node graph (scene, planner, controller, simulation, recorder),
waits until every node is up, runs the demo's stages in order — each one a client of
the graph's services and actions (:mod:`tmkit.cli.demo_stages`) — and stops the graph,
so the recorder closes its MCAP file; a ``render`` stage then draws the recording (the
contact sheet of key frames, the animated GIF, the tracking-error and loop-timing
plots). Progress goes to the terminal; node output to ``OUT/logs/NAME.log``. It ends
with a summary and where the outputs are, and exits non-zero naming the stage that
failed.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

from tmkit.cli.demo_stages import STAGES, DemoRun, StageError, say, wait_until_recorded
from tmkit.errors import TmkitError

DEFAULT_DEMO = "table"
#: Stages that run after the graph has stopped (they read its finished recording).
AFTER_GRAPH = ("render",)
#: s to wait before stopping the graph for the recorder to subscribe to every topic.
RECORDER_TIMEOUT = 20.0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "demo",
        help="run a shipped demo end to end (default: the main job)",
        description="Start the demo's node graph, run its stages through the graph's "
        "services and actions, and write the outputs.",
    )
    parser.add_argument("name", nargs="?", default=None, help=f"the demo (default: {DEFAULT_DEMO})")
    parser.add_argument("--list", action="store_true", help="list the demos and exit")
    parser.add_argument(
        "--out", type=Path, default=None, help="output directory (default: out/NAME)"
    )
    parser.set_defaults(run=run)


def config_dir() -> Path:
    root = os.environ.get("TMKIT_ROOT")
    return (Path(root) if root else Path.cwd()) / "config"


def run(args: argparse.Namespace) -> int:
    from tmkit.demo.spec import available_demos, read_demo

    directory = config_dir() / "demos"
    if args.list:
        for name in available_demos(directory):
            spec = read_demo(directory, name)
            print(f"{name:12s} {spec.description}")
        return 0
    spec = read_demo(directory, args.name or DEFAULT_DEMO)
    missing = [s for s in spec.stages if s not in STAGES and s not in AFTER_GRAPH]
    if missing:
        raise StageError(f"demo '{spec.name}' lists stages this version cannot run: {missing}")
    out = (args.out or Path("out") / spec.name).resolve()
    out.mkdir(parents=True, exist_ok=True)
    say(f"{spec.name}: {spec.description}")
    say(f"outputs in {out}")
    return _run_demo(spec, out)


def _run_demo(spec: Any, out: Path) -> int:
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    from tmkit.bag.summary import format_summary, summarize
    from tmkit.cli.graph_session import GraphError, GraphSession, with_parameters
    from tmkit.launch.graph_file import read_graph

    graph = with_parameters(read_graph(spec.graph), spec.node_parameters(out))
    started = time.monotonic()
    stage = "launch"
    with GraphSession(graph, out / "logs", say, os.environ) as session:
        names = ", ".join(n.name for n in graph.nodes)
        say(f"stage launch: starting {len(graph.nodes)} nodes ({names})")
        try:
            session.wait_until_up(spec.up_timeout)
        except GraphError as error:
            raise StageError(
                f"stage launch failed: {error} (node logs in {out / 'logs'})"
            ) from None
        context = Context()
        rclpy.init(context=context)
        node = rclpy.create_node("tmkit_demo", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        run = DemoRun(spec=spec, out=out, node=node, executor=executor)
        run.timings.append(("launch", time.monotonic() - started))
        try:
            for stage in [s for s in spec.stages if s not in AFTER_GRAPH]:
                say(f"stage {stage}")
                t0 = time.monotonic()
                STAGES[stage](run)
                session.check()
                run.timings.append((stage, time.monotonic() - t0))
            recorders = [n.name for n in graph.nodes if n.executable == "recorder"]
            if recorders:
                others = {n.name for n in graph.nodes} - set(recorders)
                wait_until_recorded(run, recorders[0], others, RECORDER_TIMEOUT)
        except GraphError as error:
            raise StageError(f"stage {stage} failed: {error}") from None
        except StageError as error:
            raise StageError(f"stage {stage} failed: {error.message}") from None
        finally:
            executor.shutdown()
            node.destroy_node()
            context.try_shutdown()
        say("stopping the graph")
        session.stop()
    recordings = sorted(out.glob("recording*.mcap"), key=lambda p: p.stat().st_mtime)
    if "render" in spec.stages:
        stage = "render"
        say("stage render")
        t0 = time.monotonic()
        try:
            stage_render(run, recordings)
        except TmkitError as error:
            raise StageError(f"stage render failed: {error.message}") from None
        run.timings.append(("render", time.monotonic() - t0))
    say("summary:")
    for stage, seconds in run.timings:
        say(f"  {stage:10s} {seconds:7.2f} s")
    for what, text in run.summary:
        say(f"  {what}: {text}")
    if recordings:
        summary = summarize(recordings[-1])
        say(f"  recording: {recordings[-1]}")
        for line in format_summary(summary).splitlines()[:40]:
            say(f"    {line}")
    say(f"done in {time.monotonic() - started:.1f} s; outputs in {out}")
    sys.stdout.flush()
    return 0


def stage_render(run: DemoRun, recordings: list[Path]) -> None:
    """Draw the last recording: key-frame sheet, GIF, tracking and loop-timing plots."""
    from tmkit.render.job import render_recording

    if not recordings:
        raise StageError("the graph left no recording to draw")
    plan = run.out / "plan.tmp"
    shown: dict[str, Any] = {"what": "", "at": 0.0}

    def progress(what: str, done: int, total: int) -> None:
        now = time.monotonic()
        if what != shown["what"] or now - float(shown["at"]) >= 5.0 or done == total:
            shown.update(what=what, at=now)
            say(f"  {what}: {done} of {total} pictures")

    report = render_recording(
        recordings[-1], run.out, plan_path=plan if plan.exists() else None, progress=progress
    )
    for path in report.outputs:
        say(f"  wrote {path}")
    for note in report.notes:
        say(f"  note: {note}")
    run.summary.append(("pictures", ", ".join(Path(p).name for p in report.outputs)))
