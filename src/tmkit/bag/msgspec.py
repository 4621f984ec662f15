"""The field lines of ROS 2 interface files (``.msg``, and the sections of ``.srv`` and
``.action`` files): which other message types a definition refers to.

A line is a field ``TYPE NAME [DEFAULT]``, a constant ``TYPE NAME=VALUE``, a comment
(``#`` to the end of the line, outside quotes) or blank. ``TYPE`` is a primitive
(``float64``, ``string<=10``, ...) or a message type, ``Name`` (same package) or
``pkg/Name``, each optionally an array: ``[]``, ``[N]`` or ``[<=N]``. Only what a
recording needs is parsed here: the field names and the referenced message types, so
that a definition can be concatenated with its dependencies.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from tmkit.bag.errors import BagError
from tmkit.errors import location_in_text

PRIMITIVE_TYPES = frozenset(
    {
        "bool",
        "byte",
        "char",
        "float32",
        "float64",
        "int8",
        "uint8",
        "int16",
        "uint16",
        "int32",
        "uint32",
        "int64",
        "uint64",
        "string",
        "wstring",
    }
)
#: The line between the request and the response of a ``.srv`` file, and between the
#: goal, result and feedback of an ``.action`` file.
SECTION_SEPARATOR = "---"

_IDENT = r"[A-Za-z][A-Za-z0-9_]*"
_TYPE_RE = re.compile(
    rf"^(?P<base>{_IDENT}(?:/{_IDENT}){{0,2}})"
    r"(?P<bound><=\d+)?"
    r"(?P<array>\[(?:<=)?\d*\])?$"
)
# A field name, then "=" for a constant (a default value may contain "=" in quotes).
_NAME_RE = re.compile(rf"^(?P<name>{_IDENT})(?:\s*(?P<equals>=)|\s|$)")


@dataclass(frozen=True)
class FieldSpec:
    """One field or constant line: its type as written (without array and bound
    suffixes), its name, and whether it is a constant. ``line`` is 1-based."""

    type_name: str
    name: str
    is_constant: bool
    line: int

    @property
    def is_primitive(self) -> bool:
        return self.type_name in PRIMITIVE_TYPES

    def reference(self, package: str) -> str | None:
        """The message type this field refers to as ``pkg/Name`` (unqualified names are
        in ``package``), or ``None`` for a primitive."""
        if self.is_primitive:
            return None
        parts = self.type_name.split("/")
        if len(parts) == 1:
            return f"{package}/{parts[0]}"
        return f"{parts[0]}/{parts[-1]}"


def _strip_comment(line: str) -> str:
    """The line without its ``#`` comment; a ``#`` inside quotes is kept."""
    quote: str | None = None
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            return line[:i]
    return line


def parse_fields(text: str, file: str) -> tuple[FieldSpec, ...]:
    """The fields and constants of a message definition (one section), in order.

    Raises :class:`BagError` naming ``file``, line and column for a line that is not a
    field, a constant, a comment or blank.
    """
    fields: list[FieldSpec] = []
    offset = 0
    for number, raw in enumerate(text.split("\n"), start=1):
        line_offset = offset
        offset += len(raw) + 1
        code = _strip_comment(raw).rstrip()
        stripped = code.lstrip()
        if not stripped:
            continue
        column = len(code) - len(stripped)
        parts = stripped.split(None, 1)
        type_token = parts[0]
        rest = parts[1] if len(parts) > 1 else ""
        match = _TYPE_RE.match(type_token)
        if match is None:
            raise BagError(
                f"'{type_token}' is not a field type",
                location=location_in_text(file, text, line_offset + column, len(type_token)),
                expected="a primitive type, Name, or pkg/Name, optionally with [], [N] or [<=N]",
            )
        name_match = _NAME_RE.match(rest)
        if name_match is None:
            name_at = line_offset + column + len(type_token) + 1
            raise BagError(
                f"field of type '{type_token}' has no valid name",
                location=location_in_text(file, text, min(name_at, offset - 1)),
                expected="a field name: a letter, then letters, digits or '_'",
            )
        fields.append(
            FieldSpec(
                type_name=match.group("base"),
                name=name_match.group("name"),
                is_constant=bool(name_match.group("equals")),
                line=number,
            )
        )
    return tuple(fields)


def dependencies(text: str, file: str, package: str) -> tuple[str, ...]:
    """The message types (``pkg/Name``) a definition's fields refer to, sorted, each once.

    Constants are always primitive, so only fields contribute.
    """
    references = {
        ref
        for spec in parse_fields(text, file)
        if not spec.is_constant and (ref := spec.reference(package)) is not None
    }
    return tuple(sorted(references))


def split_sections(text: str, file: str, count: int) -> tuple[str, ...]:
    """The ``count`` sections of a ``.srv`` (2) or ``.action`` (3) file.

    Each section is the text of its lines (with a final newline when not empty).
    Raises :class:`BagError` when the file has another number of sections.
    """
    sections: list[list[str]] = [[]]
    for line in text.split("\n"):
        if line.strip() == SECTION_SEPARATOR:
            sections.append([])
        else:
            sections[-1].append(line)
    if len(sections) != count:
        raise BagError(
            f"{file}: has {len(sections)} sections separated by '{SECTION_SEPARATOR}' lines",
            expected=f"{count} sections",
        )
    out = []
    for lines in sections:
        while lines and not lines[-1].strip():
            lines.pop()
        out.append("\n".join(lines) + "\n" if lines else "")
    return tuple(out)
