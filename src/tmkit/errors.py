"""The error base of the tmkit core, and source locations for errors in input files.

Every error the core raises for bad input or a failed request derives from
:class:`TmkitError`. Each subpackage defines its own subclass (``SceneError``,
``TaskError``, ...), so callers can catch one layer's errors. An error that comes
from a file carries a :class:`SourceLocation`; its message then names the file,
line and column, shows the offending line with a caret under the column, and says
what was expected, in the style of a compiler::

    table.robray:12:12: unknown parent frame 'tabel'
        parent tabel;
               ^
    expected one of: front_table, table_base, world
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

#: How many names an "expected one of" list shows before it is cut short.
MAX_LISTED_NAMES = 12


@dataclass(frozen=True)
class SourceLocation:
    """A position in a text file: 1-based line and column.

    ``line_text`` is the whole line (without its newline) when it is known, so the
    message can show it; ``length`` is how many characters the caret marks.
    """

    file: str
    line: int
    column: int
    line_text: str | None = None
    length: int = 1

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"

    def excerpt(self) -> str:
        """The offending line, indented, with carets under the marked columns."""
        if self.line_text is None:
            return ""
        text = self.line_text.expandtabs(1)
        if len(text) > 200:  # very long lines: show a window around the column
            start = max(0, self.column - 100)
            text = ("..." if start else "") + text[start : start + 200]
            caret_col = self.column - start + (3 if start else 0)
        else:
            caret_col = self.column
        marks = "^" * max(1, min(self.length, 80))
        return f"    {text}\n    {' ' * max(0, caret_col - 1)}{marks}"


def location_in_text(file: str | Path, text: str, offset: int, length: int = 1) -> SourceLocation:
    """The :class:`SourceLocation` of character ``offset`` (0-based) in ``text``."""
    offset = max(0, min(offset, len(text)))
    line = text.count("\n", 0, offset) + 1
    line_start = text.rfind("\n", 0, offset) + 1
    line_end = text.find("\n", offset)
    if line_end < 0:
        line_end = len(text)
    line_text = text[line_start:line_end].rstrip("\r")
    return SourceLocation(
        file=str(file),
        line=line,
        # A line's "\r" (of "\r\n", or a stray one) is not part of its text: an offset
        # on it is the column just after the text.
        column=min(offset - line_start + 1, len(line_text) + 1),
        line_text=line_text,
        length=length,
    )


def one_of(names: Iterable[str]) -> str:
    """``"one of: a, b, c"`` for an error's ``expected`` text (sorted, cut short)."""
    ordered = sorted(set(names))
    if not ordered:
        return "nothing is defined yet"
    shown = ", ".join(ordered[:MAX_LISTED_NAMES])
    more = len(ordered) - MAX_LISTED_NAMES
    return f"one of: {shown}" + (f" (and {more} more)" if more > 0 else "")


class TmkitError(Exception):
    """Base of every error the tmkit core raises on purpose.

    ``message`` says what is wrong; ``location`` (optional) where in which file;
    ``expected`` (optional) what would have been valid there.
    """

    def __init__(
        self,
        message: str,
        *,
        location: SourceLocation | None = None,
        expected: str | None = None,
    ) -> None:
        self.message = message
        self.location = location
        self.expected = expected
        super().__init__(self.render())

    def render(self) -> str:
        """The full, multi-line message (what ``str(error)`` gives)."""
        head = f"{self.location}: {self.message}" if self.location else self.message
        parts = [head]
        if self.location is not None:
            excerpt = self.location.excerpt()
            if excerpt:
                parts.append(excerpt)
        if self.expected:
            parts.append(f"expected {self.expected}")
        return "\n".join(parts)

    def __reduce__(self) -> tuple[object, ...]:
        # Keep errors picklable (they cross process boundaries in tests and nodes).
        return (_rebuild_error, (type(self), self.message, self.location, self.expected))


def _rebuild_error(
    cls: type[TmkitError],
    message: str,
    location: SourceLocation | None,
    expected: str | None,
) -> TmkitError:
    error = cls.__new__(cls)
    TmkitError.__init__(error, message, location=location, expected=expected)
    return error
