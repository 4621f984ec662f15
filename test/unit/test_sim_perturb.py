"""Perturbation on purpose: object offsets move exactly the named objects by exactly
their offsets, random offsets stay in bounds and repeat by seed, and a simulation
starts its objects there while the scene keeps believing the old poses."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support.sim_scenes import GANTRY_GAINS, gantry_scene

from tmkit.scene import SceneGraph
from tmkit.scene.transforms import rpy_to_matrix
from tmkit.sim import SimError, SimOptions, Simulation, build_model
from tmkit.sim.layout import plan_bodies
from tmkit.sim.options import parse_gains
from tmkit.sim.perturb import offset_transform, perturb


@pytest.fixture(scope="module")
def graph(tmp_path_factory: pytest.TempPathFactory) -> SceneGraph:
    return gantry_scene(tmp_path_factory.mktemp("gantry"))


def starts(graph: SceneGraph, **kwargs: object) -> dict[str, np.ndarray]:
    layout = plan_bodies(graph, "moveable", graph.variables.default())
    moved = perturb(layout, **kwargs)  # type: ignore[arg-type]
    return {name: np.array(moved.body(name).T_parent_body) for name in moved.objects}


def test_offsets_move_only_the_named_objects(graph: SceneGraph) -> None:
    moved = starts(graph, offsets=[("block_a", (0.02, -0.01, 0.0))])
    np.testing.assert_allclose(
        moved["block_a"][:3, 3], graph.T_world("block_a")[:3, 3] + [0.02, -0.01, 0]
    )
    np.testing.assert_allclose(moved["block_a"][:3, :3], graph.T_world("block_a")[:3, :3])
    np.testing.assert_array_equal(moved["block_b"], graph.T_world("block_b"))


def test_six_numbers_also_turn_the_object_about_its_own_axes() -> None:
    T = np.eye(4)
    T[:3, :3] = rpy_to_matrix((0.0, 0.0, 0.5))
    T[:3, 3] = (1.0, 2.0, 3.0)
    moved = offset_transform(T, (0.1, 0.0, 0.0, 0.0, 0.0, 0.25))
    np.testing.assert_allclose(moved[:3, 3], (1.1, 2.0, 3.0))
    np.testing.assert_allclose(moved[:3, :3], rpy_to_matrix((0.0, 0.0, 0.75)), atol=1e-12)


def test_random_offsets_are_bounded_and_repeat_by_seed(graph: SceneGraph) -> None:
    a = starts(graph, offsets=[], random_offset=0.01, seed=4)
    b = starts(graph, offsets=[], random_offset=0.01, seed=4)
    c = starts(graph, offsets=[], random_offset=0.01, seed=5)
    for name in a:
        delta = a[name][:3, 3] - graph.T_world(name)[:3, 3]
        assert np.all(np.abs(delta[:2]) <= 0.01) and delta[2] == 0.0 and np.any(delta != 0)
        np.testing.assert_array_equal(a[name], b[name])
    assert any(not np.array_equal(a[n], c[n]) for n in a)


def test_an_offset_for_an_unknown_object_lists_the_objects(graph: SceneGraph) -> None:
    with pytest.raises(SimError, match="names 'block_z'") as error:
        starts(graph, offsets=[("block_z", (0.0, 0.0, 0.0))])
    assert "block_a, block_b" in str(error.value)


def test_the_simulation_starts_objects_at_the_offsets(graph: SceneGraph, tmp_path: Path) -> None:
    options = SimOptions(
        cache_dir=tmp_path,
        gains=parse_gains(GANTRY_GAINS),
        object_offsets=(("block_a", (0.02, 0.0, 0.0)),),
    )
    sim = Simulation(build_model(graph, options))
    believed = graph.T_world("block_a")[:3, 3]
    np.testing.assert_allclose(sim.frame_pose("block_a")[:3, 3], believed + np.array([0.02, 0, 0]))
    sim.step(500)  # it rests there: still 2 cm from where the scene believes it
    assert sim.frame_pose("block_a")[0, 3] - believed[0] == pytest.approx(0.02, abs=1e-4)
    sim.reset()
    np.testing.assert_allclose(sim.frame_pose("block_a")[:3, 3], believed + np.array([0.02, 0, 0]))
