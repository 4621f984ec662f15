"""Lexing and parsing TMKit scene files."""

from __future__ import annotations

import pytest

from tmkit.scene.errors import SceneError
from tmkit.scene.lexer import SourceText, TokenKind, tokenize
from tmkit.scene.parser import parse
from tmkit.scene.syntax import (
    AllowCollision,
    Attribute,
    Binary,
    ClassDef,
    Def,
    FrameBlock,
    GeometryBlock,
    Include,
    Name,
    Number,
    Unary,
    Vector,
)


def source(text: str) -> SourceText:
    return SourceText("test.robray", text)


def test_tokens_skip_all_comment_styles_and_read_numbers() -> None:
    tokens = tokenize(source('a /* x \n y */ b // c\n # d\n 1.5e2 .5 2d1 3s0 π x-y_1 "s\\"q"'))
    kinds = [(t.kind, t.value) for t in tokens]
    assert kinds == [
        (TokenKind.NAME, "a"),
        (TokenKind.NAME, "b"),
        (TokenKind.NUMBER, 150.0),
        (TokenKind.NUMBER, 0.5),
        (TokenKind.NUMBER, 20.0),
        (TokenKind.NUMBER, 3.0),
        (TokenKind.NAME, "π"),
        (TokenKind.NAME, "x-y_1"),
        (TokenKind.STRING, 's"q'),
        (TokenKind.END, None),
    ]


def test_operators_and_offsets() -> None:
    tokens = tokenize(source("2**3 ^ -1"))
    assert [t.text for t in tokens[:-1]] == ["2", "**", "3", "^", "-", "1"]
    assert [t.offset for t in tokens[:-1]] == [0, 1, 3, 5, 7, 8]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a /* never closed", "comment is never closed"),
        ('include "x.robray;\n', "string is never closed"),
        ("def a 3cm;", "runs into a name"),
        ("def a 1 @ 2;", "unexpected character '@'"),
    ],
)
def test_lexical_errors(text: str, message: str) -> None:
    with pytest.raises(SceneError, match=message):
        tokenize(source(text))


def test_statements_and_nesting() -> None:
    tree = parse(
        source(
            'include "other.robray";\n'
            "def size 2 * (1 + x) ^ 2;\n"
            "class block { shape box; isa moveable; }\n"
            "frame table { translation [1, -2, 3]; geometry { no_shadow; }\n"
            "  frame leg { rpy [0, 0, pi/2]; } }\n"
            'allow_collision a "b";\n'
        )
    )
    include, definition, klass, frame, allow = tree.statements
    assert isinstance(include, Include) and include.path == "other.robray"
    assert isinstance(definition, Def) and definition.name == "size"
    value = definition.value
    assert isinstance(value, Binary) and value.operator == "*"
    assert isinstance(value.right, Binary) and value.right.operator == "^"
    assert isinstance(klass, ClassDef) and [a.name for a in klass.attributes] == ["shape", "isa"]
    assert isinstance(frame, FrameBlock) and frame.name == "table"
    attribute, geometry, nested = frame.items
    assert isinstance(attribute, Attribute) and isinstance(attribute.value, Vector)
    assert isinstance(attribute.value.items[1], Unary)
    assert isinstance(geometry, GeometryBlock) and geometry.attributes[0].value is None
    assert isinstance(nested, FrameBlock) and nested.name == "leg"
    assert isinstance(allow, AllowCollision) and (allow.frame_a, allow.frame_b) == ("a", "b")


def test_power_is_right_associative_and_binds_tighter_than_unary_minus() -> None:
    tree = parse(source("def a -2^3^2;"))
    value = tree.statements[0].value
    assert isinstance(value, Unary)
    power = value.operand
    assert isinstance(power, Binary) and power.operator == "^"
    assert isinstance(power.left, Number) and isinstance(power.right, Binary)
    assert isinstance(power.right.left, Number) and power.right.left.value == 3


def test_spans_point_at_the_source() -> None:
    text = "frame table {\n  parent tabel;\n}\n"
    tree = parse(source(text))
    parent = tree.statements[0].items[0]
    assert isinstance(parent.value, Name)
    location = parent.value.span.location()
    assert (location.line, location.column, location.length) == (2, 10, 5)


@pytest.mark.parametrize(
    ("text", "message", "where"),
    [
        ("frame a { parent b }", "expected ';' after attribute 'parent', found '}'", (1, 20)),
        ("frame { }", "expected a frame name after 'frame', found '{'", (1, 7)),
        ("frame a { translation [1, 2; }", "expected ']' to close the vector", (1, 28)),
        ("framee a { }", "expected a statement, found 'framee'", (1, 1)),
        ("frame a {\n  parent b;\n", "frame 'a' is never closed", (3, 1)),
        ("class c { geometry { } }", "cannot be inside a class 'c'", (1, 11)),
        ("include other;", "expected a file name after 'include'", (1, 9)),
        ("def a (1 + ;", "expected a value, found ';'", (1, 12)),
    ],
)
def test_syntax_errors_name_the_place(text: str, message: str, where: tuple[int, int]) -> None:
    with pytest.raises(SceneError) as error:
        parse(source(text))
    assert message in error.value.message
    assert error.value.location is not None
    assert (error.value.location.line, error.value.location.column) == where
    assert error.value.expected


# Regressions found by fuzzing (test/fuzz/test_fuzz_scene.py): deep nesting raised a raw
# RecursionError instead of a SceneError at the place where the nesting goes too deep.
@pytest.mark.parametrize(
    "text",
    [
        "def x " + "(" * 2000 + "1" + ")" * 2000 + ";",
        "def x " + "[" * 2000 + "1" + "]" * 2000 + ";",
        "def x " + "-" * 2000 + "1;",
        "def x 1" + "^1" * 2000 + ";",
        "".join(f"frame f{i} {{ " for i in range(2000)) + "}" * 2000,
    ],
)
def test_nesting_deeper_than_the_limit_is_a_located_error(text: str) -> None:
    from tmkit.scene.parser import MAX_NESTING

    with pytest.raises(SceneError, match=f"nested more than {MAX_NESTING} levels") as info:
        parse(source(text))
    assert info.value.location is not None and info.value.location.line == 1


def test_nesting_up_to_the_limit_parses() -> None:
    from tmkit.scene.parser import MAX_NESTING

    depth = MAX_NESTING - 1
    parse(source("def x " + "(" * depth + "1" + ")" * depth + ";"))
    parse(source("".join(f"frame f{i} {{ " for i in range(MAX_NESTING)) + "}" * MAX_NESTING))
