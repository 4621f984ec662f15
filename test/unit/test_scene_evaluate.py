"""Meaning of scene files: defs, classes and isa, frames, joints, geometry, includes."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tmkit.scene import Box, Cone, Cylinder, Grid, JointKind, Mesh, SceneGraph, Sphere
from tmkit.scene.compose import load_scene
from tmkit.scene.transforms import from_translation_quaternion, rpy_to_matrix


def scene(tmp_path: Path, text: str, name: str = "scene.robray") -> SceneGraph:
    path = tmp_path / name
    path.write_text(text)
    return load_scene([path])


def test_the_typical_tmkit_file(tmp_path: Path) -> None:
    graph = scene(
        tmp_path,
        """
        def block_size 10*cm;
        class block { shape box; isa moveable; dimension [block_size, block_size, block_size]; }
        frame table_base { translation [0, 0, 0]; }
        frame front_table { parent table_base; translation [.6, 0, 0];
            geometry { isa table; shape box; dimension [.75, .75, .01]; } }
        frame block_a { parent front_table; translation [0, 0, (block_size + .01)/2];
            geometry { isa block; color [1, 0, 0]; } }
        """,
    )
    block = graph["block_a"]
    assert block.parent == "front_table"
    assert graph.T_world("block_a")[:3, 3] == pytest.approx([0.6, 0, 0.055])
    (geometry,) = block.geometry
    assert geometry.shape == Box((0.1, 0.1, 0.1))
    assert geometry.types == {"block", "moveable"}
    assert geometry.color == (1.0, 0.0, 0.0)
    assert graph["front_table"].geometry[0].types == {"table"}


def test_arithmetic_constants_and_vector_defs(tmp_path: Path) -> None:
    graph = scene(
        tmp_path,
        """
        def a 2 ^ 3 ** 2 / 64;        // 2^9 / 64 = 8
        def b -a + 10;                // 2
        def v [1, 2, 3] * 2 - [0, 0, 1];
        frame f { translation v / b; rpy [0, 0, 90*deg]; }
        frame g { translation [pi, π, mm * 1000]; }
        """,
    )
    assert graph["f"].T_parent_frame[:3, 3] == pytest.approx([1.0, 2.0, 2.5])
    assert graph["f"].T_parent_frame[:3, :3] == pytest.approx(rpy_to_matrix((0, 0, math.pi / 2)))
    assert graph["g"].T_parent_frame[:3, 3] == pytest.approx([math.pi, math.pi, 1.0])


def test_quaternion_wins_over_rpy(tmp_path: Path) -> None:
    graph = scene(tmp_path, "frame f { rpy [1, 2, 3]; quaternion [0, 0, 1, 1]; }")
    expected = from_translation_quaternion((0, 0, 0), (0, 0, 1, 1))
    assert np.allclose(graph["f"].T_parent_frame, expected)


def test_classes_apply_to_classes_and_explicit_attributes_win(tmp_path: Path) -> None:
    graph = scene(
        tmp_path,
        """
        class red { color [1, 0, 0]; }
        class part { isa red; shape sphere; radius 0.1; isa stackable; }
        class arm_joint { type revolute; axis [0, 1, 0]; limits [-1, 2]; }
        frame j { isa arm_joint; axis [1, 0, 0];
            geometry { radius 0.2; isa part; } }
        """,
    )
    frame = graph["j"]
    assert frame.joint is not None and frame.joint.kind is JointKind.REVOLUTE
    assert frame.joint.axis == (1.0, 0.0, 0.0)
    assert frame.joint.limits is not None and frame.joint.limits.upper == 2.0
    geometry = frame.geometry[0]
    assert geometry.shape == Sphere(0.2)  # explicit radius wins over the class's
    assert geometry.color == (1.0, 0.0, 0.0)
    assert geometry.types == {"part", "red", "stackable"}


def test_joints_variables_offsets_and_shared_variables(tmp_path: Path) -> None:
    graph = scene(
        tmp_path,
        """
        frame a { type revolute; axis [0, 0, 2]; offset 0.5; }
        frame b { parent a; type prismatic; variable slide; limits [0, 0.2]; }
        frame c { parent a; type prismatic; variable slide; axis [0, 1, 0]; limits [-1, 0.1]; }
        """,
    )
    a = graph["a"].joint
    assert a is not None and a.variable == "a" and a.axis == (0.0, 0.0, 1.0) and a.offset == 0.5
    assert graph.variables.names == ("a", "slide")
    slide = graph.variables["slide"]
    assert (slide.lower, slide.upper) == (0.0, 0.1)  # the intersection
    q = graph.variables.configuration({"a": 0.0, "slide": 0.05})
    R = graph.T_world("a", q)[:3, :3]
    assert np.allclose(R, rpy_to_matrix((0, 0, 0.5)))  # the offset turns it


def test_nested_frames_take_the_outer_frame_as_parent(tmp_path: Path) -> None:
    graph = scene(tmp_path, "frame a { translation [1, 0, 0]; frame b { frame c { } } }")
    assert graph.parent("b") == "a" and graph.parent("c") == "b"
    assert graph.T_world("c")[:3, 3] == pytest.approx([1, 0, 0])


def test_every_shape_kind(tmp_path: Path) -> None:
    (tmp_path / "tri.stl").write_text(
        "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
        "vertex 0 1 0\nendloop\nendfacet\nendsolid t\n"
    )
    graph = scene(
        tmp_path,
        """
        frame f {
            geometry { shape box; dimension [1, 2, 3]; alpha 0.5; specular [.1, .2, .3]; }
            geometry { shape sphere; radius 1; visual 0; }
            geometry { shape cylinder; height 2; radius .5; collision 0; no_shadow; }
            geometry { shape cone; height 1; start_radius 0.5; end_radius 0; }
            geometry { shape grid; dimension [1, 2]; delta [.1, .2]; thickness .01; }
            geometry { mesh "tri.stl"; scale 2; color [0, 1, 0, 0.25]; }
        }
        """,
    )
    box, sphere, cylinder, cone, grid, mesh = graph["f"].geometry
    assert box.shape == Box((1.0, 2.0, 3.0)) and box.alpha == 0.5
    assert box.specular == (0.1, 0.2, 0.3)
    assert sphere.shape == Sphere(1.0) and not sphere.visual and sphere.collision
    assert cylinder.shape == Cylinder(2.0, 0.5) and not cylinder.collision and cylinder.no_shadow
    assert cone.shape == Cone(1.0, 0.5, 0.0)
    assert grid.shape == Grid((1.0, 2.0), (0.1, 0.2), 0.01)
    assert isinstance(mesh.shape, Mesh) and mesh.shape.scale == (2.0, 2.0, 2.0)
    assert mesh.alpha == 0.25 and mesh.color == (0.0, 1.0, 0.0)
    assert mesh.shape.data is not None and mesh.shape.data.triangles.shape == (1, 3)


def test_includes_are_relative_read_once_and_share_defs(tmp_path: Path) -> None:
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "common.robray").write_text("def h 0.5; class c { shape sphere; }")
    (tmp_path / "parts" / "table.robray").write_text(
        'include "common.robray";\nframe table { translation [0, 0, h]; }'
    )
    graph = scene(
        tmp_path,
        'include "parts/common.robray";\ninclude "parts/table.robray";\n'
        "frame ball { parent table; geometry { isa c; radius h; } }",
    )
    assert graph.T_world("ball")[:3, 3] == pytest.approx([0, 0, 0.5])
    assert graph["ball"].geometry[0].shape == Sphere(0.5)


def test_parents_may_be_defined_later_and_allowed_pairs_accumulate(tmp_path: Path) -> None:
    graph = scene(
        tmp_path,
        'frame child { parent later; }\nframe later { }\nallow_collision child "later";',
    )
    assert graph.parent("child") == "later"
    assert graph.allowed_collisions == {("child", "later")}


def test_redefining_a_unit_is_allowed(tmp_path: Path) -> None:
    graph = scene(tmp_path, "def cm 0.01; frame f { translation [2*cm, 0, 0]; }")
    assert graph["f"].T_parent_frame[0, 3] == pytest.approx(0.02)


# Regressions found by fuzzing (test/fuzz/test_fuzz_scene.py).
def test_long_operator_chains_evaluate_without_recursion(tmp_path: Path) -> None:
    graph = scene(tmp_path, "def x 0" + " + 1" * 5000 + " - 1" * 4000 + ";\n"
                  "frame a { translation [x, 0, 2" + " * 1" * 3000 + "]; }\n")  # fmt: skip
    assert np.allclose(graph["a"].T_parent_frame[:3, 3], [1000.0, 0.0, 2.0])


def test_a_class_chain_deeper_than_the_limit_is_a_located_error(tmp_path: Path) -> None:
    from tmkit.scene.errors import SceneError

    text = "class c0 { shape box; dimension [1, 1, 1]; }\n"
    text += "".join(f"class c{i} {{ isa c{i - 1}; }}\n" for i in range(1, 500))
    text += "frame a { geometry { isa c499; } }\n"
    with pytest.raises(SceneError, match="classes nested more than") as info:
        scene(tmp_path, text)
    assert info.value.location is not None and info.value.location.file.endswith("scene.robray")


def test_a_scene_file_that_is_not_utf8_names_line_and_column(tmp_path: Path) -> None:
    from tmkit.scene.errors import SceneError

    path = tmp_path / "bad.robray"
    path.write_bytes(b"frame a {}\nframe b\xff {}\n")
    with pytest.raises(SceneError, match="byte 0xff is not UTF-8") as info:
        load_scene([path])
    location = info.value.location
    assert location is not None and (location.line, location.column) == (2, 8)


def test_an_include_whose_name_is_too_long_for_the_system_is_not_found(tmp_path: Path) -> None:
    from tmkit.scene.errors import SceneError

    path = tmp_path / "s.robray"
    path.write_text('include "' + "a" * 5000 + '.robray";\n')
    with pytest.raises(SceneError, match="included file not found") as info:
        load_scene([path])
    assert info.value.location is not None and info.value.location.column == 9
