"""The original's scripting API: scenes and frames indexed by key and by attribute, a
missing frame raising NameError, aminopy's transforms, tmsmtpy's operator builders
refining real motion, operators given with their names split, and the shipped script
computing the same task state as our semantics."""

from __future__ import annotations

import math
import textwrap
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from test_tmp_fixtures import scara_scene

from tmkit.motion import MotionPlanner, MotionSettings
from tmkit.scene import SceneGraph
from tmkit.semantics import Fragment, RefinementContext, load_semantics
from tmkit.semantics.legacy import LegacyRuntime, legacy_op
from tmkit.semantics.legacy_views import SceneView
from tmkit.semantics.registry import OperatorCall

REPO = Path(__file__).resolve().parents[2]
SUSSMAN = REPO / "config" / "domains" / "sussman"


@cache
def sussman() -> SceneGraph:
    from tmkit.scene.compose import load_scene

    return load_scene([SUSSMAN / "sussman-start.robray"], load_meshes=False)


def runtime() -> LegacyRuntime:
    return LegacyRuntime("test.py")


def test_frames_read_by_key_and_by_attribute() -> None:
    scene = SceneView(scara_scene({"a": (0, 1), "b": "a"}))
    frame = scene["b"]
    assert frame.name == frame["name"] == "b"
    assert frame.parent == frame["parent"] == "a"
    geom = frame["geometry"][0]
    assert geom["shape"].kind == "box" and geom.shape["dimension"] == [0.05, 0.05, 0.05]
    assert frame.collision[0].shape.dimension == frame["collision"][0]["shape"]["dimension"]
    assert "moveable" in geom.types and geom.isa("moveable")
    with pytest.raises(NameError):
        scene["nowhere"]
    with pytest.raises(KeyError):
        frame["no_such_key"]


def test_aminopy_transforms() -> None:
    aa = runtime().aminopy
    T = aa.tf2(1, [1.0, 2.0, 3.0])
    np.testing.assert_allclose(
        T, np.array([[1, 0, 0, 1], [0, 1, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]])
    )
    down = aa.tf2([1, 0, 0, 0], [0, 0, 0])  # quaternion x y z w: half a turn about x
    np.testing.assert_allclose(down[:3, :3], np.diag([1.0, -1.0, -1.0]), atol=1e-12)
    np.testing.assert_allclose(aa.mul(T, down, aa.tf_inverse(down)), T, atol=1e-12)
    assert aa.translation(aa.mul(T, T)) == [2.0, 4.0, 6.0]
    scene = SceneView(scara_scene({"a": (0, 1)}))
    np.testing.assert_allclose(aa.translation(aa.frame_fixed_tf(scene["a"])), [0.0, 0.1, 0.035])
    assert aa.frame_isa(scene["table"], "surface") and not aa.frame_isa(scene["a"], "surface")
    assert aa.shape_is_box(scene["a"].collision[0].shape)
    chain = aa.scene_chain(scene, "", "hand")
    assert chain.root == "world" and chain.tip == "hand"
    with pytest.raises(NameError):
        aa.scene_chain(scene, "", "no_hand")


def test_tmsmtpy_queries_and_names() -> None:
    tm = runtime().tmsmtpy
    graph = scara_scene({"a": (0, 1), "b": "a"})
    config = graph.variables.default()
    start = tm.op_nop(SceneView(graph), config)
    assert start.final_scene.graph is graph and start.initial_config is config
    np.testing.assert_allclose(tm.op_tf_abs(start, "b")[:3, 3], [0.45, 0.1, 0.075])
    np.testing.assert_allclose(tm.op_tf_rel(start, "a", "b")[:3, 3], [0.0, 0.0, 0.05])
    assert [f.name for f in tm.collect_frame_type(graph, "moveable")] == ["a", "b"]
    assert tm.mangle("table", 0, -1) == "table__0__-1"
    assert tm.unmangle("table__0__-1") == ["table", 0, -1]
    with pytest.raises(NameError):
        tm.op_tf_abs(start, "nowhere")


def test_operators_reach_the_script_with_their_names_split() -> None:
    op = OperatorCall("PUT-DOWN", ("block_a", "front_table__-2__3"))
    assert legacy_op(op) == ["PUT-DOWN", "block_a", "front_table", -2, 3]


SCRIPT = """
    import aminopy as aa
    import tmsmtpy as tm

    def pick(scene, config, op):
        (name, obj, surface, i, j) = op
        assert isinstance(i, int) and isinstance(j, int)
        nop = tm.op_nop(scene, config)
        goal = aa.mul(aa.tf2(1, aa.translation(tm.op_tf_abs(nop, obj))),
                      aa.tf2([1, 0, 0, 0], [0, 0, 0.04]))
        moved = tm.op_motion(nop, aa.scene_chain(scene, "", "hand"), goal)
        return tm.op_reparent(moved, "hand", obj)

    tm.bind_scene_state(lambda scene, config: [["HANDEMPTY"]])
    tm.bind_refine_operator(pick, "PICK-UP")
"""


def test_a_script_refines_an_operator_into_motion(tmp_path: Path) -> None:
    path = tmp_path / "pick.py"
    path.write_text(textwrap.dedent(SCRIPT))
    semantics = load_semantics(path)
    graph = scara_scene({"a": (-1, 1)})
    config = graph.variables.default()
    planner = MotionPlanner()
    context = RefinementContext(planner, MotionSettings(verify=False))
    op = OperatorCall("PICK-UP", ("a", "table__-1__1"), context)
    fragment = semantics.refine(graph, config, op)
    assert isinstance(fragment, Fragment)
    assert len(fragment.motions) == 1 and fragment.final_scene["a"].parent == "hand"
    hand = fragment.final_scene.T_world("hand", fragment.final_config)
    np.testing.assert_allclose(hand[:3, 3], [0.35, 0.1, 0.065], atol=1.5e-3)
    assert math.isclose(hand[2, 2], -1.0, abs_tol=1e-3)  # pointing down
    assert context.calls and context.calls[0].succeeded


def test_the_shipped_script_and_our_semantics_agree_on_the_state() -> None:
    ours = load_semantics(REPO / "config" / "domains" / "blocks" / "semantics.py")
    legacy = load_semantics(REPO / "config" / "domains" / "legacy" / "tm-blocks.py")
    graph = sussman()
    config = graph.variables.default()

    def about_blocks(facts: list) -> list:
        return sorted(str(f) for f in facts if f[0] != "CLEAR" or f[1].startswith("block"))

    assert about_blocks(ours.scene_state(graph, config)) == about_blocks(
        legacy.scene_state(graph, config)
    )
    # the original offers every cell; ours only those the right hand reaches
    legacy_cells = set(legacy.objects(graph)[1][1])
    our_cells = set(ours.objects(graph)[1][1:])
    assert our_cells < legacy_cells
    assert "front_table__-1__-3" in our_cells and "front_table__3__5" not in our_cells
