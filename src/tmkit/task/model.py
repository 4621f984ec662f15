"""The parsed task model: types, terms, formulas, effects, actions, domains and problems.

Values only (frozen dataclasses); the parsers (:mod:`tmkit.task.domain_parser`,
:mod:`tmkit.task.problem_parser`, :mod:`tmkit.task.facts`) build them, and every later
stage (normalization, grounding, the planners, the validator) reads them.

Names are stored in canonical (lower-case) form; ``spelling`` maps each canonical name to
the spelling it was first declared with, which is what output shows. Variables keep
their ``?``. A type is given as a tuple of type names: one name, or several for
``(either a b)``. Object-valued functions (``:object-fluents``) map objects to objects;
``None`` as a value means *undefined*.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

ROOT_TYPE = "object"

TypeSpec = tuple[str, ...]


@dataclass(frozen=True)
class TypeHierarchy:
    """Declared types and their parents; ``object`` is the root."""

    parents: Mapping[str, str] = field(default_factory=dict)

    def names(self) -> tuple[str, ...]:
        return (ROOT_TYPE, *(name for name in self.parents if name != ROOT_TYPE))

    def ancestors(self, name: str) -> tuple[str, ...]:
        """``name`` and every type above it, nearest first."""
        chain = [name]
        seen = {name}
        while chain[-1] in self.parents:
            parent = self.parents[chain[-1]]
            if parent in seen:  # cycles are rejected by the parser; stay total anyway
                break
            chain.append(parent)
            seen.add(parent)
        if chain[-1] != ROOT_TYPE:
            chain.append(ROOT_TYPE)
        return tuple(chain)

    def is_subtype(self, name: str, of: str) -> bool:
        return of in self.ancestors(name)

    def matches(self, declared: TypeSpec, wanted: TypeSpec) -> bool:
        """Whether an object declared with types ``declared`` belongs to ``wanted``."""
        return any(self.is_subtype(d, w) for d in declared for w in wanted)


@dataclass(frozen=True)
class Param:
    """A typed variable, e.g. ``?b - block`` (``name`` keeps the ``?``)."""

    name: str
    types: TypeSpec = (ROOT_TYPE,)


# --- terms -------------------------------------------------------------------------


@dataclass(frozen=True)
class Var:
    name: str


@dataclass(frozen=True)
class Obj:
    """An object or constant, by canonical name."""

    name: str


@dataclass(frozen=True)
class FTerm:
    """An object-valued function application, e.g. ``(position ?b)``."""

    function: str
    args: tuple[Term, ...]


Term = Var | Obj | FTerm

# --- formulas ----------------------------------------------------------------------


@dataclass(frozen=True)
class Atom:
    predicate: str
    args: tuple[Term, ...]


@dataclass(frozen=True)
class Eq:
    """``(= left right)``: object equality, or a function's value compared."""

    left: Term
    right: Term


@dataclass(frozen=True)
class Not:
    arg: Formula


@dataclass(frozen=True)
class And:
    args: tuple[Formula, ...]


@dataclass(frozen=True)
class Or:
    args: tuple[Formula, ...]


@dataclass(frozen=True)
class Imply:
    condition: Formula
    consequence: Formula


@dataclass(frozen=True)
class Exists:
    params: tuple[Param, ...]
    body: Formula


@dataclass(frozen=True)
class Forall:
    params: tuple[Param, ...]
    body: Formula


@dataclass(frozen=True)
class Truth:
    """A constant formula: ``(and)`` is true, ``(or)`` is false."""

    value: bool


Formula = Atom | Eq | Not | And | Or | Imply | Exists | Forall | Truth
TRUE = Truth(True)
FALSE = Truth(False)

# --- effects -----------------------------------------------------------------------


@dataclass(frozen=True)
class Add:
    atom: Atom


@dataclass(frozen=True)
class Delete:
    atom: Atom


@dataclass(frozen=True)
class Assign:
    """``(assign (f args) value)``; ``value`` ``None`` is ``undefined``."""

    target: FTerm
    value: Term | None


@dataclass(frozen=True)
class When:
    condition: Formula
    effects: tuple[Effect, ...]


@dataclass(frozen=True)
class ForallEffect:
    params: tuple[Param, ...]
    effects: tuple[Effect, ...]


Effect = Add | Delete | Assign | When | ForallEffect

# --- declarations ------------------------------------------------------------------


@dataclass(frozen=True)
class Predicate:
    name: str
    params: tuple[Param, ...]


@dataclass(frozen=True)
class Function:
    """An object-valued function: ``(position ?b - block) - location``."""

    name: str
    params: tuple[Param, ...]
    value_types: TypeSpec


@dataclass(frozen=True)
class Action:
    name: str
    params: tuple[Param, ...]
    precondition: Formula
    effects: tuple[Effect, ...]


@dataclass(frozen=True)
class DerivedRule:
    """``(:derived (p ?x ...) body)``: ``p`` holds exactly where some rule's body holds."""

    predicate: str
    params: tuple[Param, ...]
    body: Formula


@dataclass(frozen=True)
class Domain:
    name: str
    requirements: tuple[str, ...]
    types: TypeHierarchy
    constants: Mapping[str, TypeSpec]
    predicates: Mapping[str, Predicate]
    functions: Mapping[str, Function]
    actions: tuple[Action, ...]
    derived: tuple[DerivedRule, ...]
    spelling: Mapping[str, str] = field(default_factory=dict)

    def action(self, name: str) -> Action | None:
        for action in self.actions:
            if action.name == name:
                return action
        return None

    def derived_predicates(self) -> frozenset[str]:
        return frozenset(rule.predicate for rule in self.derived)

    def spell(self, name: str) -> str:
        return self.spelling.get(name, name)


GroundAtom = tuple[str, ...]
"""``(predicate, arg, ...)`` with canonical names."""

FluentKey = tuple[str, ...]
"""``(function, arg, ...)`` with canonical names: one ground object fluent."""


@dataclass(frozen=True)
class Problem:
    """A domain, its objects (constants included), the initial state and the goal.

    ``init_atoms`` are the true ground atoms (closed world); ``init_values`` the defined
    object fluents (absent keys are undefined).
    """

    name: str
    domain: Domain
    objects: Mapping[str, TypeSpec]
    init_atoms: frozenset[GroundAtom]
    init_values: Mapping[FluentKey, str]
    goal: Formula
    spelling: Mapping[str, str] = field(default_factory=dict)

    def spell(self, name: str) -> str:
        """The declared spelling of an object, or of a domain name."""
        if name in self.spelling:
            return self.spelling[name]
        return self.domain.spell(name)

    def objects_of(self, types: TypeSpec) -> tuple[str, ...]:
        """Objects of any of ``types``, in declaration order."""
        hierarchy = self.domain.types
        return tuple(
            o for o, declared in self.objects.items() if hierarchy.matches(declared, types)
        )
