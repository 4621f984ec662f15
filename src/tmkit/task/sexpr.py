"""S-expressions with positions: the lexical layer of PDDL.

:func:`read_sexprs` turns PDDL text into :class:`Symbol` and :class:`SList` nodes that
remember where they came from, so that every later error can point at the offending
text. Facts given from code (nested prefix lists, see :mod:`tmkit.task.facts`) become the
same nodes through :func:`from_prefix_list`; those remember their position in the
list (``init[3][1]``) instead of a file position.

Comments start with ``;`` and run to the end of the line. Names are compared without
regard to case (``Symbol.key`` is the lower-case form), as PDDL requires.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

from tmkit.errors import SourceLocation, location_in_text
from tmkit.task.errors import FactError, PddlError, TaskError

_TOKEN = re.compile(r"\(|\)|;[^\n]*|[^\s();]+")
OPEN, CLOSE = "(", ")"
#: The deepest nesting of parentheses a PDDL file may use (real domains use about 10;
#: the parsers after this one recurse once per level).
MAX_DEPTH = 64


@dataclass(frozen=True)
class Source:
    """Where nodes come from: a file (``text`` set), or one expression from code (``text``
    is ``None``; ``name`` is its position, e.g. ``init[3]``, and ``expression`` its form)."""

    name: str
    text: str | None = None
    expression: str = ""


@dataclass(frozen=True, slots=True)
class Symbol:
    """A word: a name, a variable (``?x``), a keyword (``:action``) or ``-``."""

    text: str
    source: Source
    offset: int = -1
    path: str = ""

    @property
    def key(self) -> str:
        """The canonical (lower-case) form names are compared by."""
        return self.text.lower()

    @property
    def length(self) -> int:
        return len(self.text)


@dataclass(frozen=True, slots=True)
class SList:
    """A parenthesized list; ``offset`` and ``end`` are the offsets of its parentheses."""

    items: tuple[Node, ...]
    source: Source
    offset: int = -1
    end: int = -1
    path: str = ""

    @property
    def length(self) -> int:
        return max(1, self.end - self.offset + 1) if self.end >= 0 else 1

    def head_key(self) -> str | None:
        """The lower-case first word, or ``None`` when the list is empty or starts with a list."""
        if self.items and isinstance(self.items[0], Symbol):
            return self.items[0].key
        return None


Node = Symbol | SList


def read_sexprs(text: str, file: str) -> list[Node]:
    """Every top-level s-expression of ``text`` (a file named ``file``), in order.

    Raises :class:`PddlError` at an unexpected ``)``, at a ``(`` that is never closed,
    and at a ``(`` nested more than :data:`MAX_DEPTH` levels deep.
    """
    source = Source(file, text)
    stack: list[tuple[int, list[Node]]] = []
    top: list[Node] = []
    for match in _TOKEN.finditer(text):
        token = match.group()
        start = match.start()
        if token == OPEN:
            if len(stack) >= MAX_DEPTH:
                raise PddlError(
                    f"parentheses nested more than {MAX_DEPTH} levels deep",
                    location=location_in_text(file, text, start),
                    expected=f"at most {MAX_DEPTH} levels of parentheses",
                )
            stack.append((start, []))
        elif token == CLOSE:
            if not stack:
                raise PddlError(
                    "unbalanced parentheses: this ')' closes nothing",
                    location=location_in_text(file, text, start),
                    expected="every ')' to close an earlier '('",
                )
            opened, items = stack.pop()
            node = SList(tuple(items), source, opened, start)
            (stack[-1][1] if stack else top).append(node)
        elif token[0] == ";":
            continue
        else:
            (stack[-1][1] if stack else top).append(Symbol(token, source, start))
    if stack:
        opened = stack[-1][0]
        raise PddlError(
            f"unbalanced parentheses: this '(' is never closed ({len(stack)} still open "
            "at the end of the file)",
            location=location_in_text(file, text, opened),
            expected="a ')' for every '('",
        )
    return top


PrefixExpr = str | Sequence["PrefixExpr"]


def from_prefix_list(value: object, origin: str, path: str) -> Node:
    """A node for a nested prefix list from code, e.g. ``["ON", "a", "b"]``.

    ``origin`` names the collection (``"init"``), ``path`` the position (``"init[3]"``).
    Strings become symbols and lists become lists; anything else is a :class:`FactError`.
    """
    return _from_prefix(value, Source(path, None, repr(value)), path)


def _from_prefix(value: object, source: Source, path: str) -> Node:
    if isinstance(value, str):
        if not value or any(c.isspace() or c in "();" for c in value):
            raise FactError(
                f"{_where(source, path)}: {value!r} is not a name",
                expected="a non-empty name without spaces, parentheses or ';'",
            )
        return Symbol(value, source, path=path)
    if isinstance(value, (list, tuple)):
        items = tuple(_from_prefix(item, source, f"{path}[{i}]") for i, item in enumerate(value))
        return SList(items, source, path=path)
    raise FactError(
        f"{_where(source, path)}: {value!r} is a {type(value).__name__}",
        expected="a name (str) or a list in prefix form such as ['ON', 'a', 'b']",
    )


def _where(source: Source, path: str) -> str:
    """``init[3]: ['ON', 'a']`` and, for a part of it, `` (at init[3][1])``."""
    where = f"{source.name}: {source.expression}"
    return where if path == source.name else f"{where} (at {path})"


def text_of(node: Node) -> str:
    """A symbol's text as written, or a list rendered (for quoting names in messages)."""
    return node.text if isinstance(node, Symbol) else render(node)


def render(node: Node) -> str:
    """The node as text: PDDL syntax for file nodes, list syntax for nodes from code."""
    if node.source.text is None:
        return repr(_to_python(node))
    if isinstance(node, Symbol):
        return node.text
    return "(" + " ".join(render(item) for item in node.items) + ")"


def _to_python(node: Node) -> object:
    if isinstance(node, Symbol):
        return node.text
    return [_to_python(item) for item in node.items]


def location_of(node: Node) -> SourceLocation | None:
    """The file location of a node, or ``None`` for nodes from code."""
    text = node.source.text
    if text is None or node.offset < 0:
        return None
    return location_in_text(node.source.name, text, node.offset, node.length)


def node_error(
    node: Node, message: str, *, expected: str | None = None, show: bool = True
) -> TaskError:
    """The error for bad input at ``node``: a :class:`PddlError` with its file location,
    or a :class:`FactError` naming its position in the list and the expression."""
    location = location_of(node)
    if location is not None:
        return PddlError(message, location=location, expected=expected)
    return FactError(
        f"{_where(node.source, node.path or node.source.name)}: {message}", expected=expected
    )
