"""Joint commands by name: variables and mimic joints, unknown names ignored and
reported, bad commands refused whole, limits reported."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support.sim_scenes import baxter_scene

from tmkit.scene import SceneGraph
from tmkit.sim.commands import CommandDecoder, CommandError


@pytest.fixture(scope="module")
def graph() -> SceneGraph:
    return cached_graph()


@pytest.fixture
def decoder(graph: SceneGraph) -> CommandDecoder:
    return CommandDecoder(graph)


def buffers(graph: SceneGraph) -> tuple[np.ndarray, np.ndarray]:
    return np.array(graph.variables.default().vector), np.full(len(graph.variables), 7.0)


def test_named_variables_are_set_and_the_rest_kept(
    decoder: CommandDecoder, graph: SceneGraph
) -> None:
    targets, velocities = buffers(graph)
    targets[:] = 0.25
    outcome = decoder.apply(["right_s0", "left_w2"], [0.1, -0.2], [0.5, 0.0], targets, velocities)
    index = graph.variables.index
    assert targets[index["right_s0"]] == 0.1 and targets[index["left_w2"]] == -0.2
    assert np.count_nonzero(targets == 0.25) == len(targets) - 2
    assert velocities[index["right_s0"]] == 0.5 and np.count_nonzero(velocities) == 1
    assert outcome.unknown == () and outcome.out_of_limits == ()


def test_mimic_joint_names_set_the_variable_they_follow(
    decoder: CommandDecoder, graph: SceneGraph
) -> None:
    targets, velocities = buffers(graph)
    decoder.apply(["r_gripper_r_finger_joint"], [-0.012], [0.1], targets, velocities)
    index = graph.variables.index["r_gripper_l_finger_joint"]
    assert targets[index] == pytest.approx(0.012) and velocities[index] == pytest.approx(-0.1)
    # the variable itself wins over its mimic, whatever the order
    for names in (
        ["r_gripper_r_finger_joint", "r_gripper_l_finger_joint"],
        ["r_gripper_l_finger_joint", "r_gripper_r_finger_joint"],
    ):
        values = [-0.012, 0.005] if names[0].startswith("r_gripper_r") else [0.005, -0.012]
        decoder.apply(names, values, [], targets, velocities)
        assert targets[index] == pytest.approx(0.005)


def test_unknown_names_are_ignored_and_reported(decoder: CommandDecoder, graph: SceneGraph) -> None:
    targets, velocities = buffers(graph)
    outcome = decoder.apply(
        ["right_s0", "tail", "right_elbow"], [0.3, 1.0, 2.0], [], targets, velocities
    )
    assert outcome.unknown == ("tail", "right_elbow")
    assert targets[graph.variables.index["right_s0"]] == 0.3
    assert "right_s0" in decoder.names and "r_gripper_r_finger_joint" in decoder.names


@pytest.mark.parametrize(
    ("positions", "velocities", "message"),
    [
        ([0.1], [], "gives 1 positions"),
        ([0.1, 0.2], [1.0], "gives 1 velocities"),
        ([0.1, math.nan], [], "not finite: right_e0=nan"),
        ([0.1, 0.2], [0.0, math.inf], "velocity inf"),
        ([math.inf, 0.2], [], "right_s0=inf"),
    ],
)
def test_bad_commands_are_refused_whole(
    decoder: CommandDecoder,
    graph: SceneGraph,
    positions: list[float],
    velocities: list[float],
    message: str,
) -> None:
    targets, velocities_out = buffers(graph)
    before = targets.copy(), velocities_out.copy()
    with pytest.raises(CommandError, match=message):
        decoder.apply(["right_s0", "right_e0"], positions, velocities, targets, velocities_out)
    np.testing.assert_array_equal(targets, before[0])
    np.testing.assert_array_equal(velocities_out, before[1])


def test_targets_beyond_the_limits_are_reported(decoder: CommandDecoder, graph: SceneGraph) -> None:
    targets, velocities = buffers(graph)
    outcome = decoder.apply(
        ["right_e1", "right_s0", "r_gripper_r_finger_joint"],
        [3.0, 0.0, 0.01],
        [],
        targets,
        velocities,
    )
    # e1 ≤ 2.618; the mimic finger at +0.01 means the left finger at -0.01 (≥ 0 allowed)
    assert set(outcome.out_of_limits) == {"right_e1", "r_gripper_l_finger_joint"}


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.sampled_from(
            [
                "right_s0",
                "left_e1",
                "head_pan",
                "l_gripper_r_finger_joint",
                "nobody",
                "r_gripper_l_finger_joint",
            ]
        ),
        min_size=0,
        max_size=8,
    ),
    st.floats(-1.0, 1.0),
)
def test_any_name_list_resolves_consistently(names: list[str], value: float) -> None:
    graph = cached_graph()
    decoder = CommandDecoder(graph)
    targets, velocities = buffers(graph)
    positions = [value + 0.01 * k for k in range(len(names))]
    outcome = decoder.apply(names, positions, [], targets, velocities)
    assert set(outcome.unknown) == {n for n in names if n == "nobody"}
    index = graph.variables.index
    last: dict[str, float] = {}
    for name, p in zip(names, positions, strict=True):  # direct names last, later ones win
        if name in index:
            last[name] = p
    for name, p in last.items():
        assert targets[index[name]] == p
    assert not velocities.any()


@functools.cache
def cached_graph() -> SceneGraph:
    return baxter_scene()
