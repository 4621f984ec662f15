"""Error messages name the file, line and column, show the line with a caret, and say
what was expected."""

from __future__ import annotations

import pickle

from tmkit.errors import TmkitError, location_in_text, one_of


def test_location_of_offset_counts_lines_and_columns() -> None:
    text = "frame a {\n  parent tabel;\n}\n"
    offset = text.index("tabel")
    loc = location_in_text("s.robray", text, offset, length=5)
    assert (loc.line, loc.column) == (2, 10)
    assert loc.line_text == "  parent tabel;"
    assert str(loc) == "s.robray:2:10"


def test_an_offset_on_a_carriage_return_is_the_column_after_the_line() -> None:
    for text, offset, where in (
        ("\r", 1, (1, 1)),  # a file of one stray "\r", its end
        ("ab\r\ncd", 2, (1, 3)),  # the "\r" of "\r\n"
        ("ab\r\ncd", 5, (2, 2)),
    ):
        loc = location_in_text("f.pddl", text, offset)
        assert (loc.line, loc.column) == where
        assert 1 <= loc.column <= len(loc.line_text) + 1


def test_message_shows_line_caret_and_expected() -> None:
    text = "frame a {\n  parent tabel;\n}\n"
    loc = location_in_text("s.robray", text, text.index("tabel"), length=5)
    error = TmkitError("unknown parent frame 'tabel'", location=loc, expected=one_of(["table"]))
    lines = str(error).splitlines()
    assert lines[0] == "s.robray:2:10: unknown parent frame 'tabel'"
    assert lines[1] == "      parent tabel;"
    assert lines[2] == "             ^^^^^"
    assert lines[3] == "expected one of: table"


def test_long_lines_are_windowed_around_the_column() -> None:
    text = "x" * 5000 + "BAD" + "y" * 5000
    loc = location_in_text("f", text, 5000, length=3)
    excerpt = loc.excerpt().splitlines()
    assert len(excerpt[0]) < 300
    caret_at = excerpt[1].index("^")
    assert excerpt[0][caret_at : caret_at + 3] == "BAD"


def test_one_of_sorts_and_cuts_long_lists() -> None:
    assert one_of(["b", "a", "a"]) == "one of: a, b"
    assert "(and 8 more)" in one_of([f"n{i:02d}" for i in range(20)])
    assert one_of([]) == "nothing is defined yet"


def test_errors_survive_pickling() -> None:
    error = TmkitError("boom", expected="nothing")
    copy = pickle.loads(pickle.dumps(error))
    assert type(copy) is TmkitError
    assert str(copy) == str(error)
