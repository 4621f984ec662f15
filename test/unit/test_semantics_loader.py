"""Loading semantics files: our API and the original's scripts (run unchanged, with
Python 2's eager builtins and their own tmsmtpy/aminopy, never in sys.modules), and
clear errors naming file, line and column for every way a file can be wrong."""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import pytest

from tmkit.semantics import SemanticsError, load_semantics
from tmkit.semantics.registry import OperatorCall

REPO = Path(__file__).resolve().parents[2]
OURS = REPO / "config" / "domains" / "blocks" / "semantics.py"
LEGACY = REPO / "config" / "domains" / "legacy" / "tm-blocks.py"


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


NEW_STYLE = """
    from tmkit.semantics import Semantics, nop

    semantics = Semantics("tiny")
    calls = []

    @semantics.scene_state
    def state(scene, config):
        return [["HANDEMPTY"]]

    @semantics.refine("PICK-UP", "unstack")
    def pick(scene, config, op):
        return nop(scene, config, op)

    lazy = map(calls.append, [1, 2, 3])  # Python 3: nothing happens until iterated
"""

LEGACY_STYLE = """
    import tmsmtpy as tm
    import aminopy as aa

    seen = []
    map(seen.append, [1, 2, 3])          # Python 2: eager, called for its side effects
    evens = filter(lambda x: x % 2 == 0, range(6))
    assert evens == [0, 2, 4], evens
    assert zip([1], [2]) == [(1, 2)]
    assert list(xrange(2)) == [0, 1] and reduce(lambda a, b: a + b, [1, 2]) == 3

    def state(scene, config):
        return [["COUNT", str(len(seen))]]

    def pick(scene, config, op):
        return tm.op_nop(scene, config)

    tm.bind_scene_state(state)
    tm.bind_refine_operator(pick, "PICK-UP")
"""


def test_a_file_of_our_api_loads_with_python_3_builtins(tmp_path: Path) -> None:
    loaded = load_semantics(write(tmp_path, "tiny.py", NEW_STYLE))
    assert loaded.style == "tmkit" and loaded.name == "tiny"
    assert loaded.operators == ("pick-up", "unstack")
    assert loaded.scene_state(None, None) == [["HANDEMPTY"]]  # type: ignore[arg-type]
    assert not loaded.has_collision_constraint


def test_an_original_script_runs_with_eager_builtins_and_private_modules(tmp_path: Path) -> None:
    before = set(sys.modules)
    loaded = load_semantics(write(tmp_path, "legacy.py", LEGACY_STYLE))
    assert loaded.style == "tmsmtpy"
    assert loaded.operators == ("pick-up",)
    assert loaded.scene_state(None, None) == [["COUNT", "3"]]  # type: ignore[arg-type]
    assert "tmsmtpy" not in sys.modules and "aminopy" not in sys.modules
    assert set(sys.modules) - before <= {m for m in sys.modules if m.startswith("tmkit")}


def test_two_scripts_do_not_share_their_registrations(tmp_path: Path) -> None:
    first = load_semantics(write(tmp_path, "a.py", LEGACY_STYLE))
    other = LEGACY_STYLE.replace('"PICK-UP"', '"PUT-DOWN"')
    second = load_semantics(write(tmp_path, "b.py", other))
    assert first.operators == ("pick-up",) and second.operators == ("put-down",)


def test_the_shipped_semantics_load() -> None:
    ours, legacy = load_semantics(OURS), load_semantics(LEGACY)
    operators = ("pick-up", "put-down", "stack", "unstack")
    assert ours.operators == operators and legacy.operators == operators
    assert ours.has_collision_constraint and legacy.has_collision_constraint
    assert (ours.style, legacy.style) == ("tmkit", "tmsmtpy")


def error_of(path: Path) -> SemanticsError:
    with pytest.raises(SemanticsError) as caught:
        load_semantics(path)
    return caught.value


def test_a_syntax_error_names_line_and_column(tmp_path: Path) -> None:
    path = write(tmp_path, "bad.py", "x = 1\ny = (2 +\n")
    error = error_of(path)
    assert error.location is not None and error.location.file == str(path)
    assert error.location.line in (2, 3)
    assert "syntax error" in str(error)


def test_a_python_2_print_statement_is_explained(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, "py2.py", 'import tmsmtpy as tm\nprint "hello"\n'))
    assert error.location is not None and error.location.line == 2
    assert "Python 2" in error.message


def test_an_exception_while_loading_names_its_line(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, "boom.py", "a = 1\nb = {}['missing']\n"))
    assert error.location is not None and error.location.line == 2
    assert "KeyError" in error.message
    assert "b = {}['missing']" in str(error)  # the line is shown


def test_a_file_without_semantics_is_refused(tmp_path: Path) -> None:
    assert "defines no semantics" in error_of(write(tmp_path, "empty.py", "x = 1\n")).message


def test_two_semantics_objects_are_refused(tmp_path: Path) -> None:
    text = textwrap.dedent(NEW_STYLE) + "\nother = Semantics('again')\n"
    assert "2 Semantics objects" in error_of(write(tmp_path, "two.py", text)).message


def test_semantics_without_a_refinement_are_refused(tmp_path: Path) -> None:
    text = "from tmkit.semantics import Semantics\ns = Semantics()\ns.scene_state(len)\n"
    assert "no refinement function" in error_of(write(tmp_path, "norefine.py", text)).message


def test_a_missing_file_is_an_error_not_a_traceback(tmp_path: Path) -> None:
    error = error_of(tmp_path / "nowhere.py")
    assert "cannot read semantics file" in error.message


def test_a_bug_in_a_semantics_function_names_the_function_and_line(tmp_path: Path) -> None:
    text = NEW_STYLE.replace('return [["HANDEMPTY"]]', "return 1 / 0")
    loaded = load_semantics(write(tmp_path, "buggy.py", text))
    with pytest.raises(SemanticsError) as caught:
        loaded.scene_state(None, None)  # type: ignore[arg-type]
    error = caught.value
    assert "scene_state raised ZeroDivisionError" in error.message
    assert error.location is not None and error.location.line == 9


def test_a_refinement_must_return_a_fragment_from_its_start(tmp_path: Path) -> None:
    text = NEW_STYLE.replace("return nop(scene, config, op)", "return 42")
    loaded = load_semantics(write(tmp_path, "notfragment.py", text))
    with pytest.raises(SemanticsError, match="returned int, not a plan fragment"):
        loaded.refine(None, None, OperatorCall("PICK-UP", ("a",)))  # type: ignore[arg-type]
    with pytest.raises(SemanticsError, match="no refinement function for operator 'STACK'"):
        loaded.refine(None, None, OperatorCall("STACK", ("a", "b")))  # type: ignore[arg-type]


def test_facts_that_are_not_a_list_are_refused(tmp_path: Path) -> None:
    text = NEW_STYLE.replace('return [["HANDEMPTY"]]', 'return "HANDEMPTY"')
    loaded = load_semantics(write(tmp_path, "notlist.py", text))
    with pytest.raises(SemanticsError, match="not a list of facts"):
        loaded.scene_state(None, None)  # type: ignore[arg-type]
