"""The syntax tree of a TMKit scene file, with source locations.

Every node records its :class:`~tmkit.scene.lexer.SourceText` and character span so
that later stages (evaluation, composition) can report errors at the exact place.
"""

from __future__ import annotations

from dataclasses import dataclass

from tmkit.errors import SourceLocation
from tmkit.scene.lexer import SourceText


@dataclass(frozen=True)
class Span:
    """Where a node is: a source and a character range."""

    source: SourceText
    offset: int
    length: int = 1

    def location(self) -> SourceLocation:
        return self.source.location(self.offset, self.length)

    def to(self, end: Span) -> Span:
        """The span from the start of this one to the end of ``end``."""
        return Span(self.source, self.offset, end.offset + end.length - self.offset)


# ---------------------------------------------------------------- expressions
@dataclass(frozen=True)
class Number:
    value: float
    span: Span


@dataclass(frozen=True)
class Name:
    """An identifier: a def, a constant, or a word such as a frame or shape name."""

    name: str
    span: Span


@dataclass(frozen=True)
class String:
    value: str
    span: Span


@dataclass(frozen=True)
class Unary:
    operator: str
    operand: Expr
    span: Span


@dataclass(frozen=True)
class Binary:
    operator: str  # + - * / ^ (``**`` is read as ``^``)
    left: Expr
    right: Expr
    span: Span


@dataclass(frozen=True)
class Vector:
    items: tuple[Expr, ...]
    span: Span


Expr = Number | Name | String | Unary | Binary | Vector


# ---------------------------------------------------------------- statements
@dataclass(frozen=True)
class Attribute:
    """``NAME VALUE;`` (``value`` is ``None`` for a bare flag such as ``no_shadow;``)."""

    name: str
    name_span: Span
    value: Expr | None
    span: Span


@dataclass(frozen=True)
class GeometryBlock:
    attributes: tuple[Attribute, ...]
    span: Span


@dataclass(frozen=True)
class FrameBlock:
    """``frame NAME { ... }``; ``items`` in order: attributes, geometry, nested frames."""

    name: str
    name_span: Span
    items: tuple[Attribute | GeometryBlock | FrameBlock, ...]
    span: Span


@dataclass(frozen=True)
class ClassDef:
    name: str
    name_span: Span
    attributes: tuple[Attribute, ...]
    span: Span


@dataclass(frozen=True)
class Def:
    name: str
    name_span: Span
    value: Expr
    span: Span


@dataclass(frozen=True)
class Include:
    path: str
    path_span: Span
    span: Span


@dataclass(frozen=True)
class AllowCollision:
    frame_a: str
    span_a: Span
    frame_b: str
    span_b: Span
    span: Span


Statement = FrameBlock | ClassDef | Def | Include | AllowCollision


@dataclass(frozen=True)
class SceneFile:
    source: SourceText
    statements: tuple[Statement, ...]
