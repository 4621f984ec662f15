# Blocks on a table for the Baxter, as a semantics script of the original TMKit
# (Python 2 style, `tmsmtpy` and `aminopy`): it runs unchanged under tmkit's
# compatibility modules. PDDL domain: config/domains/grid-blocksworld/domain.pddl.
#
# As the original's scripts did, every cell of the 0.1 m grid on each `surface` is a
# location (reachable or not: the task-motion loop finds out), and a block is grasped
# at a fixed offset from its frame. On this Baxter model the URDF's finger boxes overlap
# a 5 cm block even wide open, so the hand holds a block from just above it (the
# fingertips HOVER above its top) instead of at its centre.

import math

import aminopy as aa
import tmsmtpy as tm

RESOLUTION = 0.1
FRAME = "end_effector_grasp"
EPSILON = 0.002          # a block is released this far above its support
FINGERTIPS = 0.0185      # the fingertips reach this far below the grasp frame
HOVER = FINGERTIPS + 0.005

DOWN = [1, 0, 0, 0]      # quaternion (x, y, z, w): the hand's z axis down


def half_height(scene, name):
    geom = scene[name].collision[0]
    shape = geom['shape']
    if aa.shape_is_box(shape):
        return shape.dimension[2] / 2
    return 0


def block_half(scene):
    halves = [0.0]

    def add(frame):
        for geom in frame['collision']:
            if aa.shape_is_box(geom.shape):
                halves.append(max(geom.shape.dimension[0], geom.shape.dimension[1]) / 2)

    map(add, tm.collect_frame_type(scene, "moveable"))
    return max(halves)


def map_locations(function, scene):
    half = block_half(scene)
    for frame in tm.collect_frame_type(scene, "surface"):
        name = frame['name']
        for geom in frame['collision']:
            shape = geom['shape']
            if aa.shape_is_box(shape):
                d = shape['dimension']
                ni = int(math.floor((d[0] / 2 - half) / RESOLUTION + 1e-9))
                nj = int(math.floor((d[1] / 2 - half) / RESOLUTION + 1e-9))

                def row(i):
                    map(lambda j: function(name, i, j), range(-nj, nj + 1))

                map(row, range(-ni, ni + 1))


def round_cell(value):
    return int(math.copysign(math.floor(abs(value) / RESOLUTION + 0.5), value))


def location(parent, frame):
    trans = aa.translation(aa.frame_fixed_tf(frame))
    return tm.mangle(parent.name, round_cell(trans[0]), round_cell(trans[1]))


def is_surface(scene, name):
    try:
        return aa.frame_isa(scene[name], "surface")
    except NameError:
        return False


def scene_state(scene, config):
    facts = []
    occupied = {}
    held = []
    moveable = tm.collect_frame_type(scene, "moveable")
    for child in moveable:
        name = child.name
        parent_name = child['parent']
        if parent_name == FRAME:
            facts.append(["HOLDING", name])
            held.append(name)
        elif is_surface(scene, parent_name):
            where = location(scene[parent_name], child)
            facts.append(["=", ["POSITION", name], where])
            occupied[where] = True
        else:
            facts.append(["=", ["POSITION", name], parent_name])
            occupied[parent_name] = True

    def clear(name):
        if name not in occupied and name not in held:
            facts.append(["CLEAR", name])

    map(clear, [f.name for f in moveable])
    map_locations(lambda surface, i, j: clear(tm.mangle(surface, i, j)), scene)
    if not held:
        facts.append(["HANDEMPTY"])
    return facts


def goal_state(scene, config):
    return filter(lambda fact: fact[0] == "=", scene_state(scene, config))


def objects(scene):
    moveable = []
    map(lambda frame: moveable.append(frame.name), tm.collect_frame_type(scene, "moveable"))
    locations = []

    def add_location(name, i, j):
        locations.append(tm.mangle(name, i, j))

    map_locations(add_location, scene)
    return [["BLOCK", moveable], ["LOCATION", locations]]


def motion_plan(op, frame, goal):
    scene = op.final_scene
    sub_scenegraph = aa.scene_chain(scene, "right_arm_mount", frame)
    return tm.op_motion(op, sub_scenegraph, goal)


def pick(op, obj):
    g_tf_o = tm.op_tf_abs(op, obj)
    above = aa.tf2(DOWN, [0, 0, half_height(op.final_scene, obj) + HOVER])
    mp = motion_plan(op, FRAME, aa.mul(aa.tf2(1, aa.translation(g_tf_o)), above))
    return tm.op_reparent(mp, FRAME, obj)


def place_tf(op, obj, dst_frame, g_tf_o):
    o_tf_e = tm.op_tf_rel(op, obj, FRAME)
    mp = motion_plan(op, FRAME, aa.mul(g_tf_o, o_tf_e))
    return tm.op_reparent(mp, dst_frame, obj)


def op_pick_up(scene, config, op):
    (a, obj, src, i, j) = op
    nop = tm.op_nop(scene, config)
    return pick(nop, obj)


def op_unstack(scene, config, op):
    (a, obj, src) = op
    nop = tm.op_nop(scene, config)
    return pick(nop, obj)


def op_put_down(scene, config, op):
    (a, obj, dst, i, j) = op
    nop = tm.op_nop(scene, config)
    x = i * RESOLUTION
    y = j * RESOLUTION
    z = half_height(scene, obj) + half_height(scene, dst) + EPSILON
    g_tf_d = tm.op_tf_abs(nop, dst)
    d_tf_o = aa.tf2(1, [x, y, z])
    return place_tf(nop, obj, dst, aa.mul(g_tf_d, d_tf_o))


def op_stack(scene, config, op):
    (a, obj, dst) = op
    nop = tm.op_nop(scene, config)
    g_tf_d = tm.op_tf_abs(nop, dst)
    d_tf_o = aa.tf2(1, [0, 0, half_height(scene, obj) + half_height(scene, dst) + EPSILON])
    return place_tf(nop, obj, dst, aa.mul(g_tf_d, d_tf_o))


def collision_constraint(scene, op, frames):
    facts = []
    blocks = [f.name for f in tm.collect_frame_type(scene, "moveable")]
    for name in frames:
        if name in blocks and name != op[1] and scene[name].parent != FRAME:
            parent = scene[name]['parent']
            if is_surface(scene, parent):
                facts.append(["=", ["POSITION", name], location(scene[parent], scene[name])])
            else:
                facts.append(["=", ["POSITION", name], parent])
    return facts


tm.bind_scene_state(scene_state)
tm.bind_goal_state(goal_state)
tm.bind_scene_objects(objects)
tm.bind_refine_operator(op_pick_up, "PICK-UP")
tm.bind_refine_operator(op_put_down, "PUT-DOWN")
tm.bind_refine_operator(op_stack, "STACK")
tm.bind_refine_operator(op_unstack, "UNSTACK")
tm.bind_collision_constraint(collision_constraint)
