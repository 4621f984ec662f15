"""The order of actions inside a parallel step (relaxed ∃-step semantics).

A step of the parallel encoding executes its actions in one fixed order, each seeing
the effects of the earlier ones, so the order decides how many actions one step can
chain: enabling actions should come first. Actions are grouped by their first argument
(the object they act on, in most domains) and, within a group, ordered by the layer of
the delete-relaxed planning graph where they first become applicable. On blocksworld
this puts "take a block" before "put it somewhere", so a step can move several blocks.
"""

from __future__ import annotations

from tmkit.task.ground_model import GCopy, GroundTask
from tmkit.task.invariants import fact_literals


def relaxed_layers(task: GroundTask) -> list[int]:
    """The layer of the delete-relaxed planning graph where each action first becomes
    applicable (unreached actions get the layer after the last)."""
    facts = fact_literals(task)
    reached = {2 * i for i in task.init_atoms}
    reached |= {2 * facts.value[(f, v)] for f, v in enumerate(task.init_values)}
    needs = [[lit for lit in facts.literals(a.precondition) if lit % 2 == 0] for a in task.actions]
    layer: dict[int, int] = {}
    current = 0
    while True:
        new: set[int] = set()
        for j, action in enumerate(task.actions):
            if j in layer or not all(lit in reached for lit in needs[j]):
                continue
            layer[j] = current
            for effect in action.effects:
                new.update(2 * x for x in effect.adds)
                for f, expr in effect.assigns:
                    values = task.domains[f] if isinstance(expr, GCopy) else (expr,)
                    new.update(2 * facts.value[(f, v)] for v in values if (f, v) in facts.value)
        if not new - reached:
            break
        reached |= new
        current += 1
    return [layer.get(j, current + 1) for j in range(len(task.actions))]


def step_order(task: GroundTask) -> list[int]:
    """The order of actions inside a parallel step: grouped by their first argument (the
    object they move, in most domains), and within a group by relaxed layer, so that the
    actions that enable others come first and one step can chain many actions."""
    layers = relaxed_layers(task)
    return sorted(range(len(task.actions)), key=lambda j: (task.actions[j].args[:1], layers[j], j))
