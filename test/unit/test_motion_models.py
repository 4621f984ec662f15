"""The per-scene model cache: one set of models per graph value, shared coal geometry for
derived graphs, chains per locked configuration, least recently used graphs dropped;
and the validity checker and collision log built on it."""

from __future__ import annotations

import numpy as np
import pytest
from test_motion_fixtures import ARM, baxter_scene, planar_arm

from tmkit.motion import MotionError
from tmkit.motion.models import ModelCache, chain_variables
from tmkit.motion.validity import ChainValidity, CollisionLog


def test_a_graph_value_gets_its_models_once() -> None:
    cache = ModelCache()
    scene = planar_arm()
    first = cache.models(scene)
    assert cache.models(scene) is first
    assert (cache.hits, cache.misses) == (1, 1)
    other = planar_arm()  # equal content, another value: its own models
    assert cache.models(other) is not first


def test_a_reparented_graph_shares_the_coal_geometry() -> None:
    cache = ModelCache()
    scene = baxter_scene()
    q = scene.variables.default()
    before = cache.models(scene).checker
    held = scene.reparent("block_a", "end_effector_grasp", q)
    after = cache.models(held).checker
    assert after is not before
    shared = set(before._coal) & set(after._coal)
    assert len(shared) == len(before._coal)
    assert all(after._coal[key][1] is before._coal[key][1] for key in shared)


def test_chains_are_cached_per_locked_configuration() -> None:
    cache = ModelCache()
    scene = baxter_scene()
    q = scene.variables.default()
    chain = cache.chain(scene, *ARM, q)
    moved_arm = q.with_values({"right_s0": 0.4, "right_e1": 1.0})  # the chain's own values
    assert cache.chain(scene, *ARM, moved_arm) is chain
    moved_head = q.with_values({"head_pan": 0.3})  # a locked value changed: another chain
    assert cache.chain(scene, *ARM, moved_head) is not chain
    assert chain.variables == chain_variables(scene, *ARM)


def test_old_graphs_are_dropped_beyond_the_capacity() -> None:
    cache = ModelCache(capacity=2)
    graphs = [planar_arm() for _ in range(3)]
    for graph in graphs:
        cache.chain(graph, "world", "tip", graph.variables.default())
    cache.models(graphs[0])  # dropped: built again
    assert cache.misses == 4
    with pytest.raises(MotionError):
        ModelCache(capacity=0)


def test_bad_chains_are_motion_errors() -> None:
    scene = planar_arm()
    with pytest.raises(MotionError) as caught:
        chain_variables(scene, "link2", "link0")
    assert caught.value.expected is not None and "world" in caught.value.expected
    with pytest.raises(MotionError, match="nothing can move it"):
        chain_variables(scene, "link2", "tip")
    with pytest.raises(MotionError, match="not one of this scene's"):
        ModelCache().chain(scene, "world", "tip", baxter_scene().variables.default())


def test_validity_counts_checks_and_logs_the_frames_of_failures() -> None:
    scene = planar_arm([("post", (0.45, 0.0, 0.0), (0.1, 0.1, 0.2))])
    cache = ModelCache()
    chain = cache.chain(scene, "world", "tip", scene.variables.default())
    log = CollisionLog(max_queries=3, stride=10)
    validity = ChainValidity(cache.models(scene).checker, chain, log)
    assert validity.is_valid([1.0, 0.0, 0.0])
    assert not validity.is_valid([0.0, 0.0, 0.0])
    assert not validity.is_valid([0.0, 0.0, 4.0])  # outside the limits: no check made
    assert validity.checks == 2 and log.failures == 1
    assert log.pairs() == (("link1_body", "post"),)
    for _ in range(30):
        validity.is_valid([0.0, 0.0, 0.0])
    assert log.queries == 3  # examined at most max_queries times
    checker = validity.ompl_checker()
    state = type("State", (), {"__getitem__": lambda self, i: [1.0, 0.0, 0.0][i]})()
    assert checker(state) is True
    np.testing.assert_array_equal(validity.full_vector([0.1, 0.2, 0.3]), [0.1, 0.2, 0.3])
