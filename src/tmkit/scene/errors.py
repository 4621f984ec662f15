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
    formats whose parser reports only line numbers (XML). To place many locations in
    one text, use a :class:`LineIndex` (this builds one each call)."""
    return LineIndex(text).location(file, line, needle, column, after)


class LineIndex:
    """The start of every line of a text, so that a location by line number costs the
    length of that line, not of the text before it."""

    def __init__(self, text: str) -> None:
        self.text = text
        starts = [0]
        found = text.find("\n")
        while found >= 0:
            starts.append(found + 1)
            found = text.find("\n", found + 1)
        self.starts = starts

    def location(
        self,
        file: str,
        line: int,
        needle: str = "",
        column: int | None = None,
        after: str = "",
    ) -> SourceLocation:
        """See :func:`location_on_line`."""
        index = min(max(0, line - 1), len(self.starts) - 1)
        offset = self.starts[index]
        end = self.starts[index + 1] - 1 if index + 1 < len(self.starts) else len(self.text)
        line_text = self.text[offset:end]
        if column is not None:
            start = max(0, column - 1)
        else:
            found = line_text.find(after + needle) if needle else -1
            start = found + len(after) if found >= 0 else 0
        length = max(1, len(needle))
        if start > len(line_text):  # past the end of the line: let the text decide
            return location_in_text(file, self.text, offset + start, length)
        visible = line_text.rstrip("\r")  # a column on the "\r" is the one after the text
        return SourceLocation(file, index + 1, min(start, len(visible)) + 1, visible, length)
