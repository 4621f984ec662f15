"""PDDL without object fluents or ``either`` types, for Fast Downward.

:class:`FluentCompiler` rewrites formulas, effects and actions of a domain:

* an object fluent ``(f a)`` becomes a predicate ``(f a v)`` with the value last; an
  undefined fluent has the value ``tmkit-undefined``, so every fluent always has exactly
  one value atom;
* ``(= (f a) b)`` becomes ``(f a b)``, a function term elsewhere an existential
  variable bound by its value atom;
* ``(assign (f a) v)`` deletes the old value atom and adds the new one; the old value is
  read from the precondition (``(= (f a) ?l)``) or known to be undefined (from the
  task's invariants: :func:`undefined_before_assignments`); otherwise a conditional
  effect deletes whichever value atom holds;
* an ``either`` type becomes ``object`` with a guard on static type predicates
  ``tmkit-is-TYPE``.
"""

from __future__ import annotations

from collections.abc import Sequence

from tmkit.task.errors import PlannerError
from tmkit.task.ground_model import GTRUE, GroundTask
from tmkit.task.ground_model import UNDEFINED as GROUND_UNDEFINED
from tmkit.task.invariants import Invariants, fact_literals
from tmkit.task.model import (
    ROOT_TYPE,
    Action,
    Add,
    And,
    Assign,
    Atom,
    Delete,
    Effect,
    Eq,
    Exists,
    Forall,
    ForallEffect,
    Formula,
    FTerm,
    Imply,
    Not,
    Obj,
    Or,
    Param,
    Problem,
    Term,
    Var,
    When,
)

UNDEFINED = "tmkit-undefined"


class FluentCompiler:
    def __init__(self, problem: Problem, undefined_before: frozenset[tuple[str, str]]) -> None:
        self.problem = problem
        self.undefined_before = undefined_before
        self.domain = problem.domain
        self.functions = problem.domain.functions
        self.fresh_count = 0
        self.type_guards: set[str] = set()
        for name, types in problem.objects.items():
            if len(types) > 1:
                raise PlannerError(
                    f"fast-downward: object '{name}' has several types "
                    "(either); that cannot be expressed for Fast Downward"
                )

    def fresh(self, stem: str) -> str:
        self.fresh_count += 1
        return f"?tmkit-{stem}{self.fresh_count}"

    # --- types ----------------------------------------------------------------------------
    def params(self, params: Sequence[Param]) -> tuple[tuple[Param, ...], list[Formula]]:
        """Parameters with ``either`` replaced by ``object``, and the guards that restore it."""
        out: list[Param] = []
        guards: list[Formula] = []
        for p in params:
            if len(p.types) > 1:
                out.append(Param(p.name, (ROOT_TYPE,)))
                guards.append(Or(tuple(self.is_type(t, Var(p.name)) for t in p.types)))
            else:
                out.append(p)
        return tuple(out), guards

    def is_type(self, type_name: str, term: Term) -> Formula:
        self.type_guards.add(type_name)
        return Atom(f"tmkit-is-{type_name}", (term,))

    # --- formulas -------------------------------------------------------------------------
    def term(self, term: Term, conditions: list[Formula], variables: list[Param]) -> Term:
        """A plain term for ``term``: function terms get an existential variable bound by
        an atom added to ``conditions``."""
        if not isinstance(term, FTerm):
            return term
        args = tuple(self.term(a, conditions, variables) for a in term.args)
        name = self.fresh("v")
        variables.append(Param(name, (ROOT_TYPE,)))
        conditions.append(Atom(term.function, (*args, Var(name))))
        return Var(name)

    def formula(self, formula: Formula) -> Formula:
        if isinstance(formula, Atom):
            conditions: list[Formula] = []
            variables: list[Param] = []
            args = tuple(self.term(a, conditions, variables) for a in formula.args)
            return _exists(variables, And((*conditions, Atom(formula.predicate, args))))
        if isinstance(formula, Eq):
            return self.equal(formula)
        if isinstance(formula, Not):
            return Not(self.formula(formula.arg))
        if isinstance(formula, And):
            return And(tuple(self.formula(a) for a in formula.args))
        if isinstance(formula, Or):
            return Or(tuple(self.formula(a) for a in formula.args))
        if isinstance(formula, Imply):
            return Imply(self.formula(formula.condition), self.formula(formula.consequence))
        if isinstance(formula, Exists):
            params, guards = self.params(formula.params)
            return Exists(params, And((*guards, self.formula(formula.body))))
        if isinstance(formula, Forall):
            params, guards = self.params(formula.params)
            body = self.formula(formula.body)
            return Forall(params, Imply(And(tuple(guards)), body) if guards else body)
        return formula

    def equal(self, formula: Eq) -> Formula:
        left, right = formula.left, formula.right
        if isinstance(right, FTerm) and not isinstance(left, FTerm):
            left, right = right, left
        if not isinstance(left, FTerm):
            return formula
        conditions: list[Formula] = []
        variables: list[Param] = []
        args = tuple(self.term(a, conditions, variables) for a in left.args)
        if isinstance(right, FTerm):
            value = self.term(right, conditions, variables)
            conditions.append(Atom(left.function, (*args, value)))
            conditions.append(Not(Eq(value, Obj(UNDEFINED))))
        else:
            conditions.append(Atom(left.function, (*args, right)))
        return _exists(variables, And(tuple(conditions)))

    # --- actions ----------------------------------------------------------------------------
    def action(self, action: Action) -> tuple[tuple[Param, ...], list[Formula], list[Effect]]:
        params, guards = self.params(action.params)
        pre = [*guards, self.formula(action.precondition)]
        known = _known_values(action.precondition)
        extra_params: list[Param] = []
        effects: list[Effect] = []
        for effect in action.effects:
            if isinstance(effect, Assign) and all(
                isinstance(a, (Var, Obj)) for a in effect.target.args
            ):
                key = (effect.target.function, effect.target.args)
                old = known.get(key)
                if old is None and (action.name, effect.target.function) in self.undefined_before:
                    old = Obj(UNDEFINED)
                if old is None:  # unknown old value: delete whichever value atom holds
                    variable = self.fresh("old")
                    atom = Atom(effect.target.function, (*effect.target.args, Var(variable)))
                    effects.append(
                        ForallEffect(
                            (Param(variable, (ROOT_TYPE,)),), (When(atom, (Delete(atom),)),)
                        )
                    )
                else:
                    effects.append(Delete(Atom(effect.target.function, (*effect.target.args, old))))
                value: Term
                if effect.value is None:
                    value = Obj(UNDEFINED)
                elif isinstance(effect.value, FTerm):
                    conditions: list[Formula] = []
                    variables: list[Param] = []
                    value = self.term(effect.value, conditions, variables)
                    extra_params.extend(Param(v.name, v.types) for v in variables)
                    pre.extend(conditions)
                else:
                    value = effect.value
                effects.append(Add(Atom(effect.target.function, (*effect.target.args, value))))
            else:
                effects.extend(self.effect(effect))
        return params + tuple(extra_params), pre, effects

    def effect(self, effect: Effect) -> list[Effect]:
        """A general effect (conditional, quantified); assignments use conditional effects."""
        if isinstance(effect, (Add, Delete)):
            return [effect]
        if isinstance(effect, When):
            inner = [e for sub in effect.effects for e in self.effect(sub)]
            return [When(self.formula(effect.condition), tuple(inner))]
        if isinstance(effect, ForallEffect):
            params, guards = self.params(effect.params)
            body: tuple[Effect, ...] = tuple(e for sub in effect.effects for e in self.effect(sub))
            if guards:
                body = (When(And(tuple(guards)), body),)
            return [ForallEffect(params, body)]
        if isinstance(effect, Assign):
            conditions: list[Formula] = []
            variables: list[Param] = []
            args = tuple(self.term(a, conditions, variables) for a in effect.target.args)
            old = self.fresh("old")
            delete = ForallEffect(
                (Param(old, (ROOT_TYPE,)),),
                (
                    When(
                        And((*conditions, Atom(effect.target.function, (*args, Var(old))))),
                        (Delete(Atom(effect.target.function, (*args, Var(old)))),),
                    ),
                ),
            )
            if effect.value is None:
                add: Effect = When(
                    And(tuple(conditions)),
                    (Add(Atom(effect.target.function, (*args, Obj(UNDEFINED)))),),
                )
            else:
                value_conditions = list(conditions)
                value_variables: list[Param] = []
                value = self.term(effect.value, value_conditions, value_variables)
                add = (
                    ForallEffect(
                        tuple(value_variables),
                        (
                            When(
                                And(tuple(value_conditions)),
                                (Add(Atom(effect.target.function, (*args, value))),),
                            ),
                        ),
                    )
                    if value_variables
                    else When(
                        And(tuple(value_conditions)),
                        (Add(Atom(effect.target.function, (*args, value))),),
                    )
                )
            parts: list[Effect] = [delete, add]
            return [ForallEffect(tuple(variables), tuple(parts))] if variables else parts
        raise TypeError(f"not an effect: {effect!r}")


def _exists(variables: list[Param], body: Formula) -> Formula:
    if isinstance(body, And) and len(body.args) == 1:
        body = body.args[0]
    return Exists(tuple(variables), body) if variables else body


def _known_values(precondition: Formula) -> dict[tuple[str, tuple[Term, ...]], Term]:
    """``(= (f args) X)`` conjuncts of a precondition: the value an action reads."""
    parts = precondition.args if isinstance(precondition, And) else (precondition,)
    known: dict[tuple[str, tuple[Term, ...]], Term] = {}
    for part in parts:
        if isinstance(part, Eq):
            left, right = part.left, part.right
            if isinstance(right, FTerm):
                left, right = right, left
            if (
                isinstance(left, FTerm)
                and isinstance(right, (Var, Obj))
                and all(isinstance(a, (Var, Obj)) for a in left.args)
            ):
                known[(left.function, left.args)] = right
    return known


def undefined_before_assignments(
    task: GroundTask, invariants: Invariants
) -> frozenset[tuple[str, str]]:
    """``(action, function)`` pairs where every ground instance of the action assigns the
    function's fluent while it is certainly undefined (by the precondition and the binary
    invariants: a held block has no position). Their compilation needs no conditional
    effect to delete the old value."""
    facts = {fact: k for k, fact in enumerate(invariants.facts)}
    implied: dict[int, set[int]] = {}
    for l1, l2 in invariants.clauses:  # (l1 ∨ l2): ¬l1 gives l2 and ¬l2 gives l1
        implied.setdefault(l1 ^ 1, set()).add(l2)
        implied.setdefault(l2 ^ 1, set()).add(l1)
    verdict: dict[tuple[str, str], bool] = {}
    literal_facts = fact_literals(task)
    for action in task.actions:
        known = set(literal_facts.literals(action.precondition))
        for p in list(known):
            known |= implied.get(p, set())
        for effect in action.effects:
            for f, _ in effect.assigns:
                key = (action.name, task.fluents[f][0])
                fact = facts.get(("f", f, GROUND_UNDEFINED))
                certain = fact is not None and 2 * fact in known and effect.condition == GTRUE
                verdict[key] = verdict.get(key, True) and certain
    return frozenset(k for k, v in verdict.items() if v)
