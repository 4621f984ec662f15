"""``tmkit plan FILE...``: plan a task–motion plan, as the original TMKit's ``tmsmt`` did.

Inputs are sorted by extension (scene files in order, the PDDL domain then fact files,
the ``.py`` semantics: :mod:`tmkit.tmp.inputs`); ``-q`` gives the start configuration
(a plan file), ``-g`` the goal scene. The plan goes to ``-o FILE`` (atomically) or to
standard output; progress (stage, horizon, task plans, operators refined and failed)
and a summary go to standard error.

Exit status: 0 with a plan; 3 without one (no plan within ``--steps``, unreachable goal,
timed out, invalid start); 1 on bad input (one clear message naming file, line and
column); 130 when interrupted (planning is cancelled cleanly first).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

if TYPE_CHECKING:
    from tmkit.tmp.progress import Progress

NO_PLAN = 3
INTERRUPTED = 130


@contextlib.contextmanager
def interrupt_flag() -> Iterator[list[int]]:
    """While the block runs, Ctrl-C (SIGINT) only appends to the yielded list; the loop
    cancels planning when it sees it. A second Ctrl-C raises KeyboardInterrupt as usual.

    Why not catch KeyboardInterrupt around ``Event.wait``: the exception can land inside
    the Event's own lock handling and leave its lock held, and the worker's ``set()``
    then blocks for ever (seen: a cancelled run that never exited)."""
    interrupts: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield interrupts  # signals reach only the main thread
        return

    def handler(signum: int, _frame: object) -> None:
        if interrupts:
            raise KeyboardInterrupt
        interrupts.append(signum)

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield interrupts
    finally:
        signal.signal(signal.SIGINT, previous)


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "plan",
        help="plan a task-motion plan from scenes, a PDDL domain and domain semantics",
        description="Plan a task-motion plan. Inputs are sorted by extension: scene "
        "files (.urdf, .robray, .curly, .tmk, .tmks, .srdf) make the start scene in "
        "order; the first .pddl file is the domain, later ones are fact files; the .py "
        "file is the domain semantics.",
    )
    parser.add_argument("files", nargs="+", metavar="FILE", help="input files (see above)")
    parser.add_argument("-q", dest="start", metavar="START.tmp", help="start configuration")
    parser.add_argument(
        "-g", dest="goal", action="append", default=[], metavar="GOAL", help="goal scene file"
    )
    parser.add_argument("-o", dest="output", metavar="PLAN.tmp", help="write the plan here")
    parser.add_argument("--write-facts", metavar="FILE", help="write the task facts (PDDL)")
    parser.add_argument(
        "-m",
        dest="motion_timeout",
        type=float,
        default=3.0,
        metavar="SECONDS",
        help="time of one motion plan (default 3; grows with the horizon)",
    )
    parser.add_argument(
        "--steps", type=int, default=10, metavar="N", help="the largest task horizon (default 10)"
    )
    parser.add_argument(
        "--planner", choices=("smt", "fast-downward"), default="smt", help="the task planner"
    )
    parser.add_argument(
        "--motion-planner", default="RRTConnect", metavar="NAME", help="the OMPL planner"
    )
    parser.add_argument("--seed", type=int, default=1, metavar="N", help="random seed (default 1)")
    parser.add_argument(
        "--constraint",
        choices=("informed", "plan", "collision"),
        default="informed",
        help="what a motion failure forbids: the operator in its state (default), the "
        "whole plan, or the operator where the colliding objects are",
    )
    parser.add_argument(
        "--time-budget", type=float, default=None, metavar="SECONDS", help="time for the run"
    )
    parser.add_argument(
        "--goal-fact",
        action="append",
        default=[],
        metavar="FACT",
        help="a goal fact in PDDL, e.g. '(= (POSITION block_a) block_b)'",
    )
    parser.add_argument(
        "--package-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="a directory searched for package:// URIs",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="print every event")
    parser.set_defaults(run=run)


def write_text(path: str, text: str) -> None:
    """Write ``text`` to ``path`` atomically (never a half-written file)."""
    from tmkit.tmp.errors import TmpError

    target = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
    except OSError as error:
        raise TmpError(f"cannot write {target}: {error.strerror or error}") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
        os.replace(tmp, target)
    except OSError as error:
        Path(tmp).unlink(missing_ok=True)
        raise TmpError(f"cannot write {target}: {error.strerror or error}") from None


class Reporter:
    """Progress on a terminal: one live line on a TTY, else a line per notable event."""

    def __init__(self, stream: TextIO, verbose: bool) -> None:
        self.stream = stream
        self.live = stream.isatty() and not verbose
        self.verbose = verbose
        self.last_plans = -1
        self.last_phase: object = None
        self.last_action = ""

    def __call__(self, progress: Progress) -> None:
        if self.live:
            self.stream.write("\r\x1b[2K" + progress.line()[:160])
            self.stream.flush()
            return
        notable = (
            self.verbose
            or progress.note.startswith("failed")
            or (progress.task_plans != self.last_plans and progress.note.startswith("plan"))
            or progress.phase != self.last_phase
            or (progress.action and progress.action != self.last_action)
        )
        self.last_plans, self.last_phase = progress.task_plans, progress.phase
        self.last_action = progress.action
        if notable:
            print(progress.line(), file=self.stream, flush=True)

    def done(self) -> None:
        if self.live:
            self.stream.write("\n")
            self.stream.flush()


def run(args: argparse.Namespace) -> int:
    from tmkit.motion import CancelToken
    from tmkit.plan.text import format_plan, write_plan
    from tmkit.task.writer import problem_text
    from tmkit.tmp import ConstraintMode, Outcome, TmpOptions, TmpResult
    from tmkit.tmp import plan as plan_run
    from tmkit.tmp.errors import TmpError
    from tmkit.tmp.inputs import load_inputs, sort_inputs

    if args.steps < 0:
        raise TmpError(f"--steps must be at least 0, got {args.steps}")
    options = TmpOptions(
        task_planner=args.planner,
        motion_planner=args.motion_planner,
        max_steps=args.steps,
        motion_timeout=args.motion_timeout,
        time_budget=args.time_budget,
        seed=args.seed,
        constraint=ConstraintMode.named(args.constraint),
    )
    err = sys.stderr
    print("# setup: loading the inputs", file=err, flush=True)
    began = time.monotonic()
    problem = load_inputs(
        sort_inputs(args.files),
        start_plan=args.start,
        goal_scenes=args.goal,
        goal_facts=args.goal_fact,
        package_dirs=args.package_dir,
    )
    scene = problem.start_scene
    print(
        f"# setup: {len(scene)} frames, {len(scene.variables)} variables, semantics "
        f"{problem.semantics.origin} ({problem.semantics.style}); "
        f"loaded in {time.monotonic() - began:.1f} s",
        file=err,
        flush=True,
    )
    reporter = Reporter(err, args.verbose)
    cancel = CancelToken()
    box: dict[str, object] = {}
    finished = threading.Event()

    def work() -> None:
        try:
            box["result"] = plan_run(problem, options, cancel=cancel, progress=reporter)
        except BaseException as error:  # handed to the main thread, which raises it
            box["error"] = error
        finally:
            finished.set()

    threading.Thread(target=work, name="tmkit-plan", daemon=True).start()
    with interrupt_flag() as interrupts:
        while not finished.wait(0.1):
            if interrupts:
                cancel.cancel()  # (idempotent: its hooks run once)
    interrupted = bool(interrupts)
    reporter.done()
    if "error" in box:
        raise box["error"]  # type: ignore[misc]
    result = box.get("result")
    if not isinstance(result, TmpResult):  # the worker always leaves a result or an error
        raise TmpError("internal error: planning ended without a result")
    if args.write_facts and result.problem is not None:
        write_text(args.write_facts, problem_text(result.problem, result.problem.spell))
    stats = result.statistics
    if result.outcome is not Outcome.SUCCESS or result.plan is None:
        print(f"tmkit plan: no plan: {result.outcome.value}: {result.message}", file=err)
        print(f"# {stats.summary()}", file=err)
        return INTERRUPTED if interrupted else NO_PLAN
    if args.output:
        write_plan(result.plan, args.output)
    else:
        sys.stdout.write(format_plan(result.plan))
        sys.stdout.flush()
    print(f"# plan: {len(result.plan.steps)} actions, verified", file=err)
    for line in result.plan.actions:
        print(f"#   {line}", file=err)
    print(f"# {stats.summary()}", file=err)
    print("# stages:", file=err)
    for line in stats.stages.lines():
        print(f"#   {line}", file=err)
    return 0
