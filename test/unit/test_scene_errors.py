"""Every kind of bad scene input gives an error naming file:line:column, showing the
line with a caret under the offending text, and saying what was expected."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tmkit.scene.compose import load_scene
from tmkit.scene.errors import SceneError

BAXTER_URDF = "package://example-robot-data/robots/baxter_description/urdf/baxter.urdf"


def check(
    error: SceneError, file: Path, line: int, column: int, message: str, expected: str, mark: str
) -> None:
    """The rendered error: head with location, the line, carets under ``mark``, expected."""
    lines = str(error).splitlines()
    assert lines[0].startswith(f"{file}:{line}:{column}: "), lines[0]
    assert message in lines[0]
    source_line = file.read_text().splitlines()[line - 1]
    assert lines[1] == "    " + source_line.expandtabs(1)
    caret = lines[2].index("^")
    assert lines[2].count("^") == len(mark)
    assert lines[1][caret : caret + len(mark)] == mark
    assert lines[-1].startswith("expected ") and expected in lines[-1], lines[-1]


def load_error(tmp_path: Path, text: str, name: str = "scene.robray") -> tuple[SceneError, Path]:
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(SceneError) as info:
        load_scene([path])
    return info.value, path


def test_undefined_name(tmp_path: Path) -> None:
    error, path = load_error(tmp_path, "def size 0.1;\nframe a { translation [sise, 0, 0]; }\n")
    check(error, path, 2, 24, "undefined name 'sise'", "one of: cm, deg", "sise")
    assert "size" in str(error)


def test_undefined_name_with_a_dash_explains_the_rule(tmp_path: Path) -> None:
    error, path = load_error(tmp_path, "def a 1;\ndef b a-1;\n")
    check(error, path, 2, 7, "undefined name 'a-1'", "one of:", "a-1")
    assert "part of the name" in error.message


def test_duplicate_frame(tmp_path: Path) -> None:
    error, path = load_error(tmp_path, "frame table { }\nframe  table { }\n")
    check(error, path, 2, 8, "duplicate frame 'table'", "a new name", "table")
    assert f"first defined at {path}:1:7" in error.message


def test_duplicate_frame_across_files_names_both(tmp_path: Path) -> None:
    (tmp_path / "a.robray").write_text("frame block { }\n")
    path = tmp_path / "b.robray"
    path.write_text("frame block { }\n")
    with pytest.raises(SceneError) as info:
        load_scene([tmp_path / "a.robray", path])
    check(info.value, path, 1, 7, "duplicate frame 'block'", "a new name", "block")


def test_unknown_parent(tmp_path: Path) -> None:
    error, path = load_error(tmp_path, "frame table { }\nframe a {\n  parent tabel;\n}\n")
    check(error, path, 3, 10, "unknown parent frame 'tabel'", "one of: table, world", "tabel")


def test_include_cycle(tmp_path: Path) -> None:
    (tmp_path / "b.robray").write_text('frame b { }\ninclude "scene.robray";\n')
    error, _ = load_error(tmp_path, 'include "b.robray";\n')
    check(
        error,
        tmp_path / "b.robray",
        2,
        9,
        "include cycle",
        "do not include themselves",
        '"scene.robray"',
    )
    assert "b.robray -> " in error.message


def test_unknown_attribute(tmp_path: Path) -> None:
    error, path = load_error(tmp_path, "frame a {\n  translaton [0, 0, 1];\n}\n")
    check(
        error, path, 2, 3, "unknown attribute 'translaton' for a frame", "translation", "translaton"
    )


def test_geometry_attribute_in_a_frame_says_where_it_belongs(tmp_path: Path) -> None:
    error, path = load_error(tmp_path, "frame a { radius 1; }\n")
    check(error, path, 1, 11, "belongs in a 'geometry", "one of:", "radius")


@pytest.mark.parametrize(
    ("text", "message", "column", "mark", "expected"),
    [
        (
            "frame a { translation 5; }",
            "needs a vector, found the number 5",
            23,
            "5",
            "[x, y, z] in m",
        ),
        (
            "frame a { translation [1, 2]; }",
            "found a vector of 2 numbers",
            23,
            "[1, 2]",
            "[x, y, z]",
        ),
        ('frame a { offset "x"; }', "needs a number, found a string", 18, '"x"', "a number"),
        (
            "frame a { type spinning; }",
            "unknown type 'spinning'",
            16,
            "spinning",
            "one of: fixed, revolute, prismatic",
        ),
        (
            "frame a { geometry { shape box; visual 2; dimension [1,1,1]; } }",
            "needs 0 or 1, found the number 2",
            40,
            "2",
            "0 or 1",
        ),
        ("frame a { parent [1, 2]; }", "needs a name", 18, "[1, 2]", "a frame name"),
    ],
)
def test_wrong_value_types(
    tmp_path: Path, text: str, message: str, column: int, mark: str, expected: str
) -> None:
    error, path = load_error(tmp_path, text + "\n")
    check(error, path, 1, column, message, expected, mark)


def test_missing_included_file(tmp_path: Path) -> None:
    error, path = load_error(tmp_path, '\n  include "nowhere.robray";\n')
    check(
        error,
        path,
        2,
        11,
        "included file not found: 'nowhere.robray'",
        "an existing",
        '"nowhere.robray"',
    )


def test_missing_top_level_file_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(SceneError, match=r"scene source not found: 'absent.robray'"):
        load_scene(["absent.robray"])


def test_nested_frame_with_explicit_parent(tmp_path: Path) -> None:
    error, path = load_error(tmp_path, "frame a { }\nframe b {\n  frame c { parent a; }\n}\n")
    check(
        error,
        path,
        3,
        13,
        "nested in frame 'b' and also names a parent",
        "no 'parent' in a nested frame",
        "parent a;",
    )


def test_missing_mesh_in_a_scene_file(tmp_path: Path) -> None:
    error, path = load_error(tmp_path, 'frame a {\n  geometry { mesh "meshes/cup.stl"; }\n}\n')
    check(
        error,
        path,
        2,
        19,
        "mesh file not found: 'meshes/cup.stl'",
        "an existing mesh",
        '"meshes/cup.stl"',
    )


def test_joint_attributes_on_a_fixed_frame(tmp_path: Path) -> None:
    error, path = load_error(tmp_path, "frame a { limits [0, 1]; }\n")
    check(error, path, 1, 18, "needs a moving joint", "type revolute", "[0, 1]")


def test_shape_errors(tmp_path: Path) -> None:
    error, path = load_error(tmp_path, "frame a { geometry { shape box; radius 1; } }\n")
    check(error, path, 1, 40, "'radius' does not apply to a box", "only: dimension", "1")
    error, path = load_error(tmp_path, "frame a { geometry { shape sphere; } }\n")
    check(
        error,
        path,
        1,
        11,
        "sphere geometry needs 'radius'",
        "a sphere needs: radius",
        "geometry { shape sphere; }",
    )
    error, path = load_error(
        tmp_path, "frame a { geometry { shape box; dimension [1, -1, 1]; } }\n"
    )
    check(error, path, 1, 43, "must be positive", "numbers > 0", "[1, -1, 1]")


def test_class_errors(tmp_path: Path) -> None:
    error, path = load_error(
        tmp_path, "class c { isa d; }\nclass d { isa c; }\nframe f {\n  geometry { isa c; }\n}\n"
    )
    assert "includes itself: c -> d -> c" in error.message
    error, path = load_error(tmp_path, "class big { radius 2; }\nframe f { isa big; }\n")
    check(
        error,
        path,
        1,
        13,
        "class 'big' sets 'radius', which a frame does not have",
        "one of:",
        "radius",
    )
    error, path = load_error(tmp_path, "frame f { isa nothing; }\n")
    check(error, path, 1, 15, "unknown class 'nothing'", "nothing is defined yet", "nothing")
    error, path = load_error(
        tmp_path, "frame f { geometry { isa t; shape sphere; radius 1; } }\nclass t { }\n"
    )
    check(error, path, 2, 7, "defined after 'isa t' used it", "classes defined before", "t")


def test_unknown_frame_in_allow_collision(tmp_path: Path) -> None:
    error, path = load_error(tmp_path, 'frame a { }\nallow_collision a "b";\n')
    check(error, path, 2, 19, "allowed collision names unknown frame 'b'", "one of: a", '"b"')


def test_bad_urdf_xml(tmp_path: Path) -> None:
    path = tmp_path / "robot.urdf"
    path.write_text('<robot name="r">\n  <link name="a">\n</robot>\n')
    with pytest.raises(SceneError) as info:
        load_scene([path])
    error = info.value
    assert str(error).startswith(f"{path}:3:")
    assert "malformed XML" in error.message and "expected well-formed URDF XML" in str(error)


@pytest.mark.parametrize(
    ("body", "line", "message", "mark", "expected"),
    [
        (
            '<link name="a"/>\n<joint name="j" type="revolute">\n<parent link="a"/>'
            '<child link="b"/>\n</joint>',
            3,
            "unknown child link 'b'",
            '"b"',
            "one of: a",
        ),
        (
            '<link name="a"/><link name="b"/>\n<joint name="j" type="ball">\n'
            '<parent link="a"/><child link="b"/></joint>',
            2,
            "has type 'ball'",
            '"ball"',
            "one of: continuous, fixed, prismatic, revolute",
        ),
        (
            '<link name="a"/><link name="b"/>\n<joint name="j" type="fixed">\n'
            '<origin xyz="0 zero 0"/><parent link="a"/><child link="b"/></joint>',
            3,
            'xyz="0 zero 0"',
            'xyz="',
            "3 numbers",
        ),
        (
            '<link name="a"/><link name="b"/>\n<joint name="j" type="revolute">'
            '<parent link="a"/><child link="b"/></joint>',
            2,
            "has no <limit>",
            "<joint",
            "<limit",
        ),
        (
            '<link name="a">\n<visual><geometry><mesh filename="package://nopkg/m.stl"/>'
            "</geometry></visual></link>",
            2,
            "package 'nopkg'",
            "package://nopkg/m.stl",
            "a package directory",
        ),
        (
            '<link name="a">\n<visual><geometry><mesh filename="gone.dae"/>'
            "</geometry></visual></link>",
            2,
            "mesh file not found: 'gone.dae'",
            "gone.dae",
            "an existing mesh file",
        ),
        (
            '<link name="a"/><link name="b"/>\n',
            1,
            "2 root links: a, b",
            "<robot",
            "exactly one link",
        ),
    ],
)
def test_bad_urdf_structure(
    tmp_path: Path, body: str, line: int, message: str, mark: str, expected: str
) -> None:
    path = tmp_path / "robot.urdf"
    path.write_text(f'<robot name="r">{body}\n</robot>\n')
    with pytest.raises(SceneError) as info:
        load_scene([path])
    error = info.value
    assert error.location is not None and error.location.line == line, str(error)
    check(error, path, line, error.location.column, message, expected, mark)


def test_bad_srdf(tmp_path: Path) -> None:
    robot = tmp_path / "robot.urdf"
    robot.write_text(
        '<robot name="r"><link name="a"/><link name="b"/><joint name="j" '
        'type="fixed"><parent link="a"/><child link="b"/></joint></robot>'
    )
    srdf = tmp_path / "robot.srdf"
    srdf.write_text('<robot name="r">\n  <disable_collisions link1="a" link2="c"/>\n</robot>\n')
    with pytest.raises(SceneError) as info:
        load_scene([robot, srdf])
    check(info.value, srdf, 2, 39, "unknown frame 'c'", "one of: a, b, j", '"c"')


def test_unknown_source_kind(tmp_path: Path) -> None:
    path = tmp_path / "scene.yaml"
    path.write_text("{}")
    with pytest.raises(SceneError, match="cannot tell what kind") as info:
        load_scene([path])
    assert ".robray" in str(info.value)


def test_baxter_with_a_wrong_parent_for_a_table(tmp_path: Path) -> None:
    path = tmp_path / "table.robray"
    path.write_text("frame table {\n    parent right_grippr;\n}\n")
    with pytest.raises(SceneError) as info:
        load_scene([BAXTER_URDF, path], load_meshes=False)
    check(info.value, path, 2, 12, "unknown parent frame 'right_grippr'", "one of:", "right_grippr")


def test_values_must_be_finite(tmp_path: Path) -> None:
    error, path = load_error(
        tmp_path, "def big 1e300 * 1e300;\nframe a { translation [big, 0, 0]; }\n"
    )
    check(error, path, 2, 23, "not a finite number", "[x, y, z] in m (finite)", "[big, 0, 0]")


def _location_by_scanning(
    file: str, text: str, line: int, needle: str, column: int | None, after: str
) -> object:
    """The old location_on_line (it scanned the text from its start every call)."""
    from tmkit.errors import location_in_text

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


@settings(max_examples=300, deadline=None)
@given(
    text=st.text(alphabet='ab "=\n\r<>', max_size=60),
    line=st.integers(-1, 12),
    needle=st.sampled_from(["", "a", '"b"', "<a"]),
    column=st.none() | st.integers(-1, 30),
    after=st.sampled_from(["", "a=", " "]),
)
def test_a_line_index_places_locations_as_scanning_did(
    text: str, line: int, needle: str, column: int | None, after: str
) -> None:
    """The URDF importer places every frame through a LineIndex (fuzzing found the
    scan from the start per element quadratic); it must place them where scanning did."""
    from tmkit.scene.errors import LineIndex

    expected = _location_by_scanning("f", text, line, needle, column, after)
    assert LineIndex(text).location("f", line, needle, column, after) == expected


def test_a_column_on_a_carriage_return_is_the_one_after_the_line() -> None:
    """An XML parser's column may fall on a line's "\\r" (a file of one stray "\\r"; a
    CRLF line): the location names the column just after the text, inside the line."""
    from tmkit.scene.errors import location_on_line

    for text, line, column, where in (
        ("\r", 1, 2, (1, 1)),
        ("<a>\r\n<b>\r\n", 2, 4, (2, 4)),
        ("<a>\r\n<b>\r\n", 2, 5, (2, 4)),
    ):
        loc = location_on_line("f.urdf", text, line, column=column)
        assert (loc.line, loc.column) == where
        assert 1 <= loc.column <= len(loc.line_text or "") + 1
