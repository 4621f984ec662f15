"""Letting go: while a released object separates from its hand, exactly the pairs
(object, hand geometry) ignore each other; everything else still touches; contacts
come back once the hand is clear."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from support.sim_scenes import GANTRY_GAINS, gantry_scene

from tmkit.sim import SimModel, SimOptions, Simulation, build_model
from tmkit.sim.contact_filter import ReleaseFilter
from tmkit.sim.options import parse_gains


@pytest.fixture(scope="module")
def model(tmp_path_factory: pytest.TempPathFactory) -> SimModel:
    graph = gantry_scene(tmp_path_factory.mktemp("gantry"))
    options = SimOptions(
        cache_dir=tmp_path_factory.mktemp("cache"), gains=parse_gains(GANTRY_GAINS)
    )
    return build_model(graph, options)


def touching(m: object, a: int, b: int) -> bool:
    ct, ca = m.geom_contype, m.geom_conaffinity  # type: ignore[attr-defined]
    return bool((ct[a] & ca[b]) or (ct[b] & ca[a]))


def colliding_geoms(m: object) -> list[int]:
    ct, ca = m.geom_contype, m.geom_conaffinity  # type: ignore[attr-defined]
    return [g for g in range(m.ngeom) if ct[g] or ca[g]]  # type: ignore[attr-defined]


def test_exactly_the_object_hand_pairs_ignore_each_other(model: SimModel) -> None:
    sim = Simulation(model)
    m, t = sim.m, model.tables
    before = {(a, b): touching(m, a, b) for a, b in itertools.combinations(colliding_geoms(m), 2)}
    assert all(before.values())  # every colliding geometry touches every other
    released = ReleaseFilter(m, {o.name: o.body for o in t.objects})
    lift = t.bodies["lift"]
    hand = set(released.hand_geoms(lift).tolist())
    blocks = {o.name: set(np.flatnonzero(m.geom_bodyid == o.body).tolist()) for o in t.objects}
    assert hand and blocks["block_a"]
    assert released.release("block_a", lift) and released.active
    assert released.release("block_b", t.bodies["carriage"])  # another hand, another object
    carriage = set(released.hand_geoms(t.bodies["carriage"]).tolist())
    assert hand < carriage  # the carriage's links include the lift below it
    for a, b in before:
        ignored = (a in blocks["block_a"] and b in hand) or (b in blocks["block_a"] and a in hand)
        ignored |= (a in blocks["block_b"] and b in carriage) or (
            b in blocks["block_b"] and a in carriage
        )
        assert touching(m, a, b) == (not ignored), (a, b)
    released.restore("block_b")
    released.clear()
    assert not released.active
    assert all(touching(m, a, b) for a, b in before)


def test_contacts_come_back_when_the_hand_is_clear(model: SimModel) -> None:
    sim = Simulation(model)
    t = model.graph.variables
    reach = np.array(sim.targets)
    reach[t.index["carriage"]], reach[t.index["lift"]] = 0.1, -0.39
    for k in range(1, 1501):
        sim.set_targets(sim.targets * 0 + reach * k / 1500)
        sim.step(1)
    sim.step(300)
    sim.grasp("block_a", "grasp")
    sim.step(10)
    assert sim.release("block_a")
    assert sim.separating() == ("block_a",)
    sim.step(200)  # the hand is still at the block: still separating
    assert sim.separating() == ("block_a",)
    up = reach.copy()
    up[t.index["lift"]] = -0.2
    sim.set_targets(up)
    sim.step(1500)
    assert sim.separating() == ()
    assert not sim.release("block_a")  # not welded any more
