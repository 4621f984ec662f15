"""PDDL text from the model: formulas, effects, domains and problems.

The inverse of the parsers: ``parse_domain(domain_text(d))`` gives back ``d`` (up to
spelling), which the tests check. The Fast Downward planner writes its compiled tasks
with it, and messages show formulas with :func:`format_formula`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

from tmkit.task.model import (
    ROOT_TYPE,
    Add,
    And,
    Assign,
    Atom,
    Delete,
    Domain,
    Effect,
    Eq,
    Exists,
    Forall,
    ForallEffect,
    Formula,
    Imply,
    Not,
    Obj,
    Or,
    Param,
    Problem,
    Term,
    Truth,
    TypeSpec,
    Var,
    When,
)

Spell = Callable[[str], str]


def _same(name: str) -> str:
    return name


def format_type(types: TypeSpec, spell: Spell = _same) -> str:
    if len(types) == 1:
        return spell(types[0])
    return "(either " + " ".join(spell(t) for t in types) + ")"


def format_params(params: Iterable[Param], spell: Spell = _same) -> str:
    return " ".join(f"{p.name} - {format_type(p.types, spell)}" for p in params)


def format_term(term: Term, spell: Spell = _same) -> str:
    if isinstance(term, Var):
        return term.name
    if isinstance(term, Obj):
        return spell(term.name)
    return "(" + " ".join([spell(term.function), *(format_term(a, spell) for a in term.args)]) + ")"


def format_formula(formula: Formula, spell: Spell = _same) -> str:
    if isinstance(formula, Atom):
        return (
            "("
            + " ".join([spell(formula.predicate), *(format_term(a, spell) for a in formula.args)])
            + ")"
        )
    if isinstance(formula, Eq):
        return f"(= {format_term(formula.left, spell)} {format_term(formula.right, spell)})"
    if isinstance(formula, Not):
        return f"(not {format_formula(formula.arg, spell)})"
    if isinstance(formula, And):
        return "(and " + " ".join(format_formula(a, spell) for a in formula.args) + ")"
    if isinstance(formula, Or):
        return "(or " + " ".join(format_formula(a, spell) for a in formula.args) + ")"
    if isinstance(formula, Imply):
        condition = format_formula(formula.condition, spell)
        return f"(imply {condition} {format_formula(formula.consequence, spell)})"
    if isinstance(formula, (Exists, Forall)):
        word = "exists" if isinstance(formula, Exists) else "forall"
        params = format_params(formula.params, spell)
        return f"({word} ({params}) {format_formula(formula.body, spell)})"
    if isinstance(formula, Truth):
        return "(and)" if formula.value else "(or)"
    raise TypeError(f"not a formula: {formula!r}")


def format_effect(effect: Effect, spell: Spell = _same) -> str:
    if isinstance(effect, Add):
        return format_formula(effect.atom, spell)
    if isinstance(effect, Delete):
        return f"(not {format_formula(effect.atom, spell)})"
    if isinstance(effect, Assign):
        value = "undefined" if effect.value is None else format_term(effect.value, spell)
        return f"(assign {format_term(effect.target, spell)} {value})"
    if isinstance(effect, When):
        condition = format_formula(effect.condition, spell)
        return f"(when {condition} {format_effects(effect.effects, spell)})"
    if isinstance(effect, ForallEffect):
        params = format_params(effect.params, spell)
        return f"(forall ({params}) {format_effects(effect.effects, spell)})"
    raise TypeError(f"not an effect: {effect!r}")


def format_effects(effects: Iterable[Effect], spell: Spell = _same) -> str:
    parts = [format_effect(e, spell) for e in effects]
    return parts[0] if len(parts) == 1 else "(and " + " ".join(parts) + ")"


def _typed_names(names_types: Iterable[tuple[str, TypeSpec]], spell: Spell) -> str:
    return " ".join(f"{spell(n)} - {format_type(t, spell)}" for n, t in names_types)


def domain_text(domain: Domain, spell: Spell = _same) -> str:
    """The domain as a PDDL file."""
    lines = [f"(define (domain {spell(domain.name)})"]
    if domain.requirements:
        lines.append("  (:requirements " + " ".join(domain.requirements) + ")")
    children = [(t, p) for t, p in domain.types.parents.items() if t != ROOT_TYPE]
    if children:
        lines.append("  (:types " + " ".join(f"{spell(t)} - {spell(p)}" for t, p in children) + ")")
    if domain.constants:
        lines.append("  (:constants " + _typed_names(domain.constants.items(), spell) + ")")
    if domain.predicates:
        lines.append("  (:predicates")
        for predicate in domain.predicates.values():
            params = format_params(predicate.params, spell)
            lines.append(f"    ({spell(predicate.name)}{' ' + params if params else ''})")
        lines.append("  )")
    if domain.functions:
        lines.append("  (:functions")
        for function in domain.functions.values():
            params = format_params(function.params, spell)
            lines.append(
                f"    ({spell(function.name)}{' ' + params if params else ''})"
                f" - {format_type(function.value_types, spell)}"
            )
        lines.append("  )")
    for rule in domain.derived:
        params = format_params(rule.params, spell)
        lines.append(f"  (:derived ({spell(rule.predicate)}{' ' + params if params else ''})")
        lines.append(f"    {format_formula(rule.body, spell)})")
    for action in domain.actions:
        lines.append(f"  (:action {spell(action.name)}")
        lines.append(f"    :parameters ({format_params(action.params, spell)})")
        lines.append(f"    :precondition {format_formula(action.precondition, spell)}")
        effects = format_effects(action.effects, spell) if action.effects else "(and)"
        lines.append(f"    :effect {effects})")
    lines.append(")")
    return "\n".join(lines) + "\n"


def problem_text(problem: Problem, spell: Spell = _same) -> str:
    """The problem as a PDDL file (objects exclude the domain's constants)."""
    domain = problem.domain
    lines = [f"(define (problem {spell(problem.name)})", f"  (:domain {spell(domain.name)})"]
    objects = [(o, t) for o, t in problem.objects.items() if o not in domain.constants]
    if objects:
        lines.append("  (:objects " + _typed_names(objects, spell) + ")")
    lines.append("  (:init")
    for atom in sorted(problem.init_atoms):
        lines.append("    (" + " ".join(spell(n) for n in atom) + ")")
    for key, value in problem.init_values.items():
        lines.append("    (= (" + " ".join(spell(n) for n in key) + f") {spell(value)})")
    lines.append("  )")
    lines.append(f"  (:goal {format_formula(problem.goal, spell)})")
    lines.append(")")
    return "\n".join(lines) + "\n"
