"""Plans and planner results: ground operators, abstract states, plans and their status.

Values only. A :class:`Plan` carries, for each step, the ground operator (name and
arguments, spelled as declared) and the abstract state before it, so that the
task–motion loop can refine each operator in its state and forbid "this operator in
this state" when the refinement fails. States list the task's *changing* facts (the
ones the planner reasons about); facts that never change are in the problem.

A planner answers every request with a :class:`PlanResult`: a plan (``FOUND``), or one
of the normal outcomes ``NO_PLAN_WITHIN_STEPS``, ``UNSOLVABLE``, ``TIMED_OUT`` and
``CANCELED`` (never an exception for those).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum

from tmkit.task.pipeline import Statistics

Expr = list  # a nested prefix list, e.g. ["ON", "a", "b"] (the semantics' form)


@dataclass(frozen=True)
class Operator:
    """A ground action: the action's name and its arguments (declared spellings)."""

    name: str
    args: tuple[str, ...] = ()

    @property
    def key(self) -> tuple[str, ...]:
        """The case-insensitive identity: lower-case name and arguments."""
        return (self.name.lower(), *(a.lower() for a in self.args))

    def plan_line(self) -> str:
        """The plan-file form: ``a PICK-UP block_a front_table__0__1``."""
        return " ".join(["a", self.name, *self.args])

    def ipc(self) -> str:
        """The IPC plan form: ``(pick-up block_a front_table__0__1)``."""
        return "(" + " ".join([self.name.lower(), *(a.lower() for a in self.args)]) + ")"

    def expr(self) -> list[str]:
        """As a prefix list ``["PICK-UP", "block_a", ...]`` (``op[0]`` is the name)."""
        return [self.name, *self.args]

    def __str__(self) -> str:
        return " ".join([self.name, *self.args])


@dataclass(frozen=True)
class AbstractState:
    """The changing facts of a task state.

    ``true_atoms`` and ``false_atoms`` partition the boolean fluents; ``values`` gives
    each object fluent its value (``None``: undefined). Names are declared spellings.
    """

    true_atoms: frozenset[tuple[str, ...]]
    false_atoms: frozenset[tuple[str, ...]]
    values: Mapping[tuple[str, ...], str | None] = field(default_factory=dict)

    def facts(self) -> list[Expr]:
        """The true facts as prefix lists: ``["CLEAR", "b"]``, ``["=", ["POS", "a"], "l"]``."""
        out: list[Expr] = [list(atom) for atom in sorted(self.true_atoms)]
        out += [
            ["=", list(key), value]
            for key, value in sorted(self.values.items())
            if value is not None
        ]
        return out

    def literals(self) -> list[Expr]:
        """Every changing fact: the true ones, ``["NOT", atom]`` for the false ones, and
        ``["=", [F, ...], "undefined"]`` for undefined fluents (the complete state)."""
        out = self.facts()
        out += [["NOT", list(atom)] for atom in sorted(self.false_atoms)]
        out += [
            ["=", list(key), "undefined"]
            for key, value in sorted(self.values.items())
            if value is None
        ]
        return out

    def holds(self, atom: tuple[str, ...]) -> bool:
        wanted = tuple(a.lower() for a in atom)
        return any(tuple(a.lower() for a in t) == wanted for t in self.true_atoms)

    def value(self, fluent: tuple[str, ...]) -> str | None:
        wanted = tuple(a.lower() for a in fluent)
        for key, value in self.values.items():
            if tuple(a.lower() for a in key) == wanted:
                return value
        return None


@dataclass(frozen=True)
class PlanStep:
    """One operator of a plan, the state before it, and the horizon step it belongs to
    (in a parallel plan several consecutive operators share a step)."""

    operator: Operator
    state: AbstractState
    step: int


@dataclass(frozen=True)
class Plan:
    steps: tuple[PlanStep, ...]
    final_state: AbstractState
    horizon: int
    planner: str

    @property
    def operators(self) -> tuple[Operator, ...]:
        return tuple(s.operator for s in self.steps)

    def __len__(self) -> int:
        return len(self.steps)

    def plan_lines(self) -> list[str]:
        return [s.operator.plan_line() for s in self.steps]

    def ipc_text(self) -> str:
        lines = [s.operator.ipc() for s in self.steps]
        lines.append(f"; cost = {len(self.steps)} (unit cost)")
        return "\n".join(lines) + "\n"


class PlanStatus(Enum):
    FOUND = "found"
    NO_PLAN_WITHIN_STEPS = "no plan within steps"
    UNSOLVABLE = "unsolvable"
    TIMED_OUT = "timed out"
    CANCELED = "canceled"


@dataclass(frozen=True)
class PlanResult:
    """The answer to one request for a plan.

    ``horizon`` is the horizon the planner reached; ``seconds`` the wall time of the
    request; ``statistics`` the session's statistics so far.
    """

    status: PlanStatus
    plan: Plan | None
    horizon: int
    message: str
    seconds: float
    statistics: Statistics = field(default_factory=Statistics)

    @property
    def found(self) -> bool:
        return self.status is PlanStatus.FOUND
