"""The ``.tmp`` plan-file format: line based, one statement a line.

- ``a ACTION ARG...`` a task action;
- ``m VAR...`` starts a motion over the named configuration variables; one or more
  ``p V...`` lines (values in the order of the ``m``) follow it;
- ``r FRAME NEW_PARENT`` reparents FRAME under NEW_PARENT keeping its absolute pose;
- ``#@ allow FRAME FRAME`` and ``#@ end FRAME FRAME`` (this project's, one pair a line;
  consecutive lines make one change): from here on the scene allows the two frames to
  touch, or no longer does (a grasp's finger contacts). The original TMKit had no such
  statement and reads these lines as comments, so its plans and ours stay readable by
  both;
- ``#`` starts a comment anywhere on a line. Header comments ``# Semantics:``,
  ``# Task Domain:``, ``# Start Scene:`` and ``# Goal Scene:`` (before the first
  statement) record the inputs; each names one file.

A motion with a single waypoint before the first action is the start configuration
(so a file with only an ``m`` and a ``p`` line serves as one). Values are written with
the shortest text that reads back to the same float, so files round-trip exactly.
"""

from __future__ import annotations

import math
import os
import re
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tmkit import __version__
from tmkit.errors import SourceLocation, location_in_text, one_of
from tmkit.plan.errors import PlanError
from tmkit.plan.model import (
    AllowedContacts,
    MotionSegment,
    PlanHeader,
    PlanStep,
    Reparent,
    Segment,
    StartConfiguration,
    TaskMotionPlan,
)

STATEMENTS = ("a", "m", "p", "r")
#: The prefix of this project's statements that the original reads as comments.
EXTENSION = "#@"
CONTACT_WORDS = ("allow", "end")
HEADER_KEYS = {
    "semantics": "semantics",
    "task domain": "task_domain",
    "start scene": "start_scene",
    "goal scene": "goal_scene",
}


@dataclass(frozen=True)
class _Line:
    number: int
    text: str  # the whole line, for error excerpts
    tokens: tuple[str, ...]
    columns: tuple[int, ...]  # 1-based column of each token


_WORD = re.compile(r"\S+")  # \S: what str.isspace() calls not whitespace


def _tokenize(number: int, raw: str) -> _Line:
    indent = len(raw) - len(raw.lstrip())
    if raw.startswith(EXTENSION, indent):
        offset = indent + len(EXTENSION)
        words = list(_WORD.finditer(raw[offset:].split("#", 1)[0]))
        return _Line(
            number,
            raw,
            (EXTENSION, *(w.group() for w in words)),
            (indent + 1, *(offset + w.start() + 1 for w in words)),
        )
    code = raw.split("#", 1)[0]
    words = list(_WORD.finditer(code))  # a regular expression: long lines stay cheap
    return _Line(number, raw, tuple(w.group() for w in words), tuple(w.start() + 1 for w in words))


def _lines(text: str) -> list[str]:
    """The lines of ``text``: split at ``\n`` only (a stray form feed or Unicode line
    separator inside a line does not start a new one, as in an editor), ``\r`` of
    ``\r\n`` dropped."""
    return [line.removesuffix("\r") for line in text.split("\n")]


class _Parser:
    def __init__(self, text: str, source: str) -> None:
        self.source = source
        self.lines = [_tokenize(n, raw) for n, raw in enumerate(_lines(text), start=1)]
        self.header: dict[str, list[str]] = {v: [] for v in HEADER_KEYS.values()}
        self._read_header(text)

    def _read_header(self, text: str) -> None:
        for raw in _lines(text):
            stripped = raw.strip()
            if not stripped:
                continue
            if not stripped.startswith("#"):
                return
            key, sep, value = stripped[1:].partition(":")
            field = HEADER_KEYS.get(key.strip().lower())
            if sep and field is not None and value.strip():
                self.header[field].append(value.strip())

    def error(
        self, line: _Line, message: str, token: int = 0, expected: str | None = None
    ) -> PlanError:
        if line.tokens:
            index = min(token, len(line.tokens) - 1)
            column, length = line.columns[index], len(line.tokens[index])
        else:
            column, length = 1, 1
        location = SourceLocation(self.source, line.number, column, line.text, length)
        return PlanError(message, location=location, expected=expected)

    def statements(self) -> Iterator[_Line]:
        return (line for line in self.lines if line.tokens)

    def parse(self) -> TaskMotionPlan:
        steps: list[PlanStep] = []
        action: str | None = None
        segments: list[Segment] = []
        start: StartConfiguration | None = None
        seen_action = False
        lines = list(self.statements())
        i = 0
        while i < len(lines):
            line = lines[i]
            keyword = line.tokens[0]
            if keyword == "a":
                if len(line.tokens) < 2:
                    raise self.error(
                        line, "an action line names no action", expected="a ACTION ARG..."
                    )
                if action is not None or segments:
                    steps.append(PlanStep(action, tuple(segments)))
                action, segments, seen_action = " ".join(line.tokens[1:]), [], True
                i += 1
            elif keyword == "m":
                motion, i = self._motion(lines, i)
                if (
                    not seen_action
                    and start is None
                    and not segments
                    and len(motion.waypoints) == 1
                ):
                    start = StartConfiguration(motion.variables, motion.waypoints[0])
                else:
                    segments.append(motion)
            elif keyword == "p":
                raise self.error(
                    line, "a waypoint outside a motion", expected="an 'm VAR...' line before it"
                )
            elif keyword == "r":
                if len(line.tokens) != 3:
                    raise self.error(
                        line,
                        f"a reparent takes 2 names, got {len(line.tokens) - 1}",
                        token=min(3, len(line.tokens) - 1),
                        expected="r FRAME NEW_PARENT",
                    )
                segments.append(Reparent(line.tokens[1], line.tokens[2]))
                i += 1
            elif keyword == EXTENSION:
                contacts, i = self._contacts(lines, i)
                segments.append(contacts)
            else:
                raise self.error(
                    line,
                    f"unknown statement '{keyword}'",
                    expected=one_of(STATEMENTS)
                    + f", or a '{EXTENSION} allow|end FRAME FRAME' line",
                )
        if action is not None or segments:
            steps.append(PlanStep(action, tuple(segments)))
        header = PlanHeader(**{k: tuple(v) for k, v in self.header.items()})
        return TaskMotionPlan(steps=tuple(steps), start=start, header=header)

    def _motion(self, lines: list[_Line], i: int) -> tuple[MotionSegment, int]:
        head = lines[i]
        variables = head.tokens[1:]
        if not variables:
            raise self.error(head, "a motion names no variables", expected="m VAR...")
        seen: set[str] = set()
        for k, name in enumerate(variables, start=1):
            if name in seen:
                raise self.error(head, f"variable '{name}' is named twice", token=k)
            seen.add(name)
        rows: list[list[float]] = []
        i += 1
        while i < len(lines) and lines[i].tokens[0] == "p":
            rows.append(self._waypoint(lines[i], len(variables)))
            i += 1
        if not rows:
            raise self.error(head, "a motion has no waypoints", expected="'p V...' lines after it")
        return MotionSegment(tuple(variables), np.array(rows, dtype=np.float64)), i

    def _contacts(self, lines: list[_Line], i: int) -> tuple[AllowedContacts, int]:
        """The change of allowed contacts of the ``#@`` lines from ``lines[i]`` on."""
        allow: list[tuple[str, str]] = []
        end: list[tuple[str, str]] = []
        first = i
        while i < len(lines) and lines[i].tokens[0] == EXTENSION:
            line = lines[i]
            expected = "'#@ allow FRAME FRAME' or '#@ end FRAME FRAME'"
            if len(line.tokens) < 2 or line.tokens[1] not in CONTACT_WORDS:
                raise self.error(
                    line, "a '#@' line is not a contact statement", token=1, expected=expected
                )
            if len(line.tokens) != 4:
                raise self.error(
                    line,
                    f"'{line.tokens[1]}' takes 2 frame names, got {len(line.tokens) - 2}",
                    token=min(4, len(line.tokens) - 1),
                    expected=expected,
                )
            a, b = line.tokens[2], line.tokens[3]
            if a == b:
                raise self.error(line, f"a contact of '{a}' with itself", token=3)
            (allow if line.tokens[1] == "allow" else end).append((a, b))
            i += 1
        try:
            return AllowedContacts(tuple(allow), tuple(end)), i
        except PlanError as error:
            raise self.error(
                lines[first], error.message, expected="each pair allowed or ended"
            ) from None

    def _waypoint(self, line: _Line, count: int) -> list[float]:
        values = line.tokens[1:]
        if len(values) != count:
            raise self.error(
                line,
                f"a waypoint has {len(values)} values, the motion names {count} variables",
                token=min(count + 1, len(line.tokens) - 1),
                expected=f"{count} numbers",
            )
        row: list[float] = []
        for k, text in enumerate(values, start=1):
            try:
                value = float(text)
            except ValueError:
                raise self.error(
                    line, f"'{text}' is not a number", token=k, expected="a number"
                ) from None
            if not math.isfinite(value):
                raise self.error(
                    line, f"'{text}' is not a finite number", token=k, expected="a finite number"
                )
            row.append(value)
        return row


def parse_plan(text: str, source: str = "<plan>") -> TaskMotionPlan:
    """Parse plan-file text; ``source`` names it in error messages."""
    return _Parser(text, source).parse()


def read_plan(path: str | os.PathLike[str]) -> TaskMotionPlan:
    """Read a plan file; a missing or non-text file gives a :class:`PlanError`."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as error:
        raise PlanError(f"cannot read plan file {p}: {error.strerror or error}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        good = len(data[: error.start].decode("utf-8"))
        raise PlanError(
            f"byte 0x{data[error.start]:02x} is not UTF-8 text",
            location=location_in_text(str(p), data.decode("utf-8", errors="replace"), good),
            expected="a text file",
        ) from None
    return parse_plan(text, str(p))


def _number(value: float) -> str:
    return repr(float(value))


def _motion_lines(motion: MotionSegment) -> list[str]:
    lines = ["m\t" + "\t".join(motion.variables)]
    lines += ["p\t" + "\t".join(_number(v) for v in row) for row in motion.waypoints]
    return lines


def format_plan(plan: TaskMotionPlan) -> str:
    """The plan-file text of ``plan`` (times are not part of the format)."""
    lines = [f"# Task-motion plan (tmkit {__version__})"]
    labels = {v: k.title() for k, v in HEADER_KEYS.items()}
    for field, label in labels.items():
        for value in getattr(plan.header, field):
            lines.append(f"# {label}: {value}")
    if plan.start is not None:
        lines.append("# Start configuration")
        lines += _motion_lines(MotionSegment(plan.start.variables, plan.start.values[None, :]))
    for step in plan.steps:
        if step.action is not None:
            lines.append(f"# Action {step.action_name}")
            lines.append(f"a {step.action}")
        for segment in step.segments:
            if isinstance(segment, MotionSegment):
                lines += _motion_lines(segment)
            elif isinstance(segment, AllowedContacts):
                lines += [f"{EXTENSION} allow {a} {b}" for a, b in segment.allow]
                lines += [f"{EXTENSION} end {a} {b}" for a, b in segment.end]
            else:
                lines.append(f"r {segment.frame} {segment.new_parent}")
    return "\n".join(lines) + "\n"


def write_plan(plan: TaskMotionPlan, path: str | os.PathLike[str]) -> None:
    """Write ``plan`` to ``path`` atomically (never a half-written file)."""
    target = Path(path)
    text = format_plan(plan)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent or Path("."))
    except OSError as error:
        raise PlanError(f"cannot write plan file {target}: {error.strerror or error}") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
        os.replace(tmp, target)
    except OSError as error:
        Path(tmp).unlink(missing_ok=True)
        raise PlanError(f"cannot write plan file {target}: {error.strerror or error}") from None
