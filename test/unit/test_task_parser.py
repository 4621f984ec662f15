"""The PDDL front end: s-expressions with positions, domains, problems, errors, writer."""

from __future__ import annotations

from pathlib import Path

import pytest

from tmkit.task.domain_parser import SUPPORTED_REQUIREMENTS, parse_domain, parse_domain_file
from tmkit.task.errors import PddlError
from tmkit.task.model import (
    Add,
    And,
    Assign,
    Atom,
    Delete,
    Eq,
    Exists,
    Forall,
    ForallEffect,
    FTerm,
    Imply,
    Not,
    Obj,
    Or,
    Var,
    When,
)
from tmkit.task.problem_parser import parse_problem, parse_problem_file
from tmkit.task.sexpr import SList, Symbol, read_sexprs
from tmkit.task.writer import domain_text, problem_text

DOMAINS = Path(__file__).resolve().parents[2] / "config" / "domains"
ALL_PROBLEMS = sorted(p for p in DOMAINS.glob("*/*.pddl") if p.name != "domain.pddl")

FEATURES = """
; every supported construct in one domain
(define (domain Features)
  (:requirements :strips :typing :negative-preconditions :disjunctive-preconditions
                 :equality :quantified-preconditions :conditional-effects :derived-predicates
                 :object-fluents)
  (:types block place - thing robot)
  (:constants Home - place)
  (:predicates (At ?t - thing ?p - place) (Free ?r - robot) (Near ?x - (either block place))
               (Ready))
  (:functions (Holding ?r - robot) - (either block place))
  (:derived (Ready) (forall (?r - robot) (Free ?r)))
  (:action Go
    :parameters (?r - robot ?from ?to - place)
    :precondition (and (not (= ?from ?to)) (or (Free ?r) (exists (?b - block) (Near ?b)))
                       (imply (Ready) (Near ?to)) (= (Holding ?r) Home))
    :effect (and (when (Near ?from) (not (Near ?from)))
                 (forall (?b - block) (when (At ?b ?from) (At ?b ?to)))
                 (assign (Holding ?r) ?to) (Near ?to))))
"""

FEATURES_PROBLEM = """
(define (problem f1) (:domain FEATURES)
  (:objects R1 - robot b1 B2 - block Kitchen - place)
  (:init (Free r1) (at b1 home) (= (holding R1) HOME) (not (near kitchen)))
  (:goal (and (at b1 kitchen) (exists (?p - place) (near ?p)))))
"""


def _at(text: str, needle: str, occurrence: int = 0) -> str:
    """``line:column`` (1-based) of an occurrence of ``needle`` in ``text``."""
    offset = -1
    for _ in range(occurrence + 1):
        offset = text.index(needle, offset + 1)
    line = text.count("\n", 0, offset) + 1
    return f"{line}:{offset - (text.rfind(chr(10), 0, offset) + 1) + 1}"


def _error(text: str, file: str = "d.pddl", problem: str | None = None) -> PddlError:
    with pytest.raises(PddlError) as info:
        domain = parse_domain(text, file)
        if problem is not None:
            parse_problem(problem, "p.pddl", domain)
    return info.value


# --- s-expressions ------------------------------------------------------------------


def test_reader_keeps_positions_and_skips_comments() -> None:
    nodes = read_sexprs("; c\n(a (b ?c) ; d\n  e)\n", "f")
    assert len(nodes) == 1
    top = nodes[0]
    assert isinstance(top, SList) and top.offset == 4
    inner = top.items[1]
    assert isinstance(inner, SList)
    assert [i.text for i in inner.items if isinstance(i, Symbol)] == ["b", "?c"]
    last = top.items[2]
    assert isinstance(last, Symbol) and last.text == "e" and last.key == "e"


def test_unclosed_parenthesis_points_at_the_open_one() -> None:
    with pytest.raises(PddlError) as info:
        read_sexprs("(define (domain d)\n  (:predicates (p ?x)\n", "bad.pddl")
    message = str(info.value)
    assert message.startswith("bad.pddl:2:3: unbalanced parentheses")
    assert "never closed" in message and "expected a ')' for every '('" in message


def test_stray_close_parenthesis_is_located() -> None:
    with pytest.raises(PddlError) as info:
        read_sexprs("(a)\n (b))\n", "x.pddl")
    assert str(info.value).startswith("x.pddl:2:5: unbalanced parentheses: this ')' closes nothing")


# --- domains and problems -----------------------------------------------------------


@pytest.mark.parametrize("path", ALL_PROBLEMS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_shipped_domain_and_problem_parses(path: Path) -> None:
    domain = parse_domain_file(path.parent / "domain.pddl")
    problem = parse_problem_file(path, domain)
    assert problem.domain is domain
    assert problem.init_atoms or problem.init_values


def test_every_construct_parses_into_the_model() -> None:
    domain = parse_domain(FEATURES, "features.pddl")
    assert domain.name == "features" and domain.spell("features") == "Features"
    assert domain.types.is_subtype("block", "thing") and not domain.types.is_subtype(
        "robot", "thing"
    )
    assert domain.constants == {"home": ("place",)}
    assert domain.predicates["near"].params[0].types == ("block", "place")
    assert domain.functions["holding"].value_types == ("block", "place")
    (rule,) = domain.derived
    assert rule.predicate == "ready" and isinstance(rule.body, Forall)
    go = domain.actions[0]
    assert go.name == "go" and [p.name for p in go.params] == ["?r", "?from", "?to"]
    pre = go.precondition
    assert isinstance(pre, And)
    assert pre.args[0] == Not(Eq(Var("?from"), Var("?to")))
    assert isinstance(pre.args[1], Or) and isinstance(pre.args[1].args[1], Exists)
    assert isinstance(pre.args[2], Imply)
    assert pre.args[3] == Eq(FTerm("holding", (Var("?r"),)), Obj("home"))
    when, forall, assign, add = go.effects
    assert isinstance(when, When) and when.effects == (Delete(Atom("near", (Var("?from"),))),)
    assert isinstance(forall, ForallEffect) and isinstance(forall.effects[0], When)
    assert assign == Assign(FTerm("holding", (Var("?r"),)), Var("?to"))
    assert add == Add(Atom("near", (Var("?to"),)))


def test_names_are_case_insensitive_and_keep_their_spelling() -> None:
    domain = parse_domain(FEATURES, "features.pddl")
    problem = parse_problem(FEATURES_PROBLEM, "p.pddl", domain)
    assert ("free", "r1") in problem.init_atoms and ("at", "b1", "home") in problem.init_atoms
    assert problem.init_values == {("holding", "r1"): "home"}
    assert (
        problem.spell("r1") == "R1"
        and problem.spell("b2") == "B2"
        and problem.spell("home") == "Home"
    )
    # constants come first, then the objects in declaration order; subtypes count
    assert problem.objects_of(("thing",)) == ("home", "b1", "b2", "kitchen")
    assert problem.objects_of(("robot",)) == ("r1",)
    assert set(problem.objects_of(("place",))) == {"home", "kitchen"}


def test_writer_round_trips_domains_and_problems() -> None:
    for path in [*ALL_PROBLEMS]:
        domain = parse_domain_file(path.parent / "domain.pddl")
        problem = parse_problem_file(path, domain)
        again = parse_domain(domain_text(domain), "again.pddl")
        assert again.actions == domain.actions and again.derived == domain.derived
        assert again.predicates == domain.predicates and again.functions == domain.functions
        reparsed = parse_problem(problem_text(problem), "again-p.pddl", again)
        assert reparsed.init_atoms == problem.init_atoms
        assert reparsed.init_values == problem.init_values and reparsed.goal == problem.goal
    features = parse_domain(FEATURES, "f.pddl")
    assert parse_domain(domain_text(features), "f2.pddl").actions == features.actions


# --- errors: file:line:column, the offending text, the expected syntax ----------------


BASE = """(define (domain d) (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x - block ?y - block) (clear ?x - block))
  (:action a :parameters (?x - block) :precondition (clear ?x) :effect (not (clear ?x))))
"""


def test_undeclared_type_names_file_line_column_and_the_types() -> None:
    text = BASE.replace("(clear ?x - block))\n", "(clear ?x - blok))\n")
    lines = str(_error(text)).splitlines()
    assert lines[0] == f"d.pddl:{_at(text, 'blok')}: undeclared type 'blok'"
    assert lines[2].strip() == "^^^^"
    assert lines[-1] == "expected one of: block, object"


def test_undeclared_predicate_and_wrong_arity_are_located() -> None:
    text = BASE.replace(":precondition (clear ?x)", ":precondition (clearr ?x)")
    error = _error(text)
    assert str(error).startswith(f"d.pddl:{_at(text, 'clearr')}: undeclared predicate 'clearr'")
    assert "expected one of: clear, on" in str(error)
    text = BASE.replace(":precondition (clear ?x)", ":precondition (on ?x)")
    error = _error(text)
    assert str(error).startswith(
        f"d.pddl:{_at(text, '(on ?x)')}: wrong number of arguments: predicate 'on' takes 2, got 1"
    )
    assert str(error).splitlines()[-1] == "expected (on ?x ?y)"


def test_unbound_variable_and_undeclared_object_are_located() -> None:
    text = BASE.replace(":precondition (clear ?x)", ":precondition (clear ?z)")
    error = _error(text)
    assert str(error).startswith(f"d.pddl:{_at(text, '?z')}: unbound variable '?z'")
    assert str(error).splitlines()[-1] == "expected one of: ?x"
    problem = "(define (problem p) (:domain d) (:objects a - block)\n"
    problem += " (:init (clear b)) (:goal (clear a)))"
    error = _error(BASE, problem=problem)
    assert str(error).startswith(f"p.pddl:{_at(problem, 'b)')}: undeclared object 'b'")
    assert str(error).splitlines()[-1] == "expected one of: a"


def test_unsupported_requirement_lists_what_is_supported() -> None:
    text = BASE.replace(":strips :typing", ":strips :numeric-fluents")
    error = _error(text)
    assert str(error).startswith(
        f"d.pddl:{_at(text, ':numeric')}: unsupported requirement ':numeric-fluents'"
    )
    assert all(r in str(error) for r in (":adl", ":derived-predicates"))
    assert len(SUPPORTED_REQUIREMENTS) >= 12


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            (":effect (not (clear ?x))", ":effect (increase (clear ?x) 1)"),
            "unsupported effect 'increase'",
        ),
        ((":effect (not (clear ?x))", ":effect (or (clear ?x))"), "'or' is not an effect"),
        ((":precondition (clear ?x)", ":precondition clear"), "expected a formula, got 'clear'"),
        (
            (":precondition (clear ?x)", ":precondition (not (clear ?x) (clear ?x))"),
            "'not' takes 1 argument",
        ),
        ((":parameters (?x - block)", ":parameters (?x - block ?x - block)"), "declared twice"),
        ((":parameters (?x - block)", ":parameters (x - block)"), "expected a variable"),
        ((":action a", ":action a :cost 3"), "unknown action keyword"),
        (("(:types block)", "(:types block) (:types block)"), "appears twice"),
        (("(:types block)", "(:typs block)"), "unknown domain section"),
    ],
)
def test_malformed_domains_are_rejected_with_a_location(
    change: tuple[str, str], message: str
) -> None:
    error = _error(BASE.replace(*change))
    assert message in str(error)
    assert error.location is not None and error.location.file == "d.pddl"


def test_numeric_functions_and_derived_effects_are_rejected() -> None:
    numeric = BASE.replace("(:action", "(:functions (cost ?x - block) - number)\n  (:action")
    assert "numeric functions are not supported" in str(_error(numeric))
    derived = BASE.replace(
        "(:action a",
        "(:derived (clear ?x - block) (not (exists (?y - block) (on ?y ?x))))\n  (:action a",
    )
    assert "derived predicate 'clear' cannot be changed by an effect" in str(_error(derived))


def test_type_mismatch_of_a_constant_argument() -> None:
    typed = BASE.replace("(:types block)", "(:types block table) (:constants t - table)").replace(
        ":precondition (clear ?x)", ":precondition (clear t)"
    )
    error = _error(typed)
    assert "type mismatch: t is table but predicate 'clear' expects block here" in str(error)


def test_problem_errors_name_their_file() -> None:
    wrong_domain = "(define (problem p) (:domain other) (:goal (and)))"
    assert "problem is for domain 'other'" in str(_error(BASE, problem=wrong_domain))
    arity = "(define (problem p) (:domain d) (:objects a - block) (:init (on a)) (:goal (clear a)))"
    assert str(_error(BASE, problem=arity)).startswith(
        f"p.pddl:{_at(arity, '(on a)')}: wrong number of arguments"
    )
    contradiction = (
        "(define (problem p) (:domain d) (:objects a - block) "
        "(:init (clear a) (not (clear a))) (:goal (clear a)))"
    )
    assert "contradiction" in str(_error(BASE, problem=contradiction))
    metric = "(define (problem p) (:domain d) (:goal (and)) (:metric minimize (total-time)))"
    assert "unsupported problem section ':metric'" in str(_error(BASE, problem=metric))
    no_goal = "(define (problem p) (:domain d) (:objects a - block))"
    assert "has no goal" in str(_error(BASE, problem=no_goal))


def test_a_problem_file_given_as_domain_is_recognized() -> None:
    error = _error("(define (problem p) (:domain d) (:goal (and)))", "swapped.pddl")
    assert "this looks like a problem file" in str(error)
    assert str(error).startswith("swapped.pddl:1:9:")


# Regressions found by fuzzing (test/fuzz/test_fuzz_pddl.py).
@pytest.mark.parametrize(
    "formula",
    ["(and " * 3000 + "(p)" + ")" * 3000, "(not " * 3000 + "(p)" + ")" * 3000],
)
def test_nesting_deeper_than_the_limit_is_a_located_error(formula: str) -> None:
    """These raised a raw RecursionError in the formula parser."""
    from tmkit.task.sexpr import MAX_DEPTH

    text = "(define (domain d) (:predicates (p))\n (:action a :parameters ()"
    text += f" :precondition {formula}))"
    error = _error(text)
    assert f"nested more than {MAX_DEPTH} levels" in error.message
    assert error.location is not None and error.location.line == 2


def test_files_that_are_not_utf8_or_hold_nothing_are_located(tmp_path: Path) -> None:
    """These errors named the file only ("cannot read: 'utf-8' codec...", "empty file")."""
    path = tmp_path / "d.pddl"
    path.write_bytes(b"(define (domain d)\n  (:predicates (caf\xe9)))\n")
    with pytest.raises(PddlError, match="byte 0xe9 is not UTF-8") as info:
        parse_domain_file(path)
    assert info.value.location is not None
    assert (info.value.location.line, info.value.location.column) == (2, 20)
    path.write_text("; only a comment\n")
    with pytest.raises(PddlError, match="holds no PDDL") as info:
        parse_domain_file(path)
    assert info.value.location is not None and info.value.location.file == str(path)
