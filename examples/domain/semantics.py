"""The worked example's semantics: the task state of a scene, and how PICK and PLACE
become motion of the Baxter's right arm (grasps from above).

Objects: each `moveable` frame is an OBJECT, each `spot` frame a PLACE. Facts: (AT o p)
for an object resting on a place, (HOLDING o) for one in the hand, (FREE p) for a place
with nothing on it, (HANDEMPTY) when the hand holds nothing.
"""

import math

from tmkit.semantics import (
    Arm,
    RefinementError,
    Semantics,
    allow_touch,
    box_of,
    cartesian,
    end_touch,
    frame,
    frames_of_type,
    inverse_of,
    motion_to_pose,
    nop,
    reparent,
    tf_abs,
    tf_rel,
    transform,
    translate,
)

APPROACH = 0.08  # m above the grasp or placement, reached by a straight motion
CLEARANCE = 0.002  # m above its place an object is released
FINGERS = (
    "r_gripper_l_finger",
    "r_gripper_l_finger_tip",
    "r_gripper_r_finger",
    "r_gripper_r_finger_tip",
)
RIGHT = Arm("right_arm_mount", "end_effector_grasp", FINGERS)

semantics = Semantics("objects on coasters, Baxter right arm")


def objects_in(scene):
    return [f.name for f in frames_of_type(scene, "moveable")]


def places_in(scene):
    return [f.name for f in frames_of_type(scene, "spot")]


def height_of(scene, name):
    return box_of(frame(scene, name)).dimension[2]


@semantics.scene_objects
def objects(scene):
    return [["OBJECT", *objects_in(scene)], ["PLACE", *places_in(scene)]]


@semantics.scene_state
def state(scene, config):
    facts, taken = [], set()
    held = [o for o in objects_in(scene) if frame(scene, o).parent == RIGHT.tip]
    for o in objects_in(scene):
        if o not in held:
            facts.append(["AT", o, frame(scene, o).parent])
            taken.add(frame(scene, o).parent)
    facts += [["FREE", p] for p in places_in(scene) if p not in taken]
    facts += [["HOLDING", o] for o in held] or [["HANDEMPTY"]]
    return facts


@semantics.goal_state
def goal(scene, config):
    return [["AT", o, frame(scene, o).parent] for o in objects_in(scene)]


def above(T, height):
    return transform((0.0, 0.0, height)) @ T  # raised in the world frame


@semantics.refine("PICK")
def pick(scene, config, op):
    start = nop(scene, config, op)
    obj = op[1]
    T_world_obj = tf_abs(start, obj)
    T_grasp = transform(T_world_obj[:3, 3], rpy=(math.pi, 0.0, 0.0))  # hand's z axis down
    reached = motion_to_pose(start, RIGHT, above(T_grasp, APPROACH))
    down = cartesian(allow_touch(reached, obj, RIGHT), RIGHT, T_grasp)
    held = reparent(down, obj, RIGHT.tip)
    return translate(held, RIGHT, (0.0, 0.0, APPROACH))


@semantics.refine("PLACE")
def place(scene, config, op):
    start = nop(scene, config, op)
    obj, where = op[1], op[2]
    rest = (height_of(scene, where) + height_of(scene, obj)) / 2 + CLEARANCE
    T_world_obj = tf_abs(start, where) @ transform((0.0, 0.0, rest))
    T_world_hand = T_world_obj @ inverse_of(tf_rel(start, RIGHT.tip, obj))
    try:
        reached = motion_to_pose(start, RIGHT, above(T_world_hand, APPROACH))
    except RefinementError as failure:
        raise RefinementError(f"cannot reach above {where}: {failure.message}") from None
    down = cartesian(reached, RIGHT, T_world_hand)
    released = reparent(down, obj, where)
    return end_touch(translate(released, RIGHT, (0.0, 0.0, APPROACH)), obj, RIGHT)
