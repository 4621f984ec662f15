"""Blocks on a table, picked and placed by the Baxter's right arm: the domain semantics
of the Sussman and blocksworld demos, for the PDDL domain
config/domains/grid-blocksworld/domain.pddl (PICK-UP, PUT-DOWN, STACK, UNSTACK; a
block's POSITION is a table location or another block).

Task objects: each frame whose geometry is `moveable` is a BLOCK. Each cell of a 0.1 m
grid on every `surface` is a LOCATION named SURFACE__i__j (a block at (x, y) on the
surface is in cell (round(x / 0.1), round(y / 0.1))), if a block fits in it and the
right hand can put one there from above: within REACH of the right shoulder,
horizontally. Cells that hold a block are locations too, reachable or not.

Facts: (= (POSITION b) s) for each block b on a support s, (CLEAR s) for each block and
location with nothing on it, (HOLDING b) for a block in the right hand, (HANDEMPTY)
otherwise. The goal: the POSITION of each block of the goal scene.

Refinement (one arm, grasps from above with the hand's z axis down):
- PICK-UP, UNSTACK: the hand opens if it is not open, a free motion to APPROACH above
  the block, a straight descent (the fingers may touch the block: the URDF's finger
  boxes overlap a 5 cm block even wide open), the grasp (the block is reparented under
  the grasp frame; the controller closes the fingers), a straight lift.
- PUT-DOWN, STACK: a free motion to APPROACH above the place, a straight descent, the
  release (the block is reparented under its support, CLEARANCE above it), a straight
  retreat, and the fingers' contacts with the block end.
Cubes are symmetric under quarter turns: grasps and placements try the two quarter
turns of the hand nearest its current yaw.

The collision constraint forbids a failed operator wherever the blocks it collided
with are where they are now; when it hit no other block (out of reach, or only the
table and the robot in the way) it forbids the operator in every state, for the
horizon being searched.
"""

import math

import numpy as np

from tmkit.semantics import (
    Arm,
    RefinementError,
    Semantics,
    allow_touch,
    angle_between,
    box_of,
    cartesian,
    end_touch,
    failed,
    frame,
    frames_of_type,
    grid_index,
    inverse_of,
    mangle,
    motion_to_configuration,
    motion_to_pose,
    nop,
    raised,
    reparent,
    tf_abs,
    tf_rel,
    top_down,
    transform,
    translate,
    yaw_of,
)

RESOLUTION = 0.1  # m: the grid of table locations
APPROACH = 0.08  # m: straight approach, lift and retreat
CLEARANCE = 0.002  # m: a block is released this far above its support
REACH = 0.80  # m: horizontal reach of the right hand from its shoulder, grasping from above
SHOULDER = "right_s0"
FINGERS = (
    "r_gripper_l_finger",
    "r_gripper_l_finger_tip",
    "r_gripper_r_finger",
    "r_gripper_r_finger_tip",
)
RIGHT = Arm("right_arm_mount", "end_effector_grasp", FINGERS)
FINGER = "r_gripper_l_finger_joint"  # both right fingers follow it (the other is a mimic)
HAND = Arm("right_gripper_base_link", "r_gripper_l_finger")
ATTEMPTS = 2  # quarter turns of the hand tried per grasp or placement

semantics = Semantics("blocks on a table, Baxter right arm")


# ------------------------------------------------------------------ scene queries
def blocks(scene):
    return [f.name for f in frames_of_type(scene, "moveable")]


def half_height(scene, name):
    box = box_of(frame(scene, name))
    if box is None:
        raise ValueError(f"'{name}' has no box geometry: cannot tell how tall it is")
    return box.dimension[2] / 2.0


def block_half_width(scene):
    widths = [box_of(f) for f in frames_of_type(scene, "moveable")]
    return max([max(b.dimension[0], b.dimension[1]) / 2.0 for b in widths if b] + [0.0])


def cells(scene, surface):
    """The cells (i, j) of ``surface`` a block fits in and the hand reaches."""
    box = box_of(surface)
    if box is None:
        return []
    half = block_half_width(scene)
    shoulder = tf_abs(scene, SHOULDER)[:3, 3] if SHOULDER in scene else None
    T_surface = tf_abs(scene, surface.name)
    n_i = int(math.floor((box.dimension[0] / 2.0 - half) / RESOLUTION + 1e-9))
    n_j = int(math.floor((box.dimension[1] / 2.0 - half) / RESOLUTION + 1e-9))
    found = []
    for i in range(-n_i, n_i + 1):
        for j in range(-n_j, n_j + 1):
            point = (T_surface @ np.array([i * RESOLUTION, j * RESOLUTION, 0.0, 1.0]))[:3]
            if shoulder is None or math.hypot(*(point - shoulder)[:2]) <= REACH:
                found.append((i, j))
    return found


def cell_of(scene, surface, block):
    T = tf_rel(scene, surface, block)
    return mangle(surface, grid_index(T[0, 3], RESOLUTION), grid_index(T[1, 3], RESOLUTION))


def support_of(scene, block):
    """The POSITION of a block not in the hand: a location or the block below."""
    parent = frame(scene, block).parent
    support = frame(scene, parent)
    if support.isa("surface"):
        return cell_of(scene, parent, block)
    if support.isa("moveable"):
        return parent
    raise ValueError(f"block '{block}' rests on '{parent}', which is neither a surface nor a block")


def locations(scene):
    names = [
        mangle(s.name, i, j) for s in frames_of_type(scene, "surface") for i, j in cells(scene, s)
    ]
    for block in blocks(scene):
        if frame(scene, block).parent != RIGHT.tip:
            place = support_of(scene, block)
            if place not in blocks(scene) and place not in names:
                names.append(place)
    return names


# ------------------------------------------------------------------ task state
@semantics.scene_objects
def objects(scene):
    return [["BLOCK", *blocks(scene)], ["LOCATION", *locations(scene)]]


@semantics.scene_state
def state(scene, config):
    facts = []
    occupied = set()
    held = None
    for block in blocks(scene):
        if frame(scene, block).parent == RIGHT.tip:
            held = block
            facts.append(["HOLDING", block])
            continue
        place = support_of(scene, block)
        facts.append(["=", ["POSITION", block], place])
        occupied.add(place)
    for name in blocks(scene) + locations(scene):
        if name not in occupied and name != held:
            facts.append(["CLEAR", name])
    if held is None:
        facts.append(["HANDEMPTY"])
    return facts


@semantics.goal_state
def goal(scene, config):
    return [
        ["=", ["POSITION", block], support_of(scene, block)]
        for block in blocks(scene)
        if frame(scene, block).parent != RIGHT.tip
    ]


# ------------------------------------------------------------------ refinement
def by_hand_yaw(where, poses):
    """``poses`` of the hand, the nearest to the hand's current yaw first."""
    yaw = yaw_of(tf_abs(where, RIGHT.tip))
    return sorted(poses, key=lambda T: angle_between(yaw_of(T), yaw))[:ATTEMPTS]


def open_hand(start):
    """``start``, then the right hand opening wide if it is not open already."""
    wide = start.final_scene.variables[FINGER].upper
    if start.final_config[FINGER] >= wide - 1e-6:
        return start
    return motion_to_configuration(start, HAND, {FINGER: wide})


def pick(start, block):
    start = open_hand(start)
    T_block = tf_abs(start, block)
    turns = [yaw_of(T_block) + k * math.pi / 2.0 for k in range(4)]
    failures = []
    for T_grasp in by_hand_yaw(start, [top_down(T_block[:3, 3], yaw) for yaw in turns]):
        try:
            above = motion_to_pose(start, RIGHT, raised(T_grasp, APPROACH))
            down = cartesian(allow_touch(above, block, RIGHT), RIGHT, T_grasp)
            held = reparent(down, block, RIGHT.tip)
            return translate(held, RIGHT, (0.0, 0.0, APPROACH))
        except RefinementError as failure:
            failures.append(failure)
    raise failed(f"cannot pick up {block}", failures)


def place(start, block, support, T_world_block):
    T_block_hand = inverse_of(tf_rel(start, RIGHT.tip, block))
    turns = [T_world_block @ transform(rpy=(0.0, 0.0, k * math.pi / 2.0)) for k in range(4)]
    failures = []
    for T_hand in by_hand_yaw(start, [T @ T_block_hand for T in turns]):
        try:
            above = motion_to_pose(start, RIGHT, raised(T_hand, APPROACH))
            down = cartesian(above, RIGHT, T_hand)
            released = reparent(down, block, support)
            retreat = translate(released, RIGHT, (0.0, 0.0, APPROACH))
            return end_touch(retreat, block, RIGHT)
        except RefinementError as failure:
            failures.append(failure)
    raise failed(f"cannot place {block} on {support}", failures)


@semantics.refine("PICK-UP", "UNSTACK")
def pick_up(scene, config, op):
    return pick(nop(scene, config, op), op[1])


@semantics.refine("PUT-DOWN")
def put_down(scene, config, op):
    block = op[1]
    surface, i, j = op.parts(2)
    start = nop(scene, config, op)
    height = half_height(scene, surface) + half_height(scene, block) + CLEARANCE
    T_target = tf_abs(start, surface) @ transform((i * RESOLUTION, j * RESOLUTION, height))
    return place(start, block, surface, T_target)


@semantics.refine("STACK")
def stack(scene, config, op):
    block, below = op[1], op[2]
    start = nop(scene, config, op)
    height = half_height(scene, below) + half_height(scene, block) + CLEARANCE
    return place(start, block, below, tf_abs(start, below) @ transform((0.0, 0.0, height)))


# ------------------------------------------------------------------ constraints
@semantics.collision_constraint
def blocked_by(scene, op, frames):
    moved = op[1]
    facts = []
    for name in frames:
        if name in blocks(scene) and name != moved and frame(scene, name).parent != RIGHT.tip:
            facts.append(["=", ["POSITION", name], support_of(scene, name)])
    return facts
