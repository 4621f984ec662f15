"""Setting a table with both arms of the Baxter: the domain semantics of the table demo,
for the PDDL domain config/domains/table/domain.pddl (PICK and PLACE by an ARM; an item
is AT a spot).

Task objects: the arms `left` and `right`; each `moveable` frame is an ITEM, a GLASS if
its geometry is of type `glass`, a BOWL if `bowl`; each frame of type `spot` (a shelf
slot, or the glass or bowl spot of a place setting) is a LOCATION. An item stands on a
spot when its frame is a child of the spot's.

Facts: (AT item spot); (CLEAR spot) for each spot with nothing on it; (HOLDING arm
item) for an item under an arm's grasp frame, (HANDEMPTY arm) otherwise; (REACHES arm
spot) for each spot on the arm's side of the robot (y of the same sign as its shoulder's
in `base`; the arms never cross) within REACH of its shoulder, horizontally; (FITS item
spot): shelf slots take any item, glass spots glasses, bowl spots bowls. The goal: where
each item of the goal scene stands.

Refinement (grasps from above, the hand's z axis down; the fingers close along the
hand's y axis):
- PICK: the hand opens if it is not open, a free motion to APPROACH above a grasp, a
  straight descent (the open fingers clear of the item: the check sees a finger that
  would land on a bowl's bottom), the grasp (the item is reparented under the arm's
  grasp frame; the controller closes the fingers, which may touch the item's parts from
  now on until the release), a straight lift. Grasps: each part of type `grip` at most
  MAX_GRIP across where the fingers close (a square glass: across two faces, GRIP_DEPTH
  below its rim; a bowl's wall: pinched across its thickness, GRIP_DEPTH below the rim),
  nearest the shoulder and the hand's current yaw first, ATTEMPTS of them.
- PLACE: a free motion to APPROACH above the place, a straight descent, the release (the
  item is reparented under the spot, CLEARANCE above it), a straight retreat, and the
  fingers' contacts with the item end. An item keeps its grasp; it may turn about the
  vertical by its symmetry (a round item by eighth turns, a square glass or bowl by
  quarter turns), the turns nearest the hand's current yaw first.

The collision constraint forbids a failed operator wherever the other items it collided
with stand now; when it hit no other item it forbids the operator in every state, for
the horizon being searched.
"""

import math
from typing import NamedTuple

from tmkit.scene.geometry import Box, Cylinder
from tmkit.semantics import (
    Arm,
    Fragment,
    RefinementError,
    Semantics,
    allow_touch,
    angle_between,
    cartesian,
    end_touch,
    failed,
    frame,
    frames_of_type,
    inverse_of,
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

APPROACH = 0.08  # m: straight approach, lift and retreat
CLEARANCE = 0.002  # m: an item is released this far above its spot
REACH = 0.85  # m: horizontal reach of a hand from its shoulder, grasping from above
MAX_GRIP = 0.044  # m: widest part the fingers close on (they open to 4.8 cm)
GRIP_DEPTH = 0.025  # m: the fingertips' centre below the top of the part they grip
ATTEMPTS = 3  # grasps or placements tried per operator
YAW_COST = 0.05  # m per rad: how a turn of the hand weighs against the reach to a grasp
ROBOT_BASE = "base"


class Hand(NamedTuple):
    """One arm of the robot: the chain to its grasp frame (with the finger links that
    touch what it grips), the chain that opens its fingers, the finger variable, and the
    shoulder frame its reach is measured from."""

    arm: Arm
    fingers: Arm
    finger: str
    shoulder: str


def _finger_links(prefix):
    return tuple(f"{prefix}_gripper_{side}_finger{tip}" for side in "lr" for tip in ("", "_tip"))


HANDS = {
    "left": Hand(
        Arm("left_arm_mount", "left_end_effector_grasp", _finger_links("l")),
        Arm("left_gripper_base_link", "l_gripper_l_finger"),
        "l_gripper_l_finger_joint",  # the other left finger is its mimic
        "left_s0",
    ),
    "right": Hand(
        Arm("right_arm_mount", "end_effector_grasp", _finger_links("r")),
        Arm("right_gripper_base_link", "r_gripper_l_finger"),
        "r_gripper_l_finger_joint",
        "right_s0",
    ),
}

semantics = Semantics("setting a table, Baxter both arms")


# ------------------------------------------------------------------ scene queries
def items(scene):
    return [f.name for f in frames_of_type(scene, "moveable")]


def spots(scene):
    return [f.name for f in frames_of_type(scene, "spot")]


def arms(scene):
    """The arms of ``HANDS`` whose chains the scene has."""
    return [name for name, hand in HANDS.items() if hand.arm.tip in scene]


def parts(scene, item):
    """The frames of ``item`` that carry geometry: its own and its descendants'."""
    names = (item, *scene.descendants(item))
    return [n for n in names if frame(scene, n).geometry]


def item_of(scene, name):
    """The item a frame belongs to (itself or its nearest `moveable` ancestor), or None."""
    for candidate in (name, *scene.ancestors(name)):
        if candidate in scene and frame(scene, candidate).isa("moveable"):
            return candidate
    return None


def holder(scene, item):
    """The arm holding ``item``, or None."""
    parent = frame(scene, item).parent
    return next((a for a in arms(scene) if HANDS[a].arm.tip == parent), None)


def position(scene, item):
    """The spot ``item`` stands on (it is not held)."""
    parent = frame(scene, item).parent
    if not frame(scene, parent).isa("spot"):
        raise ValueError(
            f"item '{item}' stands on '{parent}', which is not a spot (a frame of type spot)"
        )
    return parent


def reaches(scene, arm, spot):
    """Whether ``arm`` works at ``spot``: on its side of the robot, within REACH of its
    shoulder horizontally."""
    shoulder = tf_rel(scene, ROBOT_BASE, HANDS[arm].shoulder)[:3, 3]
    point = tf_rel(scene, ROBOT_BASE, spot)[:3, 3]
    same_side = point[1] * shoulder[1] >= 0.0
    return same_side and math.hypot(*(point - shoulder)[:2]) <= REACH


def kind(scene, item):
    f = frame(scene, item)
    return "GLASS" if f.isa("glass") else "BOWL" if f.isa("bowl") else "ITEM"


def fits(scene, item, spot):
    s = frame(scene, spot)
    wanted = {"GLASS": "glass_spot", "BOWL": "bowl_spot"}.get(kind(scene, item))
    return s.isa("shelf_slot") or (wanted is not None and s.isa(wanted))


def _extent(geometry):
    """Half height (z) and the half widths in x and y of an upright shape, m."""
    shape = geometry.shape
    if isinstance(shape, Box):
        return shape.dimension[2] / 2.0, shape.dimension[0] / 2.0, shape.dimension[1] / 2.0
    if isinstance(shape, Cylinder):
        return shape.height / 2.0, shape.radius, shape.radius
    raise ValueError(f"a {type(shape).__name__} item part: only boxes and cylinders are known")


def rest_height(scene, item):
    """The height of ``item``'s frame above the surface it stands on: how far its lowest
    collision geometry reaches below it, m."""
    lows = []
    for name in parts(scene, item):
        T_item_part = tf_rel(scene, item, name)
        for g in frame(scene, name).collision_geometry:
            half_z = _extent(g)[0]
            lows.append((T_item_part @ g.T_frame_geometry)[2, 3] - half_z)
    if not lows:
        raise ValueError(f"item '{item}' has no collision geometry")
    return -min(lows)


def grips(where, item):
    """The top-down grasps of ``item`` (in a scene or at the end of a fragment) as
    (point, yaws): a point (world, m) GRIP_DEPTH below the top of each part of type
    `grip` that the fingers close around, and the hand yaws (rad) that close them across
    it (a round part: every eighth turn; a box: across each of its horizontal axes at
    most MAX_GRIP long)."""
    scene = where.final_scene if isinstance(where, Fragment) else where
    found = []
    for name in parts(scene, item):
        for g in frame(scene, name).collision_geometry:
            if not g.isa("grip"):
                continue
            T = tf_abs(where, name) @ g.T_frame_geometry
            half_z, half_x, half_y = _extent(g)
            point = T[:3, 3] + T[:3, 2] * (half_z - GRIP_DEPTH)
            yaw = yaw_of(T)
            if isinstance(g.shape, Cylinder):
                if 2.0 * half_x <= MAX_GRIP:
                    found.append((point, [yaw + k * math.pi / 4.0 for k in range(8)]))
            else:  # a box: the hand's y axis (closing) across each axis narrow enough
                yaws = []
                for half, across in ((half_x, yaw), (half_y, yaw + math.pi / 2.0)):
                    if 2.0 * half <= MAX_GRIP:
                        yaws += [across + math.pi / 2.0, across - math.pi / 2.0]
                if yaws:
                    found.append((point, yaws))
    return found


def turns(scene, item):
    """The turns about the vertical that leave ``item`` looking the same, rad."""
    own = frame(scene, item).collision_geometry
    step = math.pi / 4.0 if own and isinstance(own[0].shape, Cylinder) else math.pi / 2.0
    return [k * step for k in range(round(2.0 * math.pi / step))]


# ------------------------------------------------------------------ task state
@semantics.scene_objects
def objects(scene):
    groups = {"GLASS": [], "BOWL": [], "ITEM": []}
    for item in items(scene):
        groups[kind(scene, item)].append(item)
    named = [[k, *v] for k, v in groups.items() if v]
    return [["ARM", *arms(scene)], *named, ["LOCATION", *spots(scene)]]


@semantics.scene_state
def state(scene, config):
    facts = []
    occupied = set()
    holding = set()
    for item in items(scene):
        arm = holder(scene, item)
        if arm is not None:
            holding.add(arm)
            facts.append(["HOLDING", arm, item])
            continue
        spot = position(scene, item)
        occupied.add(spot)
        facts.append(["AT", item, spot])
    for spot in spots(scene):
        if spot not in occupied:
            facts.append(["CLEAR", spot])
        for arm in arms(scene):
            if reaches(scene, arm, spot):
                facts.append(["REACHES", arm, spot])
        for item in items(scene):
            if fits(scene, item, spot):
                facts.append(["FITS", item, spot])
    facts.extend(["HANDEMPTY", arm] for arm in arms(scene) if arm not in holding)
    return facts


@semantics.goal_state
def goal(scene, config):
    return [["AT", item, position(scene, item)] for item in items(scene) if not holder(scene, item)]


# ------------------------------------------------------------------ refinement
def open_hand(start, hand):
    """``start``, then ``hand`` opening wide if it is not open already."""
    wide = start.final_scene.variables[hand.finger].upper
    if start.final_config[hand.finger] >= wide - 1e-6:
        return start
    return motion_to_configuration(start, hand.fingers, {hand.finger: wide})


def grasp_poses(where, hand, item):
    """The hand poses gripping ``item``, the best first: nearest the shoulder, then the
    least turn of the hand from its current yaw."""
    shoulder = tf_abs(where, hand.shoulder)[:3, 3]
    yaw_now = yaw_of(tf_abs(where, hand.arm.tip))
    scored = []
    for point, yaws in grips(where, item):
        reach = math.hypot(*(point - shoulder)[:2])
        for yaw in yaws:
            scored.append((reach + YAW_COST * angle_between(yaw, yaw_now), top_down(point, yaw)))
    scored.sort(key=lambda pair: pair[0])
    return [T for _, T in scored]


def touching(where, hand, item):
    """``where``, from which the fingers may touch every part of ``item`` (the contacts of
    a grasp: the controller closes the fingers on it)."""
    for part in parts(where.final_scene, item):
        where = allow_touch(where, part, hand.arm)
    return where


def pick(start, arm, item):
    hand = HANDS[arm]
    start = open_hand(start, hand)
    failures = []
    for T_grasp in grasp_poses(start, hand, item)[:ATTEMPTS]:
        try:
            above = motion_to_pose(start, hand.arm, raised(T_grasp, APPROACH))
            down = touching(cartesian(above, hand.arm, T_grasp), hand, item)
            held = reparent(down, item, hand.arm.tip)
            return translate(held, hand.arm, (0.0, 0.0, APPROACH))
        except RefinementError as failure:
            failures.append(failure)
    if not failures:
        raise RefinementError(f"{item} has no part the fingers can close around")
    raise failed(f"cannot pick up {item} with the {arm} arm", failures)


def place_poses(where, hand, item, spot):
    """The hand poses putting ``item`` on ``spot``, the least turn of the hand first."""
    scene = where.final_scene
    T_item_hand = inverse_of(tf_rel(where, hand.arm.tip, item))
    T_spot = tf_abs(where, spot) @ transform((0.0, 0.0, rest_height(scene, item) + CLEARANCE))
    yaw_now = yaw_of(tf_abs(where, hand.arm.tip))
    poses = [T_spot @ transform(rpy=(0.0, 0.0, turn)) @ T_item_hand for turn in turns(scene, item)]
    return sorted(poses, key=lambda T: angle_between(yaw_of(T), yaw_now))


def place(start, arm, item, spot):
    hand = HANDS[arm]
    start = touching(start, hand, item)  # already, unless the plan starts with it held
    failures = []
    for T_hand in place_poses(start, hand, item, spot)[:ATTEMPTS]:
        try:
            above = motion_to_pose(start, hand.arm, raised(T_hand, APPROACH))
            down = cartesian(above, hand.arm, T_hand)
            released = reparent(down, item, spot)
            retreat = translate(released, hand.arm, (0.0, 0.0, APPROACH))
            for part in parts(retreat.final_scene, item):
                retreat = end_touch(retreat, part, hand.arm)
            return retreat
        except RefinementError as failure:
            failures.append(failure)
    raise failed(f"cannot place {item} on {spot} with the {arm} arm", failures)


@semantics.refine("PICK")
def pick_up(scene, config, op):
    return pick(nop(scene, config, op), op[1], op[2])


@semantics.refine("PLACE")
def put_down(scene, config, op):
    return place(nop(scene, config, op), op[1], op[2], op[3])


# ------------------------------------------------------------------ constraints
@semantics.collision_constraint
def blocked_by(scene, op, frames):
    moved = op[2]
    facts = []
    for name in frames:
        item = item_of(scene, name) if name in scene else None
        if item is None or item == moved or holder(scene, item) is not None:
            continue
        fact = ["AT", item, position(scene, item)]
        if fact not in facts:
            facts.append(fact)
    return facts
