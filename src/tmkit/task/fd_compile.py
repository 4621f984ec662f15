"""Compiling a problem and its constraints into PDDL that Fast Downward accepts.

Fast Downward reads STRIPS/ADL with derived predicates but neither object fluents nor
``either`` types, and it knows no constraints or horizons. This module rewrites the
model (then :mod:`tmkit.task.writer` prints it):

* **Object fluents** become value predicates and **either** types guards on type
  predicates (:mod:`tmkit.task.fd_fluents`).
* **Forbidden operators in partial states**: the action excludes the forbidden
  arguments (a static ``tmkit-forbidden-ACTION`` predicate), and a copy of it for each
  forbidden argument tuple (``ACTION-tmkit-forbidden-K``) requires the negation of every
  partial state forbidden there. This needs no axioms, so optimal configurations such as
  ``astar(lmcut())`` accept it; when the negations would split into more than
  ``MAX_SPLIT_COPIES`` copies, a derived predicate ``tmkit-forbid-ACTION`` says instead
  where the action is forbidden.
* **Forbidden plans** become a trajectory-avoidance automaton: 0-ary fluents
  ``tmkit-plan-J-I`` ("the actions so far are the first I of plan J"), advanced or
  cleared by conditional effects of every action; the goal requires that the automaton
  has not reached the end of the forbidden plan.
* **State formulas**: "always φ" is a derived ``tmkit-violated-N`` (¬φ) that every action
  and the goal exclude; "final" joins the goal; "sometime" sets ``tmkit-seen-N`` by a
  conditional effect where φ holds before an action, and the goal asks for it or φ.
* **A horizon** ``H`` (plans of at most ``H`` actions) is a counter: objects
  ``tmkit-c0 .. tmkit-cH`` of type ``tmkit-count``, static ``tmkit-next``, and two extra
  parameters on every action that advance ``tmkit-count-at`` (no conditional effects,
  so it works with every search configuration).

Extra parameters come last; :meth:`CompiledTask.operator` maps Fast Downward's plan
lines back to the original actions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from tmkit.task.constraints import (
    AtomLiteral,
    Constraint,
    ForbidOperator,
    ForbidPlan,
    Literal,
    Occurrence,
    StateFormula,
)
from tmkit.task.fd_fluents import UNDEFINED, FluentCompiler
from tmkit.task.model import (
    ROOT_TYPE,
    TRUE,
    Action,
    Add,
    And,
    Atom,
    Delete,
    DerivedRule,
    Domain,
    Effect,
    Eq,
    Formula,
    Not,
    Obj,
    Or,
    Param,
    Predicate,
    Problem,
    TypeHierarchy,
    Var,
    When,
)
from tmkit.task.writer import domain_text, problem_text

#: Largest disjunctive normal form (action copies) a forbidden instance may split into.
MAX_SPLIT_COPIES = 1024
FALSE_FORMULA = Or(())
COUNT_TYPE = "tmkit-count"
REQUIREMENTS = (
    ":typing",
    ":negative-preconditions",
    ":disjunctive-preconditions",
    ":equality",
    ":existential-preconditions",
    ":universal-preconditions",
    ":conditional-effects",
    ":derived-predicates",
)


@dataclass(frozen=True)
class CompiledTask:
    domain: str
    problem: str
    extra_parameters: dict[str, int] = field(default_factory=dict)
    original_names: dict[str, str] = field(default_factory=dict)

    def operator(self, name: str, args: Sequence[str]) -> tuple[str, ...]:
        """A compiled action of a plan as the original action: its name and arguments
        (copies renamed back, extra parameters dropped)."""
        extra = self.extra_parameters.get(name, 0)
        kept = tuple(args[: len(args) - extra] if extra else args)
        return (self.original_names.get(name, name), *kept)


def _literal_formula(literal: Literal) -> Formula:
    if isinstance(literal, AtomLiteral):
        atom = Atom(literal.atom[0], tuple(Obj(a) for a in literal.atom[1:]))
        return atom if literal.value else Not(atom)
    value = UNDEFINED if literal.value is None else literal.value
    atom = Atom(literal.fluent[0], (*(Obj(a) for a in literal.fluent[1:]), Obj(value)))
    return atom if literal.equal else Not(atom)


def compile_task(
    problem: Problem,
    constraints: Sequence[Constraint],
    bound: int | None = None,
    undefined_before: frozenset[tuple[str, str]] = frozenset(),
) -> CompiledTask:
    """Domain and problem text for Fast Downward honouring ``constraints`` (and plans of at
    most ``bound`` actions, if given). ``undefined_before`` comes from
    :func:`~tmkit.task.fd_fluents.undefined_before_assignments`."""
    c = FluentCompiler(problem, undefined_before)
    domain = problem.domain
    predicates: dict[str, Predicate] = {}
    for predicate in domain.predicates.values():
        params, _ = c.params(predicate.params)
        predicates[predicate.name] = Predicate(predicate.name, params)
    for function in domain.functions.values():
        params, _ = c.params(function.params)
        predicates[function.name] = Predicate(
            function.name, (*params, Param("?value", (ROOT_TYPE,)))
        )
    derived: list[DerivedRule] = []
    for rule in domain.derived:
        params, guards = c.params(rule.params)
        derived.append(DerivedRule(rule.predicate, params, And((*guards, c.formula(rule.body)))))

    goal_parts: list[Formula] = [c.formula(problem.goal)]
    every_pre: list[Formula] = []
    every_effect: list[Effect] = []
    init_extra: list[tuple[str, ...]] = []
    forbids: dict[str, list[tuple[tuple[str, ...], tuple[Formula, ...]]]] = {}
    plan_automata: list[tuple[int, tuple[tuple[str, ...], ...]]] = []
    for index, constraint in enumerate(constraints):
        if isinstance(constraint, ForbidOperator):
            action = domain.action(constraint.operator.key[0])
            if action is None:
                continue
            state = tuple(_literal_formula(lit) for lit in constraint.state)
            forbids.setdefault(action.name, []).append((constraint.operator.key[1:], state))
        elif isinstance(constraint, ForbidPlan):
            plan_automata.append((index, tuple(op.key for op in constraint.operators)))
        elif isinstance(constraint, StateFormula):
            phi = c.formula(constraint.formula)
            if constraint.when in (Occurrence.ALWAYS, Occurrence.NEVER):
                name = f"tmkit-violated-{index}"
                body = Not(phi) if constraint.when is Occurrence.ALWAYS else phi
                predicates[name] = Predicate(name, ())
                derived.append(DerivedRule(name, (), body))
                every_pre.append(Not(Atom(name, ())))
                goal_parts.append(Not(Atom(name, ())))
            elif constraint.when is Occurrence.FINAL:
                goal_parts.append(phi)
            else:
                name = f"tmkit-seen-{index}"
                predicates[name] = Predicate(name, ())
                every_effect.append(When(phi, (Add(Atom(name, ())),)))
                goal_parts.append(Or((Atom(name, ()), phi)))

    # Forbidden operators: split off each forbidden instance as a copy of its action that
    # requires the negation of every partial state forbidden for it (no axioms, so every
    # search configuration can use it), unless that blows up in disjunctive normal form;
    # then a derived predicate per action says where it is forbidden.
    split: dict[str, dict[tuple[str, ...], list[tuple[Formula, ...]]]] = {}
    axiomatic: dict[str, list[Formula]] = {}
    for action_name, cases in forbids.items():
        by_args: dict[tuple[str, ...], list[tuple[Formula, ...]]] = {}
        for args, state in cases:
            by_args.setdefault(args, []).append(state)
        size = max((_allowed(states)[1] for states in by_args.values()), default=1)
        if size <= MAX_SPLIT_COPIES:
            split[action_name] = by_args
            name = f"tmkit-forbidden-{action_name}"
            action = domain.action(action_name)
            if action is not None:
                params, _ = c.params(action.params)
                predicates[name] = Predicate(name, params)
                init_extra.extend((name, *args) for args in by_args)
        else:
            axiomatic[action_name] = [
                And((*_match(domain.action(action_name), args), *state)) for args, state in cases
            ]
    for action_name, disjuncts in axiomatic.items():
        action = domain.action(action_name)
        if action is None:
            continue
        params, _ = c.params(action.params)
        name = f"tmkit-forbid-{action_name}"
        predicates[name] = Predicate(name, params)
        derived.append(DerivedRule(name, params, Or(tuple(disjuncts))))

    for j, keys in plan_automata:
        for i in range(len(keys) + 1):
            predicates[f"tmkit-plan-{j}-{i}"] = Predicate(f"tmkit-plan-{j}-{i}", ())
        init_extra.append((f"tmkit-plan-{j}-0",))
        goal_parts.append(Not(Atom(f"tmkit-plan-{j}-{len(keys)}", ())))

    objects = dict(problem.objects)
    objects[UNDEFINED] = (ROOT_TYPE,)
    types = dict(domain.types.parents)
    if bound is not None:
        types[COUNT_TYPE] = ROOT_TYPE
        predicates["tmkit-count-at"] = Predicate("tmkit-count-at", (Param("?c", (COUNT_TYPE,)),))
        predicates["tmkit-next"] = Predicate(
            "tmkit-next", (Param("?c", (COUNT_TYPE,)), Param("?d", (COUNT_TYPE,)))
        )
        for i in range(bound + 1):
            objects[f"tmkit-c{i}"] = (COUNT_TYPE,)
        init_extra.append(("tmkit-count-at", "tmkit-c0"))
        init_extra.extend(("tmkit-next", f"tmkit-c{i}", f"tmkit-c{i + 1}") for i in range(bound))

    actions: list[Action] = []
    extra_parameters: dict[str, int] = {}
    original_names: dict[str, str] = {}
    for action in domain.actions:
        params, pre, effects = c.action(action)
        pre.extend(every_pre)
        effects.extend(every_effect)
        own = tuple(Var(p.name) for p in action.params)
        if action.name in axiomatic:
            pre.append(Not(Atom(f"tmkit-forbid-{action.name}", own)))
        for j, keys in plan_automata:
            effects.extend(_automaton_effects(j, keys, action))
        if bound is not None:
            params = (
                *params,
                Param("?tmkit-count", (COUNT_TYPE,)),
                Param("?tmkit-count-next", (COUNT_TYPE,)),
            )
            pre += [
                Atom("tmkit-count-at", (Var("?tmkit-count"),)),
                Atom("tmkit-next", (Var("?tmkit-count"), Var("?tmkit-count-next"))),
            ]
            effects += [
                Delete(Atom("tmkit-count-at", (Var("?tmkit-count"),))),
                Add(Atom("tmkit-count-at", (Var("?tmkit-count-next"),))),
            ]
        variants: list[tuple[str, list[Formula]]] = [(action.name, list(pre))]
        if action.name in split:
            variants[0][1].append(Not(Atom(f"tmkit-forbidden-{action.name}", own)))
            for k, (args, states) in enumerate(split[action.name].items()):
                allowed = [*pre, *_match(action, args)]
                allowed.append(_allowed(states)[0])
                variants.append((f"{action.name}-tmkit-forbidden-{k}", allowed))
        for name, conditions in variants:
            extra_parameters[name] = len(params) - len(action.params)
            original_names[name] = action.name
            actions.append(
                Action(name, params, And(tuple(conditions)) if conditions else TRUE, tuple(effects))
            )

    for type_name in sorted(c.type_guards):
        predicates[f"tmkit-is-{type_name}"] = Predicate(
            f"tmkit-is-{type_name}", (Param("?x", (ROOT_TYPE,)),)
        )
        init_extra.extend((f"tmkit-is-{type_name}", o) for o in problem.objects_of((type_name,)))

    init = set(problem.init_atoms) | set(init_extra)
    for function in domain.functions.values():
        for key in _fluent_keys(problem, function.name):
            value = problem.init_values.get(key, UNDEFINED)
            init.add((*key, value))
    # Every object becomes a constant: the compiled domain names objects (in forbidden
    # operators and states), which PDDL allows only for constants.
    constants = dict(objects)
    new_domain = Domain(
        name=domain.name,
        requirements=REQUIREMENTS,
        types=TypeHierarchy(types),
        constants=constants,
        predicates=predicates,
        functions={},
        actions=tuple(actions),
        derived=tuple(derived),
    )
    new_problem = Problem(
        name=problem.name,
        domain=new_domain,
        objects=objects,
        init_atoms=frozenset(init),
        init_values={},
        goal=And(tuple(goal_parts)),
    )
    return CompiledTask(
        domain_text(new_domain), problem_text(new_problem), extra_parameters, original_names
    )


def _match(action: Action | None, args: Sequence[str]) -> list[Formula]:
    if action is None:
        return []
    return [Eq(Var(p.name), Obj(a)) for p, a in zip(action.params, args, strict=True)]


def _allowed(states: Sequence[tuple[Formula, ...]]) -> tuple[Formula, int]:
    """Where an operator forbidden in ``states`` may still be taken, factored as
    ``¬common ∨ ⋀ ¬rest`` (states of one operator share most literals), and the number
    of action copies its disjunctive normal form makes."""
    if any(not state for state in states):
        return FALSE_FORMULA, 1  # forbidden in every state
    common = [lit for lit in states[0] if all(lit in state for state in states[1:])]
    rests = [tuple(lit for lit in state if lit not in common) for state in states]
    if any(not rest for rest in rests):  # some state is just the common part
        return Not(And(tuple(common))), len(common)
    product = 1
    for rest in rests:
        product *= len(rest)
    conjunction = And(tuple(Not(And(rest)) for rest in rests))
    if not common:
        return conjunction, product
    return Or((Not(And(tuple(common))), conjunction)), len(common) + product


def _fluent_keys(problem: Problem, function: str) -> list[tuple[str, ...]]:
    from itertools import product

    params = problem.domain.functions[function].params
    return [(function, *combo) for combo in product(*(problem.objects_of(p.types) for p in params))]


def _automaton_effects(j: int, keys: tuple[tuple[str, ...], ...], action: Action) -> list[Effect]:
    effects: list[Effect] = []
    for i in range(len(keys) + 1):
        at = Atom(f"tmkit-plan-{j}-{i}", ())
        if i < len(keys) and keys[i][0] == action.name:
            match: Formula = And(
                tuple(
                    Eq(Var(p.name), Obj(a)) for p, a in zip(action.params, keys[i][1:], strict=True)
                )
            )
            effects.append(
                When(And((at, match)), (Delete(at), Add(Atom(f"tmkit-plan-{j}-{i + 1}", ()))))
            )
            effects.append(When(And((at, Not(match))), (Delete(at),)))
        else:
            effects.append(When(at, (Delete(at),)))
    return effects


__all__ = ["UNDEFINED", "CompiledTask", "compile_task"]
