"""Where things are in a plan file's text, for errors about a plan that was parsed already.

A :class:`~tmkit.plan.model.TaskMotionPlan` keeps no line numbers; its motions and reparents
are, in order, the file's ``m`` and ``r`` statements (a start configuration is the first
``m``). :class:`PlanStatements` finds the ``n``-th statement of a kind and a word on it.
"""

from __future__ import annotations

from tmkit.errors import SourceLocation


class PlanStatements:
    """The statements of a plan file's text, to say where an error is."""

    def __init__(self, source: str, text: str | None) -> None:
        self.source = source
        self.lines: list[tuple[int, str, list[tuple[int, str]]]] = []
        for number, raw in enumerate((text or "").splitlines(), start=1):
            code = raw.split("#", 1)[0]
            tokens: list[tuple[int, str]] = []
            column = 0
            for word in code.split():
                column = code.index(word, column)
                tokens.append((column + 1, word))
                column += len(word)
            if tokens:
                self.lines.append((number, raw, tokens))

    def locate(self, keyword: str, ordinal: int, word: str) -> SourceLocation | None:
        """Where ``word`` is on the ``ordinal``-th (0-based) statement ``keyword``."""
        found = [line for line in self.lines if line[2][0][1] == keyword]
        if ordinal >= len(found):
            return None
        number, raw, tokens = found[ordinal]
        for column, token in tokens[1:]:
            if token == word:
                return SourceLocation(self.source, number, column, raw, len(word))
        return SourceLocation(self.source, number, tokens[0][0], raw, 1)
