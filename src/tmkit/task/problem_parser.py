"""The PDDL problem parser, and the initial-state builder it shares with facts from code.

``(define (problem NAME) (:domain D) (:objects ...) (:init ...) (:goal ...))`` becomes a
:class:`~tmkit.task.model.Problem` of a parsed domain. Initial facts are ground atoms,
``(= (FUNCTION OBJ...) OBJ)`` for object fluents, and ``(not ATOM)`` which states that an
atom is false (the closed world makes it so anyway; a contradiction is an error).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from tmkit.errors import one_of
from tmkit.task.domain_parser import check_requirements, define_body, read_text
from tmkit.task.formula_parser import (
    Vocabulary,
    parse_atom,
    parse_formula,
    parse_term,
    parse_typed_list,
)
from tmkit.task.model import (
    TRUE,
    Domain,
    FluentKey,
    Formula,
    FTerm,
    GroundAtom,
    Obj,
    Problem,
    TypeSpec,
)
from tmkit.task.sexpr import Node, SList, Symbol, node_error, read_sexprs, render, text_of

PROBLEM_SECTIONS = (":domain", ":requirements", ":objects", ":init", ":goal")
UNSUPPORTED_SECTIONS = (":metric", ":constraints", ":length")


def parse_problem_file(path: str | Path, domain: Domain) -> Problem:
    return parse_problem(read_text(path), str(path), domain)


def vocabulary(domain: Domain, objects: Mapping[str, TypeSpec]) -> Vocabulary:
    return Vocabulary(
        domain.types,
        domain.predicates,
        domain.functions,
        objects,
        domain.derived_predicates(),
        "object",
    )


def add_objects(
    pairs: Iterable[tuple[Symbol, TypeSpec]],
    domain: Domain,
    objects: dict[str, TypeSpec],
    spelling: dict[str, str],
) -> None:
    """Declare objects (after the domain's constants, which are already in ``objects``)."""
    for symbol, spec in pairs:
        if symbol.key in objects:
            what = (
                "a constant of the domain" if symbol.key in domain.constants else "declared twice"
            )
            raise node_error(symbol, f"object '{symbol.text}' is {what}")
        objects[symbol.key] = spec
        spelling.setdefault(symbol.key, symbol.text)


@dataclass
class InitialState:
    """Accumulates initial facts, checking each against the vocabulary."""

    vocab: Vocabulary
    atoms: dict[GroundAtom, Node] = field(default_factory=dict)
    false_atoms: dict[GroundAtom, Node] = field(default_factory=dict)
    values: dict[FluentKey, str | None] = field(default_factory=dict)
    value_nodes: dict[FluentKey, Node] = field(default_factory=dict)

    def add(self, node: Node) -> None:
        if not isinstance(node, SList) or node.head_key() is None:
            raise node_error(
                node,
                "expected an initial fact",
                expected="(PREDICATE OBJ...), (not (PREDICATE OBJ...)) or "
                "(= (FUNCTION OBJ...) OBJ)",
            )
        head = node.head_key()
        if head == "not":
            if len(node.items) != 2 or not isinstance(node.items[1], SList):
                raise node_error(node, "expected (not (PREDICATE OBJ...))")
            atom = self._ground_atom(node.items[1])
            if atom in self.atoms:
                raise node_error(node, f"contradiction: {render(self.atoms[atom])} is also given")
            self.false_atoms[atom] = node
            return
        if head == "=":
            self._value(node)
            return
        if head in ("and", "or", "forall", "exists", "when", "imply"):
            raise node_error(
                node.items[0],
                f"'{head}' is not allowed in an initial state",
                expected="ground facts only",
            )
        atom = self._ground_atom(node)
        if atom in self.false_atoms:
            raise node_error(node, f"contradiction: {render(self.false_atoms[atom])} is also given")
        self.atoms.setdefault(atom, node)

    def _ground_atom(self, node: SList) -> GroundAtom:
        parsed = parse_atom(node, {}, self.vocab)
        if parsed.predicate in self.vocab.derived:
            raise node_error(
                node,
                f"derived predicate '{text_of(node.items[0])}' cannot be "
                "given in an initial state (it is computed from the rules)",
            )
        args: list[str] = []
        for item, arg in zip(node.items[1:], parsed.args, strict=True):
            if not isinstance(arg, Obj):
                raise node_error(
                    item, "an initial fact takes objects as arguments", expected="an object name"
                )
            args.append(arg.name)
        return (parsed.predicate, *args)

    def _value(self, node: SList) -> None:
        if len(node.items) != 3:
            raise node_error(node, "expected (= (FUNCTION OBJ...) VALUE)")
        target = parse_term(node.items[1], {}, self.vocab)
        if not isinstance(target, FTerm) or not all(isinstance(a, Obj) for a in target.args):
            raise node_error(
                node.items[1],
                "expected a function of objects",
                expected="(FUNCTION OBJ...)"
                + (f", {one_of(self.vocab.functions)}" if self.vocab.functions else ""),
            )
        key: FluentKey = (target.function, *(a.name for a in target.args if isinstance(a, Obj)))
        value_node = node.items[2]
        value: str | None
        if isinstance(value_node, Symbol) and value_node.key == "undefined":
            value = None
        else:
            term = parse_term(value_node, {}, self.vocab)
            if not isinstance(term, Obj):
                raise node_error(
                    value_node,
                    "an initial value must be an object",
                    expected="an object name or undefined",
                )
            wanted = self.vocab.functions[target.function].value_types
            if not self.vocab.types.matches(self.vocab.objects[term.name], wanted):
                raise node_error(
                    value_node,
                    f"type mismatch: '{text_of(value_node)}' is not of type {' or '.join(wanted)}",
                    expected=one_of(
                        o
                        for o, t in self.vocab.objects.items()
                        if self.vocab.types.matches(t, wanted)
                    ),
                )
            value = term.name
        if key in self.values and self.values[key] != value:
            raise node_error(
                node,
                f"{render(node.items[1])} already has another value: "
                f"{render(self.value_nodes[key])}",
            )
        self.values[key] = value
        self.value_nodes[key] = node

    def init_values(self) -> dict[FluentKey, str]:
        return {key: value for key, value in self.values.items() if value is not None}


def parse_goal(node: Node, vocab: Vocabulary) -> Formula:
    return parse_formula(node, {}, vocab)


def parse_problem(text: str, file: str, domain: Domain) -> Problem:
    name, sections = define_body(read_sexprs(text, file), file, "problem", text)
    seen: dict[str, SList] = {}
    for section in sections:
        key = section.head_key() or ""
        if key in UNSUPPORTED_SECTIONS:
            raise node_error(
                section.items[0],
                f"unsupported problem section '{key}'",
                expected=one_of(PROBLEM_SECTIONS),
            )
        if key not in PROBLEM_SECTIONS:
            raise node_error(
                section.items[0],
                f"unknown problem section '{text_of(section.items[0])}'",
                expected=one_of(PROBLEM_SECTIONS),
            )
        if key in seen:
            raise node_error(section.items[0], f"section '{key}' appears twice")
        seen[key] = section
    if ":domain" in seen:
        section = seen[":domain"]
        if len(section.items) != 2 or not isinstance(section.items[1], Symbol):
            raise node_error(section, "expected (:domain NAME)")
        if section.items[1].key != domain.name:
            raise node_error(
                section.items[1],
                f"problem is for domain '{section.items[1].text}', "
                f"not for the given domain '{domain.spell(domain.name)}'",
                expected=domain.spell(domain.name),
            )
    if ":requirements" in seen:
        check_requirements(seen[":requirements"])
    objects: dict[str, TypeSpec] = dict(domain.constants)
    spelling: dict[str, str] = {}
    if ":objects" in seen:
        pairs = parse_typed_list(
            seen[":objects"].items[1:], domain.types, variables=False, what="object"
        )
        add_objects(pairs, domain, objects, spelling)
    vocab = vocabulary(domain, objects)
    state = InitialState(vocab)
    if ":init" in seen:
        for item in seen[":init"].items[1:]:
            state.add(item)
    goal: Formula = TRUE
    if ":goal" in seen:
        section = seen[":goal"]
        if len(section.items) != 2:
            raise node_error(section, "expected (:goal FORMULA)", show=False)
        goal = parse_goal(section.items[1], vocab)
    else:
        raise node_error(
            name, f"problem '{name.text}' has no goal", expected="a (:goal FORMULA) section"
        )
    spelling.setdefault(name.key, name.text)
    return Problem(
        name=name.key,
        domain=domain,
        objects=objects,
        init_atoms=frozenset(state.atoms),
        init_values=state.init_values(),
        goal=goal,
        spelling=spelling,
    )
