"""The .tmp plan-file format: exact round trips, the original's files, and errors that
name the line and column."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tmkit.plan import (
    AllowedContacts,
    MotionSegment,
    PlanError,
    PlanHeader,
    PlanStep,
    Reparent,
    StartConfiguration,
    TaskMotionPlan,
    format_plan,
    parse_plan,
    read_plan,
    write_plan,
)

# A fragment in the original TMKit's style (the seed's Fig. 8), tabs and comments included.
ORIGINAL = """\
# Semantics: baxter-sussman.py
# Task Domain: tm-blocks.pddl
# Start Scene: sussman-0.robray
# Goal Scene: sussman-1.robray
m\tr_s0\tr_s1\tr_e0\tr_e1\tr_w0\tr_w1\tr_w2
p\t0.0\t0.0\t0.0\t0.0\t0.0\t0.0\t0.0
# Action: pick up object wine3 from location (shelf3 0 -1)
a PICK-UP wine3 shelf3 0 -1
# Motion Plan: starts with list of configuration variables
m r_s0 r_s1 r_e0 r_e1 r_w0 r_w1 r_w2
p 0.157 -0.785 0.0 0.785 0.0 1.57 0.0
p 0.445 -1.079 -2.09 1.544 0.535 0.252 -0.099   # trailing comment
# Reparent operation modifies scene graph
r wine3 end_effector_glass
a PUT-DOWN wine3 table -1 -1
m r_s0 r_s1 r_e0 r_e1 r_w0 r_w1 r_w2
p 0.445 -1.079 -2.099 1.544 0.535 0.252 -0.099
p 0.497 -0.980 -1.927 1.545 0.490 -0.016 -0.194
r wine3 table
"""


def test_reads_the_original_format() -> None:
    plan = parse_plan(ORIGINAL, "fig8.tmp")
    assert plan.header == PlanHeader(
        semantics=("baxter-sussman.py",),
        task_domain=("tm-blocks.pddl",),
        start_scene=("sussman-0.robray",),
        goal_scene=("sussman-1.robray",),
    )
    assert plan.start is not None and plan.start.variables[0] == "r_s0"
    assert plan.actions == ("PICK-UP wine3 shelf3 0 -1", "PUT-DOWN wine3 table -1 -1")
    pick = plan.steps[0]
    assert pick.action_name == "PICK-UP"
    assert pick.action_arguments == ("wine3", "shelf3", "0", "-1")
    motion, reparent = pick.segments
    assert isinstance(motion, MotionSegment) and motion.waypoints.shape == (2, 7)
    assert motion.waypoints[1, 2] == -2.09
    assert reparent == Reparent("wine3", "end_effector_glass")
    assert plan.reparents()[-1] == Reparent("wine3", "table")


def test_a_file_of_only_m_and_p_is_a_start_configuration() -> None:
    plan = parse_plan("m a b\np 1 2\n")
    assert plan.steps == ()
    assert plan.start is not None and plan.start.as_dict() == {"a": 1.0, "b": 2.0}


names = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_0123456789-", min_size=1, max_size=8).filter(
    lambda s: s not in ("a", "m", "p", "r")
)
floats = st.floats(allow_nan=False, allow_infinity=False, width=64)


@st.composite
def motions(draw: st.DrawFn) -> MotionSegment:
    variables = draw(st.lists(names, min_size=1, max_size=5, unique=True))
    rows = draw(st.integers(min_value=1, max_value=4))
    values = draw(st.lists(floats, min_size=rows * len(variables), max_size=rows * len(variables)))
    return MotionSegment(tuple(variables), np.array(values).reshape(rows, len(variables)))


@st.composite
def plans(draw: st.DrawFn) -> TaskMotionPlan:
    steps = []
    for _ in range(draw(st.integers(min_value=0, max_value=4))):
        action = " ".join(draw(st.lists(names, min_size=1, max_size=4)))
        segments = draw(
            st.lists(st.one_of(motions(), st.builds(Reparent, names, names)), max_size=3)
        )
        steps.append(PlanStep(action, tuple(segments)))
    start = None
    if draw(st.booleans()):
        variables = draw(st.lists(names, min_size=1, max_size=6, unique=True))
        values = draw(st.lists(floats, min_size=len(variables), max_size=len(variables)))
        start = StartConfiguration(tuple(variables), np.array(values))
    header = PlanHeader(semantics=tuple(draw(st.lists(names, max_size=2))))
    return TaskMotionPlan(steps=tuple(steps), start=start, header=header)


@settings(max_examples=300, deadline=None)
@given(plans())
def test_format_then_parse_round_trips_exactly(plan: TaskMotionPlan) -> None:
    assert parse_plan(format_plan(plan)) == plan


def test_write_is_atomic_and_reads_back(tmp_path: Path) -> None:
    plan = parse_plan(ORIGINAL)
    target = tmp_path / "plan.tmp"
    write_plan(plan, target)
    assert read_plan(target) == plan
    assert [p.name for p in tmp_path.iterdir()] == ["plan.tmp"]  # no temporary left behind


@pytest.mark.parametrize(
    ("text", "where", "message"),
    [
        ("m a b\np 1\n", "<plan>:2:3", "a waypoint has 1 values, the motion names 2 variables"),
        ("m a b\np 1 x\n", "<plan>:2:5", "'x' is not a number"),
        ("m a\np nan\n", "<plan>:2:3", "'nan' is not a finite number"),
        ("p 1 2\n", "<plan>:1:1", "a waypoint outside a motion"),
        ("m a b\na PICK x\n", "<plan>:1:1", "a motion has no waypoints"),
        ("a\n", "<plan>:1:1", "an action line names no action"),
        ("r block\n", "<plan>:1:3", "a reparent takes 2 names, got 1"),
        ("q 1 2\n", "<plan>:1:1", "unknown statement 'q'"),
        ("m a a\np 1 2\n", "<plan>:1:5", "variable 'a' is named twice"),
    ],
)
def test_errors_name_line_and_column(text: str, where: str, message: str) -> None:
    with pytest.raises(PlanError) as info:
        parse_plan(text)
    first = str(info.value).splitlines()[0]
    assert first == f"{where}: {message}"


def test_unknown_statement_lists_the_valid_ones() -> None:
    with pytest.raises(PlanError, match="expected one of: a, m, p, r"):
        parse_plan("x\n")


def test_unreadable_files_give_plan_errors(tmp_path: Path) -> None:
    with pytest.raises(PlanError, match="cannot read plan file"):
        read_plan(tmp_path / "missing.tmp")
    binary = tmp_path / "binary.tmp"
    binary.write_bytes(b"m a\np 1\n\xff\xfe")
    with pytest.raises(PlanError, match=r"binary.tmp:3:1: byte 0xff is not UTF-8") as info:
        read_plan(binary)
    assert info.value.location is not None  # (fuzzing: the line was only in the message)


def test_line_numbers_count_newlines_only() -> None:
    """Regression (fuzzing): a form feed or U+2028 inside a line started a new line, so
    errors named a line the file's editor does not show."""
    with pytest.raises(PlanError) as info:
        parse_plan("m a\x0cb\np 1 2\u2028\nq\n")
    location = info.value.location
    assert location is not None and (location.line, location.column) == (3, 1)
    plan = parse_plan("m a\x0cb\np 1 2\r\n")
    assert plan.start is not None and plan.start.variables == ("a", "b")


@settings(max_examples=500, deadline=None)
@given(st.text(alphabet="ampr# \t\n0123456789.-eE+xnaif", max_size=80))
def test_any_text_parses_or_fails_with_a_plan_error(text: str) -> None:
    try:
        parse_plan(text)
    except PlanError as error:
        assert str(error).startswith("<plan>:")


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet=st.characters(codec="utf-8", exclude_characters="\n"), max_size=60))
def test_words_and_columns_are_those_of_whitespace_splitting(raw: str) -> None:
    """The tokenizer is a regular expression (a character loop took 1.5 s for a 15 MB
    plan found by fuzzing); its words are str.split()'s, at their columns."""
    from tmkit.plan.text import _tokenize

    line = _tokenize(1, raw)
    code = raw.split("#", 1)[0]
    assert line.tokens == tuple(code.split())
    assert all(code[c - 1 :].startswith(t) for t, c in zip(line.tokens, line.columns, strict=True))


CONTACTS = """\
a PICK-UP block_a table 0 0
m j1 j2
p 0 0
p 0.5 0.25
#@ allow block_a finger_l
#@ allow finger_r block_a   # pairs are unordered
r block_a hand
a PUT-DOWN block_a table 1 0
r block_a table
#@ end block_a finger_l
#@ end block_a finger_r
"""


def test_contact_changes_read_as_segments_and_round_trip() -> None:
    plan = parse_plan(CONTACTS)
    allow, end = plan.contact_changes()
    assert allow == AllowedContacts(allow=(("block_a", "finger_l"), ("block_a", "finger_r")))
    assert end == AllowedContacts(end=(("block_a", "finger_l"), ("block_a", "finger_r")))
    kinds = [type(s).__name__ for step in plan.steps for s in step.segments]
    assert kinds == ["MotionSegment", "AllowedContacts", "Reparent", "Reparent", "AllowedContacts"]
    assert parse_plan(format_plan(plan)) == plan


def test_the_original_reads_contact_lines_as_comments() -> None:
    """What an original reader sees: everything after '#' dropped."""
    stripped = "\n".join(line.split("#", 1)[0] for line in CONTACTS.splitlines())
    plan = parse_plan(stripped)
    assert plan.contact_changes() == ()
    assert plan.reparents() == parse_plan(CONTACTS).reparents()


@pytest.mark.parametrize(
    ("line", "where", "words"),
    [
        ("#@ allow a", "1:10", "'allow' takes 2 frame names, got 1"),
        ("#@ allow a b c", "1:14", "'allow' takes 2 frame names, got 3"),
        ("#@ touch a b", "1:4", "not a contact statement"),
        ("#@", "1:1", "not a contact statement"),
        ("#@ end a a", "1:10", "a contact of 'a' with itself"),
        ("#@ allow a b\n#@ end b a", "1:1", "both allowed and ended"),
    ],
)
def test_bad_contact_lines_name_line_and_column(line: str, where: str, words: str) -> None:
    with pytest.raises(PlanError, match=words) as caught:
        parse_plan(line + "\n", "c.tmp")
    assert str(caught.value).startswith(f"c.tmp:{where}:")


@settings(max_examples=100, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.sampled_from(["allow", "end"]),
            st.sampled_from(["a", "b", "c"]),
            st.sampled_from(["a", "b", "c"]),
        ),
        max_size=8,
    ),
    st.sets(st.sampled_from([("a", "b"), ("a", "c"), ("b", "c")])),
)
def test_a_merged_change_has_the_effect_of_its_parts_in_order(
    changes: list[tuple[str, str, str]], start: set[tuple[str, str]]
) -> None:
    parts = [
        AllowedContacts(allow=((a, b),)) if word == "allow" else AllowedContacts(end=((a, b),))
        for word, a, b in changes
        if a != b
    ]
    allowed, merged = frozenset(start), AllowedContacts()
    for part in parts:
        allowed = part.applied_to(allowed)
        merged = merged.then(part)
    assert merged.applied_to(frozenset(start)) == allowed
