"""Small scenes for the motion tests (imported by the other ``test_motion_*`` modules),
and checks that they are what the tests assume.

- :func:`planar_arm`: three revolute links of 0.3 m turning about z in the plane z = 0,
  root ``base`` at the world origin, tip ``tip`` at the end of the last link; optional
  box obstacles. Every link is a thin box kept clear of its neighbours at the joints,
  so only non-adjacent links can touch.
- :func:`baxter_scene`: the Baxter with the table and six blocks of ``config/scenes``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import cache
from pathlib import Path

import numpy as np

from tmkit.scene import Box, Frame, Geometry, Joint, JointKind, Limits, SceneGraph
from tmkit.scene.transforms import from_translation_rpy

LINK = 0.3
SCENES = Path(__file__).resolve().parents[2] / "config" / "scenes" / "baxter"
ARM = ("right_arm_mount", "end_effector_grasp")


def top_grasp(position: Sequence[float]) -> np.ndarray:
    """A pose at ``position`` whose z axis points down (a grasp from above)."""
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = position
    return T


def box_frame(name: str, center: Sequence[float], size: Sequence[float]) -> Frame:
    return Frame(
        name,
        "world",
        from_translation_rpy(tuple(center)),
        geometry=(Geometry(Box(tuple(size))),),
    )


def planar_arm(
    obstacles: Sequence[tuple[str, Sequence[float], Sequence[float]]] = (),
    limits: tuple[float, float] | None = (-math.pi, math.pi),
) -> SceneGraph:
    """The planar arm (see the module docstring); ``obstacles`` as (name, centre, size)."""
    frames: list[Frame] = [Frame("base", "world")]
    parent = "base"
    for i in range(3):
        joint = Joint(
            JointKind.REVOLUTE,
            (0.0, 0.0, 1.0),
            f"j{i}",
            limits=Limits(*limits, velocity=1.0) if limits else None,
        )
        offset = (LINK, 0.0, 0.0) if i else (0.0, 0.0, 0.0)
        frames.append(Frame(f"link{i}", parent, from_translation_rpy(offset), joint))
        frames.append(
            Frame(
                f"link{i}_body",
                f"link{i}",
                from_translation_rpy((LINK / 2, 0.0, 0.0)),
                geometry=(Geometry(Box((LINK - 0.06, 0.02, 0.02))),),
            )
        )
        parent = f"link{i}"
    frames.append(Frame("tip", parent, from_translation_rpy((LINK, 0.0, 0.0))))
    frames.extend(box_frame(name, c, s) for name, c, s in obstacles)
    return SceneGraph.from_frames(frames)


def planar_tip(q: Sequence[float]) -> np.ndarray:
    """The planar arm's tip position for joint values ``q`` (closed form)."""
    angles = np.cumsum(q)
    return np.array(
        [LINK * np.sum(np.cos(angles)), LINK * np.sum(np.sin(angles)), 0.0], dtype=np.float64
    )


@cache
def baxter_scene() -> SceneGraph:
    from tmkit.scene.compose import load_scene

    return load_scene([SCENES / "baxter-blocks.robray"])


def test_planar_arm_forward_kinematics_is_the_closed_form() -> None:
    graph = planar_arm()
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(-math.pi, math.pi, 3)
        config = graph.variables.configuration(q)
        np.testing.assert_allclose(graph.T_world("tip", config)[:3, 3], planar_tip(q), atol=1e-12)


def test_planar_arm_is_free_stretched_and_collides_folded() -> None:
    from tmkit.scene.collision import CollisionChecker

    checker = CollisionChecker(planar_arm())
    assert not checker.in_collision([0.0, 0.0, 0.0])
    assert not checker.in_collision([0.0, 1.5, 0.0])  # adjacent links never touch
    assert checker.in_collision([0.0, 2.9, 2.9])  # the last link folds back onto the first


def test_an_obstacle_blocks_the_stretched_arm() -> None:
    from tmkit.scene.collision import CollisionChecker

    graph = planar_arm([("post", (0.45, 0.0, 0.0), (0.1, 0.1, 0.2))])
    checker = CollisionChecker(graph)
    assert checker.colliding_pairs([0.0, 0.0, 0.0]) == (("link1_body", "post"),)
    assert not checker.in_collision([math.pi / 2, 0.0, 0.0])
