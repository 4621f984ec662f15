"""Start order: a topological order of "starts after" that keeps file order otherwise."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from tmkit.launch.graph import NodeSpec
from tmkit.launch.startup_order import find_cycle, start_order


def nodes(after: list[list[int]]) -> list[NodeSpec]:
    return [
        NodeSpec(name=f"n{i}", package="p", executable="e", after=tuple(f"n{j}" for j in deps))
        for i, deps in enumerate(after)
    ]


@st.composite
def acyclic(draw: st.DrawFn) -> list[list[int]]:
    """Dependencies on earlier nodes only, then shuffled file positions."""
    size = draw(st.integers(1, 8))
    deps = [draw(st.lists(st.integers(0, i - 1), max_size=3)) if i else [] for i in range(size)]
    order = draw(st.permutations(range(size)))
    position = {old: new for new, old in enumerate(order)}
    shuffled: list[list[int]] = [[] for _ in range(size)]
    for old, ds in enumerate(deps):
        shuffled[position[old]] = [position[d] for d in ds]
    return shuffled


@given(acyclic())
def test_every_node_comes_after_what_it_starts_after(after: list[list[int]]) -> None:
    specs = nodes(after)
    assert find_cycle(specs) == []
    order = start_order(specs)
    assert sorted(order) == sorted(s.name for s in specs)
    for spec in specs:
        assert all(order.index(d) < order.index(spec.name) for d in spec.after)


def test_file_order_is_kept_when_nothing_constrains_it() -> None:
    assert start_order(nodes([[], [], []])) == ("n0", "n1", "n2")
    assert start_order(nodes([[2], [], []])) == ("n1", "n2", "n0")


def test_cycles_are_found_with_their_members() -> None:
    cycle = find_cycle(nodes([[2], [0], [1]]))
    assert sorted(cycle) == ["n0", "n1", "n2"]
    assert find_cycle(nodes([[], [1]])) == ["n1"]
