"""The real-time view: forward kinematics of every frame into preallocated arrays,
equal to Pinocchio's, with nothing allocated per call."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from tmkit.scene import Frame, Joint, JointKind, SceneGraph
from tmkit.scene.compose import load_scene
from tmkit.scene.kinematics import KinematicModel
from tmkit.scene.realtime import RealtimeKinematics
from tmkit.scene.transforms import from_translation_rpy

SCENE = (
    Path(__file__).resolve().parents[2] / "config" / "scenes" / "baxter" / "baxter-blocks.robray"
)


@pytest.fixture(scope="module")
def graph() -> SceneGraph:
    return load_scene([SCENE], load_meshes=False)


@pytest.fixture(scope="module")
def kinematics(graph: SceneGraph) -> KinematicModel:
    return KinematicModel(graph)


def random_configurations(graph: SceneGraph, count: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    lower = np.maximum(graph.variables.lower, -np.pi)
    upper = np.minimum(graph.variables.upper, np.pi)
    return [rng.uniform(lower, upper) for _ in range(count)]


def test_realtime_fk_matches_and_allocates_nothing(
    graph: SceneGraph, kinematics: KinematicModel
) -> None:
    view = RealtimeKinematics(graph)
    for q in random_configurations(graph, 20, seed=11):
        view.update(q)
        expected = kinematics.transforms(q)
        for name in graph.names():
            assert np.allclose(view.T_world[view.index_of(name)], expected[name], atol=1e-10)
    results = view.T_world
    q = random_configurations(graph, 1, seed=1)[0]
    view.update(q)
    tracemalloc.start()
    view.update(q)
    start = tracemalloc.get_traced_memory()[0]
    tracemalloc.reset_peak()
    for _ in range(200):
        view.update(q)
    current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert view.T_world is results  # written in place
    assert current - start <= 256  # nothing kept per call
    # numpy's iterator scratch only: far less than any result array (16 KB here)
    assert peak - start < 2048 < view.T_world.nbytes


def test_unaligned_axes_offsets_and_mimics() -> None:
    axis = (0.6, 0.0, 0.8)
    frames = [
        Frame("a", "world", from_translation_rpy((0, 0, 1), (0.1, 0.2, 0.3)),
              Joint(JointKind.REVOLUTE, axis, "u", offset=0.25)),
        Frame("b", "a", from_translation_rpy((0.5, 0, 0)),
              Joint(JointKind.PRISMATIC, axis, "v")),
        Frame("c", "a", from_translation_rpy((0, 0.5, 0)),
              Joint(JointKind.REVOLUTE, (0, 1, 0), "u", multiplier=-2.0, offset=0.1)),
        Frame("tip", "b", from_translation_rpy((0, 0, 0.1))),
        Frame("static", "world", from_translation_rpy((1, 2, 3))),
    ]  # fmt: skip
    graph = SceneGraph.from_frames(frames)
    view = RealtimeKinematics(graph)
    kinematics = KinematicModel(graph)
    for u, v in [(0.0, 0.0), (0.7, -0.3), (-2.0, 1.5)]:
        q = graph.variables.configuration({"u": u, "v": v})
        view.update(q.vector)
        for name in graph.names():
            expected = graph.T_world(name, q)
            assert np.allclose(view.T_world[view.index_of(name)], expected, atol=1e-12)
            assert np.allclose(kinematics.T_world(name, q), expected, atol=1e-12)
