"""Fuzzing the PDDL parsers (tmkit.task: domains, and problems against their domain):
every input parses or gives a PddlError naming file, line and column, within 1 s."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import strategies as st

from fuzz.harness import Target, Workspace, property_test
from fuzz.strategies import DEPTHS, Corpus, FuzzCase, mutated, nested
from tmkit.task.domain_parser import parse_domain_file
from tmkit.task.errors import TaskError
from tmkit.task.model import Domain
from tmkit.task.problem_parser import parse_problem_file

TOKENS = (
    *("(", ")", " ", "\n", ";", "?x", "?", "-", "object", "either", "and", "or", "not", "imply"),
    *("forall", "exists", "when", "=", "assign", "increase", ":action", ":parameters"),
    *(":precondition", ":effect", ":types", ":constants", ":predicates", ":functions"),
    *(":derived", ":requirements", ":strips", ":typing", ":adl", ":fluents", ":durative-action"),
    *(":objects", ":init", ":goal", ":domain", "define", "domain", "problem", "(:metric"),
)
DOMAIN_NAME = "fuzz-domain.pddl"
PROBLEM_NAME = "fuzz-problem.pddl"
_DOMAINS: dict[Path, Domain] = {}  # each real domain parsed once per process (test cache)


def _real(workspace: Workspace, problems: bool) -> Corpus:
    files = []
    for path in sorted((workspace.root / "config" / "domains").glob("*/*.pddl")):
        if (path.name == "domain.pddl") != problems and (path.parent / "domain.pddl").is_file():
            files.append((str(path.relative_to(workspace.root)), path.read_bytes()))
    return Corpus(tuple(files), TOKENS)


_FORMULAS = {
    "and": lambda d: nested("(and ", ")", "(p)", d),
    "not": lambda d: nested("(not ", ")", "(p)", d),
    "forall": lambda d: nested("(forall (?x) ", ")", "(p)", d),
    "when": lambda d: nested("(when (p) ", ")", "(p)", d),
    "lists": lambda d: nested("(", ")", "p", d),
    "empty lists": lambda d: "()" * d,
}


@st.composite
def deep(draw: st.DrawFn) -> FuzzCase:
    depth, kind = draw(DEPTHS), draw(st.sampled_from(sorted(_FORMULAS)))
    where = draw(st.sampled_from(["precondition", "effect", "goal", "top"]))
    formula = _FORMULAS[kind](depth)
    directory = "config/domains/blocksworld"
    if where in ("precondition", "effect"):
        text = (
            "(define (domain d) (:requirements :adl) (:predicates (p))\n"
            f"  (:action a :parameters () :{where} {formula}))\n"
        )
        return FuzzCase(((f"{directory}/{DOMAIN_NAME}", text.encode()),),
                        f"{directory}/{DOMAIN_NAME}", f"{kind} {depth} in a {where}")  # fmt: skip
    if where == "goal":
        text = f"(define (problem p) (:domain blocks) (:objects a b - block) (:goal {formula}))\n"
    else:
        text = formula
    return FuzzCase(((f"{directory}/{PROBLEM_NAME}", text.encode()),),
                    f"{directory}/{PROBLEM_NAME}", f"{kind} {depth} as a {where}")  # fmt: skip


def cases(workspace: Workspace) -> st.SearchStrategy[FuzzCase]:
    domains, problems = _real(workspace, False), _real(workspace, True)
    return st.one_of(
        mutated(domains, DOMAIN_NAME),
        mutated(domains, DOMAIN_NAME),
        mutated(problems, PROBLEM_NAME),
        mutated(problems, PROBLEM_NAME),
        deep(),
    )


def parse(path: Path) -> object:
    if path.name == DOMAIN_NAME:
        return parse_domain_file(path)
    domain_file = path.parent / "domain.pddl"
    if domain_file not in _DOMAINS:
        _DOMAINS[domain_file] = parse_domain_file(domain_file)
    return parse_problem_file(path, _DOMAINS[domain_file])


TARGET = Target("PDDL", TaskError, cases, parse)

test_pddl_seed_set = property_test(TARGET, 250, derandomize=True)
test_pddl_long_run = pytest.mark.slow(property_test(TARGET, 100_000, derandomize=False))
