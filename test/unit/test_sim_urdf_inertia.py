"""A scene received as a message has no inertia; the URDF text gives the links theirs,
and the model built from it has the robot's masses."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
from support.sim_scenes import baxter_scene

from tmkit.scene import SceneGraph
from tmkit.sim import SimError
from tmkit.sim.urdf_inertia import with_urdf_inertia


def without_inertia(graph: SceneGraph) -> SceneGraph:
    result = graph
    for frame in graph.frames():
        if frame.inertial is not None:
            result = result.replace(replace(frame, inertial=None))
    return result


def test_link_inertia_comes_back_from_the_urdf(tmp_path: Path) -> None:
    graph = baxter_scene()
    bare = without_inertia(graph)
    assert all(f.inertial is None for f in bare.frames())
    restored = with_urdf_inertia(bare, graph.metadata.robot_description, tmp_path)
    for frame in graph.frames():
        assert restored[frame.name].inertial == frame.inertial, frame.name
    assert len(list((tmp_path / "urdf").glob("*.urdf"))) == 1
    # the text is stored once under its digest
    with_urdf_inertia(bare, graph.metadata.robot_description, tmp_path)
    assert len(list((tmp_path / "urdf").glob("*.urdf"))) == 1


def test_no_description_changes_nothing_and_a_bad_one_is_an_error(tmp_path: Path) -> None:
    graph = baxter_scene()
    assert with_urdf_inertia(graph, "", tmp_path) is graph
    with pytest.raises(SimError, match="robot description cannot be read"):
        with_urdf_inertia(graph, "<robot name='x'><link name=", tmp_path)
