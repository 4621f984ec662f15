"""The start order of a graph: every ``after`` names a node of the graph, and the
"start after" relation has no cycle, so every node can start once those before it are up.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import yaml

from tmkit.errors import one_of
from tmkit.launch.graph import NodeSpec
from tmkit.launch.yaml_nodes import YamlDocument


def check_start_order(
    doc: YamlDocument, nodes: Sequence[NodeSpec], after_nodes: Mapping[str, yaml.Node]
) -> None:
    """Fail at the offending ``after:`` entry if it names an unknown node or itself, or
    if the order has a cycle. ``after_nodes`` maps node names to their ``after:`` lists."""
    names = [n.name for n in nodes]
    for spec in nodes:
        listed = after_nodes.get(spec.name)
        if listed is None or not isinstance(listed, yaml.SequenceNode):
            continue
        for item in listed.value:
            target = str(item.value)
            if target == spec.name:
                raise doc.error(item, f"node '{spec.name}' cannot start after itself")
            if target not in names:
                others = [n for n in names if n != spec.name]
                raise doc.error(
                    item, f"'after' names an unknown node '{target}'", expected=one_of(others)
                )
    cycle = find_cycle(nodes)
    if cycle:
        # Default edges point back in file order, so a cycle has an explicit 'after'.
        first = next(n for n in cycle if n in after_nodes)
        raise doc.error(
            after_nodes[first],
            f"the start order has a cycle: {' -> '.join([*cycle, cycle[0]])}",
            expected="'after' lists that do not depend on each other",
        )


def find_cycle(nodes: Sequence[NodeSpec]) -> list[str]:
    """A cycle of "starts after" among ``nodes`` (names in order), or ``[]``."""
    after = {n.name: n.after for n in nodes}
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    for root in after:
        if state.get(root):
            continue
        path: list[str] = []
        stack: list[tuple[str, int]] = [(root, 0)]
        while stack:
            name, index = stack.pop()
            if index == 0:
                state[name] = 1
                path.append(name)
            deps = [d for d in after.get(name, ()) if d in after]
            if index < len(deps):
                stack.append((name, index + 1))
                dep = deps[index]
                if state.get(dep) == 1:
                    return path[path.index(dep) :]
                if not state.get(dep):
                    stack.append((dep, 0))
            else:
                state[name] = 2
                path.pop()
    return []


def start_order(nodes: Sequence[NodeSpec]) -> tuple[str, ...]:
    """Node names in an order where each comes after everything it starts after,
    otherwise keeping file order (the graph must have no cycle)."""
    done: list[str] = []
    remaining = list(nodes)
    while remaining:
        for spec in remaining:
            if all(d in done for d in spec.after):
                done.append(spec.name)
                remaining.remove(spec)
                break
        else:
            raise ValueError(f"the start order has a cycle among {[n.name for n in remaining]}")
    return tuple(done)
