"""Problems from code: objects, initial facts and goals as nested prefix lists.

The domain semantics compute the task problem from scenes and hand it over as lists::

    objects = [["BLOCK", "block_a", "block_b"], ["LOCATION", "front_table__0__1"]]
    init = [["CLEAR", "block_a"], ["NOT", ["HANDEMPTY"]],
            ["=", ["POSITION", "block_a"], "front_table__0__1"]]
    goal = ["AND", ["ON", "block_a", "block_b"]]

:func:`problem_from_facts` checks them exactly as the PDDL problem parser checks a file
and builds the same :class:`~tmkit.task.model.Problem`; an error names the offending
expression and where it is (``init[2]: ['=', ['POSITION', 'block_a']]: ...``).
:func:`goal_from_text` reads goal facts written in PDDL syntax (``"(on a b)"``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from tmkit.task.errors import FactError
from tmkit.task.formula_parser import Vocabulary, parse_type
from tmkit.task.model import And, Domain, Formula, Problem, TypeSpec
from tmkit.task.problem_parser import InitialState, parse_goal, vocabulary
from tmkit.task.sexpr import PrefixExpr, SList, Symbol, from_prefix_list, node_error, read_sexprs


def problem_from_facts(
    domain: Domain,
    objects: Sequence[Sequence[str]],
    init: Sequence[PrefixExpr],
    goal: PrefixExpr | Sequence[PrefixExpr],
    name: str = "from-code",
) -> Problem:
    """The problem of ``domain`` with these objects, initial facts and goal.

    ``objects`` lists ``[TYPE, NAME...]`` groups; a domain constant may be listed again with
    its own type. ``goal`` is one expression (``["AND", ...]``) or a list of expressions
    (their conjunction).
    """
    declared: dict[str, TypeSpec] = dict(domain.constants)
    spelling: dict[str, str] = {}
    if isinstance(objects, str) or not isinstance(objects, Sequence):
        raise FactError(f"objects: {objects!r} is not a list", expected="[[TYPE, NAME...], ...]")
    for index, group in enumerate(objects):
        node = from_prefix_list(group, "objects", f"objects[{index}]")
        if not isinstance(node, SList) or not node.items:
            raise node_error(node, "expected a group [TYPE, NAME...]")
        spec = parse_type(node.items[0], domain.types)
        for item in node.items[1:]:
            if not isinstance(item, Symbol) or item.text.startswith("?"):
                raise node_error(item, "expected an object name")
            if item.key in declared:
                if item.key in domain.constants and domain.types.matches(
                    domain.constants[item.key], spec
                ):
                    continue  # a constant listed again with its own type
                raise node_error(item, f"object '{item.text}' is declared twice")
            declared[item.key] = spec
            spelling.setdefault(item.key, item.text)
    vocab = vocabulary(domain, declared)
    if isinstance(init, str) or not isinstance(init, Sequence):
        raise FactError(
            f"init: {init!r} is not a list of facts", expected="[[PREDICATE, OBJ...], ...]"
        )
    state = InitialState(vocab)
    for index, fact in enumerate(init):
        state.add(from_prefix_list(fact, "init", f"init[{index}]"))
    goal_formula = _goal(goal, vocab)
    return Problem(
        name=name.lower(),
        domain=domain,
        objects=declared,
        init_atoms=frozenset(state.atoms),
        init_values=state.init_values(),
        goal=goal_formula,
        spelling=spelling,
    )


def _goal(goal: PrefixExpr | Sequence[PrefixExpr], vocab: Vocabulary) -> Formula:
    if isinstance(goal, str):
        raise FactError(
            f"goal: {goal!r} is a name, not a formula",
            expected="a formula such as ['AND', ['ON', 'a', 'b']]",
        )
    if goal and isinstance(goal[0], str):
        return parse_goal(from_prefix_list(goal, "goal", "goal"), vocab)
    parts = tuple(
        parse_goal(from_prefix_list(item, "goal", f"goal[{index}]"), vocab)
        for index, item in enumerate(goal)
    )
    return parts[0] if len(parts) == 1 else And(parts)


def goal_from_text(
    problem: Problem, facts: Sequence[str], *, replace_goal: bool = False
) -> Problem:
    """``problem`` with goal facts in PDDL syntax (``"(on a b)"``) added to its goal.

    With ``replace_goal`` the facts become the whole goal. Each text must hold exactly one
    formula; an error names the text (``goal_facts[1]``) and the column.
    """
    vocab = vocabulary(problem.domain, problem.objects)
    parts: list[Formula] = []
    for index, text in enumerate(facts):
        origin = f"goal_facts[{index}]"
        nodes = read_sexprs(text, origin)
        if len(nodes) != 1:
            raise FactError(
                f"{origin}: {text!r}: expected exactly one formula, got {len(nodes)}",
                expected="one formula such as (on block_a block_b)",
            )
        parts.append(parse_goal(nodes[0], vocab))
    if not replace_goal:
        parts.insert(0, problem.goal)
    goal = parts[0] if len(parts) == 1 else And(tuple(parts))
    return replace(problem, goal=goal)


def object_names(problem: Problem, types: TypeSpec) -> tuple[str, ...]:
    """The declared spellings of the objects of ``types`` (for messages and the CLI)."""
    return tuple(problem.spell(o) for o in problem.objects_of(types))


__all__ = ["goal_from_text", "object_names", "problem_from_facts"]
