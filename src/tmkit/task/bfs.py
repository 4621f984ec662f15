"""Breadth-first search on the lifted semantics: the optimal-length reference planner.

For tests and small problems only (it enumerates every type-consistent ground action in
every state). It runs on :mod:`tmkit.task.interpreter`, independent of the grounder and
the planners, so comparing plan lengths checks both.
"""

from __future__ import annotations

from collections import deque
from itertools import product

from tmkit.task.errors import TaskError
from tmkit.task.interpreter import Interpreter, LiftedState
from tmkit.task.model import Problem
from tmkit.task.plans import Operator


def breadth_first_plan(problem: Problem, max_states: int = 200_000) -> tuple[Operator, ...] | None:
    """A shortest plan, or ``None`` if the goal is unreachable; raises :class:`TaskError`
    after ``max_states`` states."""
    interp = Interpreter(problem)
    spell = problem.spell
    ground = []
    for action in problem.domain.actions:
        for combo in product(*(interp.objects_of(p.types) for p in action.params)):
            binding = dict(zip((p.name for p in action.params), combo, strict=True))
            ground.append(
                (action, binding, Operator(spell(action.name), tuple(spell(c) for c in combo)))
            )
    start = interp.initial_state()
    parent: dict[LiftedState, tuple[LiftedState, Operator] | None] = {start: None}
    queue = deque([start])
    while queue:
        state = queue.popleft()
        if interp.goal_holds(state):
            plan: list[Operator] = []
            node = parent[state]
            while node is not None:
                plan.append(node[1])
                node = parent[node[0]]
            return tuple(reversed(plan))
        for action, binding, operator in ground:
            after = interp.apply(action, binding, state)
            if isinstance(after, LiftedState) and after not in parent:
                parent[after] = (state, operator)
                if len(parent) > max_states:
                    raise TaskError(f"breadth-first search gave up after {max_states} states")
                queue.append(after)
    return None
