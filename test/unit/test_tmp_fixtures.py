"""A small pick-and-place world for the task–motion tests (imported by the other
``test_tmp_*`` and ``test_semantics_*`` modules), and checks that it is what they assume.

- :func:`scara_scene`: a SCARA arm (a prismatic lift, then three revolute joints about
  z: links of 0.35 m and 0.3 m and a wrist) over a 0.6 × 0.8 m table whose top is at
  z = 0; a finger hangs from the wrist, the grasp frame ``hand`` (z axis down) at its
  end. 5 cm blocks stand on table cells 0.1 m apart (cell (i, j) is 0.45 + 0.1 i,
  0.1 j) or on each other; optional posts rise from the table (0.6 m: the links cannot
  pass them) and stubs stand in cells (4 cm: a block cannot be put there, but the arm
  passes over them; the task does not know them). The arm reaches 0.65 m from its
  axis, so the table's far corners are out of reach.
- :data:`SEMANTICS`: domain semantics for it written against :mod:`tmkit.semantics`
  (the grid-blocksworld domain, every cell a location), as a user would write them.
- :func:`problem`: a :class:`~tmkit.tmp.TmpProblem` from start and goal layouts.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import cache
from pathlib import Path

import numpy as np

from tmkit.scene import Box, Frame, Geometry, Joint, JointKind, Limits, SceneGraph
from tmkit.scene.transforms import from_translation_rpy
from tmkit.semantics import (
    Arm,
    DomainSemantics,
    Semantics,
    allow_touch,
    box_of,
    cartesian,
    end_touch,
    frame,
    frames_of_type,
    grid_index,
    inverse_of,
    mangle,
    motion_to_pose,
    nop,
    reparent,
    tf_abs,
    tf_rel,
    transform,
    translate,
)
from tmkit.task.domain_parser import parse_domain_file
from tmkit.tmp import TmpProblem

REPO = Path(__file__).resolve().parents[2]
DOMAIN = REPO / "config" / "domains" / "grid-blocksworld" / "domain.pddl"
BLOCK = 0.05
TABLE_X = 0.45
CELL = 0.1
LIFT_Z = 0.15  # height of the links at lift = 0
FINGER = 0.14  # the grasp frame is this far below the wrist
APPROACH = 0.06
ARM = Arm("world", "hand", ("finger",))

Layout = Mapping[str, tuple[int, int] | str]  # block -> table cell, or the block below


def _joint(kind: JointKind, variable: str, lower: float, upper: float) -> Joint:
    return Joint(kind, (0.0, 0.0, 1.0), variable, limits=Limits(lower, upper, velocity=1.5))


def _box(name: str, parent: str, center: Sequence[float], size: Sequence[float], *types: str):
    geometry = Geometry(Box(tuple(size)), types=frozenset(types))
    return Frame(name, parent, from_translation_rpy(tuple(center)), geometry=(geometry,))


def cell_position(i: int, j: int) -> tuple[float, float]:
    return (TABLE_X + CELL * i, CELL * j)


def arm_at(x: float, y: float) -> dict[str, float]:
    """Joint values j1, j2 that put the wrist (and the hand below it) over (x, y)."""
    r2 = x * x + y * y
    j2 = math.acos((r2 - 0.35**2 - 0.3**2) / (2 * 0.35 * 0.3))
    j1 = math.atan2(y, x) - math.atan2(0.3 * math.sin(j2), 0.35 + 0.3 * math.cos(j2))
    return {"j1": j1, "j2": j2}


def scara_scene(
    layout: Layout,
    posts: Sequence[tuple[float, float]] = (),
    stubs: Sequence[tuple[int, int]] = (),
) -> SceneGraph:
    """The world of the module docstring with blocks placed by ``layout``."""
    frames = [
        Frame(
            "lift",
            "world",
            from_translation_rpy((0.0, 0.0, LIFT_Z)),
            _joint(JointKind.PRISMATIC, "lift", 0.0, 0.45),
        ),
        Frame("shoulder", "lift", joint=_joint(JointKind.REVOLUTE, "j1", -math.pi, math.pi)),
        _box("upper_arm", "shoulder", (0.175, 0.0, 0.0), (0.29, 0.06, 0.04)),
        Frame(
            "elbow",
            "shoulder",
            from_translation_rpy((0.35, 0.0, 0.0)),
            _joint(JointKind.REVOLUTE, "j2", -2.6, 2.6),
        ),
        _box("forearm", "elbow", (0.15, 0.0, 0.03), (0.26, 0.05, 0.02)),
        Frame(
            "wrist",
            "elbow",
            from_translation_rpy((0.3, 0.0, 0.0)),
            _joint(JointKind.REVOLUTE, "j3", -math.pi, math.pi),
        ),
        _box("finger", "wrist", (0.0, 0.0, -FINGER / 2 - 0.01), (0.03, 0.03, FINGER - 0.02)),
        Frame("hand", "wrist", from_translation_rpy((0.0, 0.0, -FINGER), (math.pi, 0.0, 0.0))),
        _box("table", "world", (TABLE_X, 0.0, -0.01), (0.6, 0.8, 0.02), "surface"),
    ]
    placed: dict[str, str] = {}
    pending = dict(layout)
    while pending:
        progressed = False
        for name, where in list(pending.items()):
            if isinstance(where, tuple):
                x, y = cell_position(*where)
                frames.append(
                    _box(
                        name, "table", (x - TABLE_X, y, 0.01 + BLOCK / 2), (BLOCK,) * 3, "moveable"
                    )
                )
            elif where in placed:
                frames.append(_box(name, where, (0.0, 0.0, BLOCK), (BLOCK,) * 3, "moveable"))
            else:
                continue
            placed[name] = name
            del pending[name]
            progressed = True
        if not progressed:
            raise ValueError(f"blocks on nothing: {sorted(pending)}")
    for k, (x, y) in enumerate(posts):
        frames.append(_box(f"post_{k}", "world", (x, y, 0.3), (0.04, 0.04, 0.6)))
    for i, j in stubs:
        x, y = cell_position(i, j)
        frames.append(_box(f"stub_{i}_{j}", "world", (x, y, 0.02), (0.06, 0.06, 0.04)))
    return SceneGraph.from_frames(frames, allowed=[("finger", "forearm")])


# ---------------------------------------------------------------------- semantics
def _blocks(scene):
    return [f.name for f in frames_of_type(scene, "moveable")]


def _half(scene, name: str) -> float:
    return box_of(frame(scene, name)).dimension[2] / 2.0


def _cells(surface) -> list[tuple[int, int]]:
    box = box_of(surface)
    n_i = int((box.dimension[0] / 2.0 - BLOCK / 2.0) / CELL + 1e-9)
    n_j = int((box.dimension[1] / 2.0 - BLOCK / 2.0) / CELL + 1e-9)
    return [(i, j) for i in range(-n_i, n_i + 1) for j in range(-n_j, n_j + 1)]


def _support(scene, block: str) -> str:
    parent = frame(scene, block).parent
    if frame(scene, parent).isa("surface"):
        T = tf_rel(scene, parent, block)
        return mangle(parent, grid_index(T[0, 3], CELL), grid_index(T[1, 3], CELL))
    return parent


def _locations(scene) -> list[str]:
    return [mangle(s.name, i, j) for s in frames_of_type(scene, "surface") for i, j in _cells(s)]


def _objects(scene):
    return [["BLOCK", *_blocks(scene)], ["LOCATION", *_locations(scene)]]


def _state(scene, config):
    facts, occupied, held = [], set(), None
    for block in _blocks(scene):
        if frame(scene, block).parent == ARM.tip:
            held = block
            facts.append(["HOLDING", block])
        else:
            place = _support(scene, block)
            occupied.add(place)
            facts.append(["=", ["POSITION", block], place])
    facts += [
        ["CLEAR", n] for n in _blocks(scene) + _locations(scene) if n not in occupied and n != held
    ]
    if held is None:
        facts.append(["HANDEMPTY"])
    return facts


def _goal(scene, config):
    return [f for f in _state(scene, config) if f[0] == "="]


def _raised(T, height: float):
    T = np.array(T)
    T[2, 3] += height
    return T


def _pick(scene, config, op):
    block = op[1]
    start = nop(scene, config, op)
    T_grasp = transform(tf_abs(start, block)[:3, 3], rpy=(math.pi, 0.0, 0.0))
    above = motion_to_pose(start, ARM, _raised(T_grasp, APPROACH))
    down = cartesian(allow_touch(above, block, ARM), ARM, T_grasp)
    return translate(reparent(down, block, ARM.tip), ARM, (0.0, 0.0, APPROACH))


def _place(start, block: str, support: str, T_world_block):
    T_hand = T_world_block @ inverse_of(tf_rel(start, ARM.tip, block))
    above = motion_to_pose(start, ARM, _raised(T_hand, APPROACH))
    down = cartesian(above, ARM, T_hand)
    retreat = translate(reparent(down, block, support), ARM, (0.0, 0.0, APPROACH))
    return end_touch(retreat, block, ARM)


def _put_down(scene, config, op):
    block = op[1]
    surface, i, j = op.parts(2)
    start = nop(scene, config, op)
    height = _half(scene, surface) + _half(scene, block) + 0.002
    T = tf_abs(start, surface) @ transform((i * CELL, j * CELL, height))
    return _place(start, block, surface, T)


def _stack(scene, config, op):
    block, below = op[1], op[2]
    start = nop(scene, config, op)
    height = _half(scene, below) + _half(scene, block) + 0.002
    return _place(start, block, below, tf_abs(start, below) @ transform((0.0, 0.0, height)))


def _blocked_by(scene, op, frames):
    return [
        ["=", ["POSITION", n], _support(scene, n)]
        for n in frames
        if n in _blocks(scene) and n != op[1] and frame(scene, n).parent != ARM.tip
    ]


def make_semantics() -> Semantics:
    semantics = Semantics("SCARA blocks (tests)")
    semantics.scene_objects(_objects)
    semantics.scene_state(_state)
    semantics.goal_state(_goal)
    semantics.refine("PICK-UP", "UNSTACK")(_pick)
    semantics.refine("PUT-DOWN")(_put_down)
    semantics.refine("STACK")(_stack)
    semantics.collision_constraint(_blocked_by)
    return semantics


SEMANTICS: DomainSemantics = make_semantics().freeze(__file__)


@cache
def domain():
    return parse_domain_file(DOMAIN)


def problem(
    start: Layout,
    goal: Layout | Sequence[str],
    posts: Sequence[tuple[float, float]] = (),
    stubs: Sequence[tuple[int, int]] = (),
    semantics: DomainSemantics = SEMANTICS,
    **config: float,
) -> TmpProblem:
    """The problem from ``start`` to ``goal``: a layout (the goal scene's) or goal facts
    in PDDL (``["(= (POSITION a) b)"]``)."""
    scene = scara_scene(start, posts, stubs)
    facts = isinstance(goal, Sequence)
    return TmpProblem(
        domain=domain(),
        semantics=semantics,
        start_scene=scene,
        start_config=scene.variables.default().with_values(config),
        goal_scene=None if facts else scara_scene(goal, posts, stubs),  # type: ignore[arg-type]
        goal_facts=tuple(goal) if facts else (),  # type: ignore[arg-type]
    )


def all_cells() -> list[tuple[int, int]]:
    return [(i, j) for i in range(-2, 3) for j in range(-3, 4)]


# ---------------------------------------------------------------------- checks
def test_the_arm_reaches_near_cells_and_not_the_far_corners() -> None:
    scene = scara_scene({})
    hand = scene.T_world("hand", scene.variables.default())
    assert np.allclose(hand[:3, 3], [0.65, 0.0, LIFT_Z - FINGER])
    assert np.allclose(hand[:3, 2], [0.0, 0.0, -1.0])  # z axis down
    assert math.hypot(*cell_position(2, 3)) > 0.65 > math.hypot(*cell_position(-1, 2))


def test_the_start_is_collision_free_and_blocks_rest_on_their_supports() -> None:
    from tmkit.scene.collision import CollisionChecker

    scene = scara_scene({"a": (-1, -1), "b": "a", "c": (0, 2)}, posts=[(0.55, 0.25)])
    config = scene.variables.default()
    assert not CollisionChecker(scene).in_collision(config.vector)
    np.testing.assert_allclose(scene.T_world("b", config)[:3, 3], [0.35, -0.1, 0.075])


def test_arm_at_puts_the_hand_over_the_point() -> None:
    scene = scara_scene({})
    config = scene.variables.default().with_values(arm_at(0.35, -0.1))
    np.testing.assert_allclose(scene.T_world("hand", config)[:3, 3], [0.35, -0.1, 0.01], atol=1e-9)


def test_the_state_names_cells_and_clear_supports() -> None:
    scene = scara_scene({"a": (-1, -1), "b": "a"})
    facts = _state(scene, scene.variables.default())
    assert ["=", ["POSITION", "a"], "table__-1__-1"] in facts
    assert ["=", ["POSITION", "b"], "a"] in facts
    assert ["CLEAR", "b"] in facts and ["CLEAR", "a"] not in facts
    assert ["CLEAR", "table__-1__-1"] not in facts and ["CLEAR", "table__0__0"] in facts
    assert ["HANDEMPTY"] in facts
    assert len(_locations(scene)) == 5 * 7
