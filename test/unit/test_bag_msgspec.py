"""Field lines of interface files: types, names, constants, comments, and errors that
name the line and column."""

from __future__ import annotations

import pytest

from tmkit.bag.errors import BagError
from tmkit.bag.msgspec import dependencies, parse_fields, split_sections


def test_fields_constants_arrays_bounds_and_comments() -> None:
    text = (
        "# a comment\n"
        "\n"
        "int32 FOO=1\n"
        "uint8 BAR = 2  # spaces around =\n"
        "string<=10 short_name\n"
        "float64[3] xyz\n"
        "Point[] points   # same package\n"
        "geometry_msgs/Pose[<=5] poses\n"
        'string greeting "hello # not a comment = nor a constant"\n'
        "\tbool\tflag\n"
    )
    fields = parse_fields(text, "X.msg")
    assert [(f.type_name, f.name, f.is_constant) for f in fields] == [
        ("int32", "FOO", True),
        ("uint8", "BAR", True),
        ("string", "short_name", False),
        ("float64", "xyz", False),
        ("Point", "points", False),
        ("geometry_msgs/Pose", "poses", False),
        ("string", "greeting", False),
        ("bool", "flag", False),
    ]
    assert [f.line for f in fields] == [3, 4, 5, 6, 7, 8, 9, 10]


def test_dependencies_are_qualified_sorted_and_unique() -> None:
    text = "Point a\nPoint b\nstd_msgs/Header header\ngeometry_msgs/msg/Pose p\nwstring w\n"
    assert dependencies(text, "X.msg", "geometry_msgs") == (
        "geometry_msgs/Point",
        "geometry_msgs/Pose",
        "std_msgs/Header",
    )


@pytest.mark.parametrize(
    ("text", "line", "column"),
    [
        ("int32 x\nfloat64[ y\n", 2, 1),
        ("int32 x\n   9lives y\n", 2, 4),
        ("int32\n", 1, 6),
        ("int32 x\nstring 1name\n", 2, 8),
    ],
)
def test_malformed_lines_name_line_and_column(text: str, line: int, column: int) -> None:
    with pytest.raises(BagError) as caught:
        parse_fields(text, "Bad.msg")
    assert caught.value.location is not None
    assert (caught.value.location.line, caught.value.location.column) == (line, column)
    assert str(caught.value).startswith(f"Bad.msg:{line}:{column}:")
    assert caught.value.expected


def test_sections_of_services_and_actions() -> None:
    srv = "int32 a\n---\n# nothing back\n"
    assert split_sections(srv, "S.srv", 2) == ("int32 a\n", "# nothing back\n")
    action = "int32 goal\n---\n---\nfloat64 progress\n\n"
    assert split_sections(action, "A.action", 3) == ("int32 goal\n", "", "float64 progress\n")
    with pytest.raises(BagError, match="2 sections"):
        split_sections("int32 a\n", "S.srv", 2)
