"""Tokens of TMKit scene files (``.robray``, ``.curly``).

Comments are ``/* ... */``, ``// ...`` and ``# ...``. Identifiers are
``[a-zA-Z][a-zA-Z0-9_-]*`` — a dash inside a name is part of it, so ``a-1`` is one
name; write ``a - 1`` to subtract. Numbers are integers or decimals with an optional
exponent marked ``e`` (also ``d`` and ``s``, as the original accepted). Strings are in
double quotes with ``\\"`` and ``\\\\`` escapes. ``π`` is a name (the constant pi).
"""

from __future__ import annotations

import enum
import re
from dataclasses import dataclass

from tmkit.errors import SourceLocation, location_in_text
from tmkit.scene.errors import SceneError


@dataclass(frozen=True)
class SourceText:
    """The text of one scene file and the name it is reported under."""

    file: str
    text: str

    def location(self, offset: int, length: int = 1) -> SourceLocation:
        return location_in_text(self.file, self.text, offset, max(1, length))


class TokenKind(enum.Enum):
    NAME = "name"
    NUMBER = "number"
    STRING = "string"
    PUNCT = "punctuation"
    OPERATOR = "operator"
    END = "end of file"


@dataclass(frozen=True)
class Token:
    """One token: its kind, its text as written, its value (a float for numbers, the
    unescaped text for strings) and where it starts (0-based offset)."""

    kind: TokenKind
    text: str
    offset: int
    value: object = None

    def describe(self) -> str:
        if self.kind is TokenKind.END:
            return "the end of the file"
        if self.kind is TokenKind.STRING:
            return f"string {self.text}"
        return f"'{self.text}'"


_TOKEN = re.compile(
    r"""
    (?P<space>[ \t\r\n\f\v]+)
  | (?P<line_comment>(?://|\#)[^\n]*)
  | (?P<block_comment>/\*)
  | (?P<number>(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eEdDsS][+-]?[0-9]+)?)
  | (?P<name>[a-zA-Z][a-zA-Z0-9_\-]*|π)
  | (?P<string>")
  | (?P<operator>\*\*|[-+*/^])
  | (?P<punct>[{}()\[\],;])
    """,
    re.VERBOSE,
)
_EXPONENT = re.compile(r"[dDsS]")
_NAME_TAIL = re.compile(r"[a-zA-Z0-9_]")


def tokenize(source: SourceText) -> list[Token]:
    """All tokens of ``source``, ending with an END token; :class:`SceneError` on a
    character that starts no token, an unterminated comment or string, or a number
    run into a name (``3cm``)."""
    text = source.text
    tokens: list[Token] = []
    position = 0
    while position < len(text):
        match = _TOKEN.match(text, position)
        if match is None:
            raise SceneError(
                f"unexpected character {text[position]!r}",
                location=source.location(position),
                expected="a name, number, string, operator or one of { } ( ) [ ] , ;",
            )
        kind = match.lastgroup
        if kind == "block_comment":
            end = text.find("*/", match.end())
            if end < 0:
                raise SceneError(
                    "comment is never closed",
                    location=source.location(position, 2),
                    expected="'*/' to end the comment",
                )
            position = end + 2
            continue
        if kind == "string":
            position = _string(source, position, tokens)
            continue
        token_text = match.group()
        if kind == "number":
            end = match.end()
            if end < len(text) and _NAME_TAIL.match(text, end):
                raise SceneError(
                    f"number '{token_text}' runs into a name",
                    location=source.location(position, end - position + 1),
                    expected="an operator between them, e.g. '10*cm'",
                )
            value = float(_EXPONENT.sub("e", token_text))
            tokens.append(Token(TokenKind.NUMBER, token_text, position, value))
        elif kind == "name":
            tokens.append(Token(TokenKind.NAME, token_text, position, token_text))
        elif kind == "operator":
            tokens.append(Token(TokenKind.OPERATOR, token_text, position))
        elif kind == "punct":
            tokens.append(Token(TokenKind.PUNCT, token_text, position))
        position = match.end()
    tokens.append(Token(TokenKind.END, "", len(text)))
    return tokens


def _string(source: SourceText, start: int, tokens: list[Token]) -> int:
    """Scan the string starting at the quote at ``start``; the offset after it."""
    text = source.text
    chars: list[str] = []
    position = start + 1
    while position < len(text):
        char = text[position]
        if char == '"':
            tokens.append(
                Token(TokenKind.STRING, text[start : position + 1], start, "".join(chars))
            )
            return position + 1
        if char == "\n":
            break
        if char == "\\" and position + 1 < len(text) and text[position + 1] in '"\\':
            chars.append(text[position + 1])
            position += 2
            continue
        chars.append(char)
        position += 1
    raise SceneError(
        "string is never closed",
        location=source.location(start),
        expected="a closing '\"' on the same line",
    )
