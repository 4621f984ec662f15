"""Run one parser on one fuzz input and judge the outcome.

The property every parser must hold, whatever the input:

* the only exception that escapes is the layer's own error type (a
  :class:`~tmkit.errors.TmkitError` subclass);
* that error says where: for text formats a :class:`~tmkit.errors.SourceLocation`
  naming an existing file, a line inside it and a column >= 1; for binary formats
  (compiled scenes, MCAP) a message naming the file;
* no input takes more than :data:`TIME_LIMIT` seconds of CPU time (the machine is
  shared: wall-clock time measures the other processes too); a run still going after
  :data:`HANG_LIMIT` seconds of wall-clock time is cut off as a hang. While the parser
  runs, the objects the fuzzing process already holds (hypothesis's state, earlier
  cases) are frozen out of the garbage collector (``gc.freeze``): a parser that
  allocates 10^5 nodes triggers collections, and their passes over the harness's heap
  (measured: a 420 KB PDDL file at 0.3-0.45 s alone, over 1 s inside a long run) are
  not the parser's time. Unfrozen again, those objects do not count towards the
  collector's next full pass, so every :data:`COLLECT_EVERY` inputs the harness runs
  one itself, outside the measurement (without it a long run's cyclic garbage, such
  as the tracebacks of rejected inputs, grew past 20 GB).

A :class:`Workspace` is a private copy of ``config/`` (so relative references of the
real files resolve) into which each case's files are written and removed again. Both
the pytest modules and ``bench/bench_fuzz.py`` use :func:`check`.
"""

from __future__ import annotations

import gc
import shutil
import signal
import tempfile
import time
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import FrameType

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fuzz.strategies import FuzzCase
from tmkit.errors import TmkitError

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "config"
CORPUS = Path(__file__).resolve().parent / "corpus"
TIME_LIMIT = 1.0  # s of CPU time per input
HANG_LIMIT = 30.0  # s of wall-clock time: a run still going is stopped, counted as a hang
COLLECT_EVERY = 200  # inputs between the harness's own full garbage collections


class Hang(Exception):
    """A parser ran past :data:`HANG_LIMIT`."""


@dataclass(frozen=True)
class Target:
    """One parser under test.

    ``cases`` builds the input strategy from the workspace (its real files); ``run``
    parses the file at the given absolute path (in the workspace) and may return
    anything; ``error`` is the layer's error type; ``located`` is ``"text"`` (file,
    line and column required) or ``"file"`` (the message names the file).
    """

    name: str
    error: type[TmkitError]
    cases: Callable[[Workspace], st.SearchStrategy[FuzzCase]]
    run: Callable[[Path], object]
    located: str = "text"


@dataclass(frozen=True)
class Outcome:
    """What one input did: its CPU and wall-clock time (s), the error it raised, and the
    broken property (``None`` when the property held)."""

    seconds: float
    error: BaseException | None
    problem: str | None
    wall: float = 0.0


class Workspace:
    """A temporary copy of ``config/`` plus the fuzz corpus, for one session."""

    def __init__(self) -> None:
        self.root = Path(tempfile.mkdtemp(prefix="tmkit-fuzz-"))
        shutil.copytree(CONFIG, self.root / "config")
        shutil.copytree(CORPUS, self.root / "corpus")
        self.scratch: dict[str, object] = {}  # per-target setup (compiled bytes, ...)
        self.checks = 0  # inputs checked in this workspace

    def path(self, relative: str) -> Path:
        return self.root / relative

    def close(self) -> None:
        shutil.rmtree(self.root, ignore_errors=True)

    @contextmanager
    def written(self, case: FuzzCase) -> Iterator[Path]:
        """The case's files written into the workspace (removed afterwards)."""
        made: list[Path] = []
        try:
            for name, data in case.files:
                path = self.root / name
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_bytes(data)
                made.append(path)
            yield self.root / case.entry
        finally:
            for path in made:
                path.unlink(missing_ok=True)


@contextmanager
def _alarm(seconds: float) -> Iterator[None]:
    def ring(signum: int, frame: FrameType | None) -> None:
        raise Hang(f"still running after {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, ring)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _where_raised(error: BaseException) -> str:
    frames = traceback.extract_tb(error.__traceback__)
    inside = [f for f in frames if "/tmkit/" in f.filename] or frames
    if not inside:
        return ""
    last = inside[-1]
    return f" (raised at {Path(last.filename).name}:{last.lineno} in {last.name})"


def location_problem(target: Target, error: TmkitError, case: FuzzCase, entry: Path) -> str | None:
    """Why ``error`` does not say where the problem is (``None`` when it does)."""
    if target.located == "file":
        names = {str(entry), entry.name}
        if not any(name in error.message for name in names) and (
            error.location is None or Path(error.location.file).name != entry.name
        ):
            return f"the error does not name the file: {error.message[:200]!r}"
        return None
    location = error.location
    if location is None:
        return f"the error has no file/line/column: {error.message[:200]!r}"
    file = Path(location.file)
    if not file.is_absolute():
        file = Path.cwd() / file
    if not file.is_file():
        return f"the error's location names no existing file: {location}"
    text = file.read_bytes().decode("utf-8", errors="replace")
    lines = text.split("\n")
    if not 1 <= location.line <= len(lines):
        return f"line {location.line} is outside the file ({len(lines)} lines): {location}"
    width = len(lines[location.line - 1].rstrip("\r"))
    if not 1 <= location.column <= width + 1:
        return f"column {location.column} is outside line {location.line} ({width} chars)"
    if not str(error).startswith(f"{location.file}:{location.line}:{location.column}"):
        return "the message does not start with file:line:column"
    return None


def check(target: Target, workspace: Workspace, case: FuzzCase) -> Outcome:
    """Run ``target`` on ``case`` and judge it (see the module docstring)."""
    with workspace.written(case) as entry:
        error: BaseException | None = None
        gc.freeze()
        started, cpu_started = time.perf_counter(), time.process_time()
        try:
            with _alarm(HANG_LIMIT):
                target.run(entry)
        except Exception as raised:  # judged below: the point of the check
            error = raised
        finally:
            seconds = time.process_time() - cpu_started
            wall = time.perf_counter() - started
            gc.unfreeze()
            workspace.checks += 1
            if workspace.checks % COLLECT_EVERY == 0:
                gc.collect()
        problem: str | None = None
        if isinstance(error, Hang):
            problem = f"hang: {error}"
        elif error is not None and not isinstance(error, target.error):
            message = str(error).splitlines()[0][:200] if str(error) else ""
            problem = f"raw {type(error).__name__}: {message}{_where_raised(error)}"
        elif error is not None:
            assert isinstance(error, TmkitError)
            problem = location_problem(target, error, case, entry)
        if problem is None and seconds > TIME_LIMIT:
            problem = f"slow: {seconds:.2f} s of CPU time"
    return Outcome(seconds, error, problem, wall)


def check_twice_if_slow(target: Target, workspace: Workspace, case: FuzzCase) -> Outcome:
    """:func:`check`, repeated once when the only problem is time (the machine is
    shared: a single slow run may be another process's fault)."""
    outcome = check(target, workspace, case)
    if outcome.problem and outcome.problem.startswith("slow"):
        again = check(target, workspace, case)
        if again.problem is None:
            return again
    return outcome


def property_test(target: Target, examples: int, *, derandomize: bool) -> Callable[..., None]:
    """A pytest test (taking the ``workspace`` fixture) that checks ``examples`` inputs
    of ``target``; ``derandomize`` makes the inputs the same on every run (the seed set
    of ``make test``), otherwise each run explores new ones."""
    strategies: dict[int, st.SearchStrategy[FuzzCase]] = {}

    @settings(
        max_examples=examples,
        deadline=None,
        database=None,
        derandomize=derandomize,
        suppress_health_check=list(HealthCheck),
    )
    @given(data=st.data())
    def test(workspace: Workspace, data: st.DataObject) -> None:
        key = id(workspace)
        if key not in strategies:
            strategies[key] = target.cases(workspace)
        case = data.draw(strategies[key], label="case")
        outcome = check_twice_if_slow(target, workspace, case)
        assert outcome.problem is None, f"{target.name}: {outcome.problem}\n{case!r}"

    return test
