"""The scene layer's error: bad scene input, or a scene change that cannot be made.

Every error the scene layer raises on purpose is a :class:`SceneError`. Errors about a
file carry a :class:`~tmkit.errors.SourceLocation` (file, line, column, the line with a
caret) and say what was expected; errors about a request (an unknown frame, a cycle)
name the offending frame and list the valid names.
"""

from __future__ import annotations

from tmkit.errors import SourceLocation, TmkitError, location_in_text


class SceneError(TmkitError):
    """A scene file, URDF, SRDF or compiled scene is wrong, or a scene change is invalid."""


def location_on_line(
    file: str,
    text: str,
    line: int,
    needle: str = "",
    column: int | None = None,
    after: str = "",
) -> SourceLocation:
    """The location of ``needle`` on 1-based ``line`` of ``text`` (of ``after + needle``
    when ``after`` is given; or of ``column``, 1-based; else the line's start), for
    formats whose parser reports only line numbers (XML)."""
    offset = 0
    for _ in range(max(0, line - 1)):
        found = text.find("\n", offset)
        if found < 0:
            break
        offset = found + 1
    end = text.find("\n", offset)
    line_text = text[offset : end if end >= 0 else len(text)]
    if column is not None:
        start = max(0, column - 1)
    else:
        found = line_text.find(after + needle) if needle else -1
        start = found + len(after) if found >= 0 else 0
    return location_in_text(file, text, offset + start, max(1, len(needle)))
