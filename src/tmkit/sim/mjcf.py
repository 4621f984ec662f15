"""The MJCF text of a body plan (:mod:`tmkit.sim.layout`): a pure function, no MuJoCo.

The model it writes:

* physics: ``options.timestep`` (1 ms) with the ``implicitfast`` integrator; a floor
  plane (placed below the scene after compiling, :mod:`tmkit.sim.model`);
* geometry in three groups: 0 drawn and colliding, 1 colliding only (the robot's
  collision primitives), 2 drawn only (the robot's meshes); masses come from group 0–1
  where a body has no inertia of its own;
* links: a hinge or slide joint with the joint's limits and armature, gravity
  compensation, and a position servo (kp, kv from ``options.gains``; force range the
  URDF effort); mimic joints get their own servo, driven from the variable they follow;
* objects: free bodies with density and friction from the options;
* a site per scene frame (group 5, not drawn), so every frame's pose can be read;
* a weld per object, off: a grasp points it at the grasping link (``eq_obj1id``), sets
  the relative pose and switches it on;
* contact exclusions for the robot's allowed collisions;
* a keyframe ``start``, filled with the start configuration and the objects' start
  poses after compiling (MuJoCo's qpos order is known only then).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from xml.etree import ElementTree as ET

import numpy as np

from tmkit.scene.frame import Joint, JointKind
from tmkit.scene.geometry import Box, Cone, Cylinder, Grid, Mesh, Sphere
from tmkit.scene.transforms import Transform, to_translation_quaternion
from tmkit.sim.layout import BodyKind, BodyPlan, ModelLayout, PlacedGeometry
from tmkit.sim.options import SimOptions

GROUP_BOTH, GROUP_COLLISION, GROUP_VISUAL, GROUP_SITES = 0, 1, 2, 5
CONE_SEGMENTS = 32
START_KEY = "start"
OVERVIEW_CAMERA = "overview"
FLOOR = "tmkit:floor"  # a static body and its plane (no scene frame has a colon)


def weld_name(obj: str) -> str:
    return f"grasp:{obj}"


def geom_name(placed: PlacedGeometry) -> str:
    return f"{placed.frame}/{placed.index}"


def mesh_asset_name(sha256: str, scale: Sequence[float]) -> str:
    return f"mesh:{sha256[:20]}:{':'.join(_num(s) for s in scale)}"


def write_mjcf(
    layout: ModelLayout,
    options: SimOptions,
    mesh_files: Mapping[tuple[str, int], tuple[str, str]],
) -> str:
    """The MJCF of ``layout``. ``mesh_files`` maps (frame, geometry index) of every mesh
    geometry to (its converted file, its content digest)."""
    root = ET.Element("mujoco", model="tmkit")
    ET.SubElement(
        root,
        "compiler",
        angle="radian",
        autolimits="true",
        balanceinertia="true",
        inertiafromgeom="auto",
        inertiagrouprange=f"{GROUP_BOTH} {GROUP_COLLISION}",
        boundmass="1e-4",
        boundinertia="1e-8",
    )
    ET.SubElement(root, "option", timestep=_num(options.timestep), integrator=options.integrator)
    visual = ET.SubElement(root, "visual")
    width, height = options.max_image_size
    ET.SubElement(visual, "global", offwidth=str(width), offheight=str(height))
    ET.SubElement(visual, "quality", shadowsize="4096")
    ET.SubElement(visual, "headlight", ambient="0.35 0.35 0.35", diffuse="0.5 0.5 0.5")
    asset = ET.SubElement(root, "asset")
    texture = {"name": "grid", "type": "2d", "builtin": "checker", "width": "512", "height": "512"}
    ET.SubElement(asset, "texture", {**texture, "rgb1": "0.82 0.82 0.8", "rgb2": "0.72 0.72 0.7"})
    ET.SubElement(asset, "material", name="floor", texture="grid", texrepeat="8 8")
    world = ET.SubElement(root, "worldbody")
    sun = {"name": "sun", "directional": "true", "castshadow": "true", "pos": "0 0 4"}
    ET.SubElement(world, "light", {**sun, "dir": "0.3 0.2 -1", "diffuse": "0.6 0.6 0.6"})
    floor = ET.SubElement(world, "body", name=FLOOR)  # moved under the scene after compiling
    plane = {"name": FLOOR, "type": "plane", "size": "0 0 0.05", "material": "floor"}
    ET.SubElement(floor, "geom", {**plane, "friction": _nums(options.friction)})
    ET.SubElement(world, "camera", name=OVERVIEW_CAMERA, mode="fixed")  # placed after compiling
    meshes: dict[str, ET.Element] = {}
    elements: dict[str | None, ET.Element] = {None: world}
    for body in layout.bodies:
        elements[body.name] = _body(elements[body.parent], body, options, mesh_files, asset, meshes)
    _servos(ET.SubElement(root, "actuator"), layout, options)
    contact = ET.SubElement(root, "contact")
    for a, b in layout.excluded:
        ET.SubElement(contact, "exclude", body1=a, body2=b)
    equality = ET.SubElement(root, "equality")
    solref = _nums(options.weld_solref)
    for obj in layout.objects:  # body1 (the world here) becomes the grasping link
        weld = {"name": weld_name(obj), "body1": "world", "body2": obj}
        weld.update(active="false", solref=solref)
        ET.SubElement(equality, "weld", weld)
    keyframe = ET.SubElement(root, "keyframe")
    ET.SubElement(keyframe, "key", name=START_KEY)  # filled in after compiling
    ET.indent(root)
    return ET.tostring(root, encoding="unicode")


def _body(
    parent: ET.Element,
    body: BodyPlan,
    options: SimOptions,
    mesh_files: Mapping[tuple[str, int], tuple[str, str]],
    asset: ET.Element,
    meshes: dict[str, ET.Element],
) -> ET.Element:
    element = ET.SubElement(parent, "body", {"name": body.name, **_pose(body.T_parent_body)})
    if body.kind == BodyKind.LINK and options.gravity_compensation:
        element.set("gravcomp", "1")
    if body.kind == BodyKind.OBJECT:
        ET.SubElement(element, "freejoint", name=body.name)
    elif body.joint is not None:
        ET.SubElement(element, "joint", _joint_attributes(body.name, body.joint, options))
    if body.inertia is not None:
        ET.SubElement(
            element,
            "inertial",
            pos=_nums(body.inertia.com),
            mass=_num(body.inertia.mass),
            fullinertia=_nums(body.inertia.full_inertia),
        )
    density = options.object_density if body.kind == BodyKind.OBJECT else options.link_density
    for placed in body.geometry:
        attributes = _geometry_attributes(placed, mesh_files, asset, meshes)
        geometry = placed.geometry
        if geometry.visual and geometry.collision:
            group = GROUP_BOTH
        else:
            group = GROUP_COLLISION if geometry.collision else GROUP_VISUAL
        attributes["group"] = str(group)
        attributes["density"] = _num(density)
        if not geometry.collision:
            attributes.update(contype="0", conaffinity="0", density="0")
        if body.kind == BodyKind.OBJECT:
            attributes.update(friction=_nums(options.friction), condim="4")
        if geometry.visual:
            r, g, b = geometry.color
            attributes["rgba"] = _nums((r, g, b, geometry.alpha))
        else:
            attributes["rgba"] = "0.4 0.6 0.9 0.4"
        ET.SubElement(element, "geom", attributes)
    for frame, T_body_frame in body.frames:
        site = {"name": frame, "group": str(GROUP_SITES), "size": "0.005", "rgba": "1 0.2 0.2 1"}
        ET.SubElement(element, "site", {**site, **_pose(T_body_frame)})
    return element


def _joint_attributes(name: str, joint: Joint, options: SimOptions) -> dict[str, str]:
    attributes = {
        "name": name,
        "type": "hinge" if joint.kind == JointKind.REVOLUTE else "slide",
        "axis": _nums(joint.axis),
        "armature": _num(options.armature),
    }
    limits = joint.limits
    if limits is not None and limits.bounded:
        attributes["range"] = _nums((limits.lower, limits.upper))
    else:
        attributes["limited"] = "false"
    return attributes


def _servos(actuators: ET.Element, layout: ModelLayout, options: SimOptions) -> None:
    for link in layout.links:
        if link.joint is None:  # layout.links are the bodies with a joint
            continue
        gain = options.gain_for(link.name)
        attributes = {"name": link.name, "joint": link.name}
        attributes.update(kp=_num(gain.kp), kv=_num(gain.kv))
        effort = link.joint.limits.effort if link.joint.limits is not None else None
        if effort is not None and math.isfinite(effort) and effort > 0:
            attributes.update(forcerange=_nums((-effort, effort)), forcelimited="true")
        ET.SubElement(actuators, "position", attributes)


def _geometry_attributes(
    placed: PlacedGeometry,
    mesh_files: Mapping[tuple[str, int], tuple[str, str]],
    asset: ET.Element,
    meshes: dict[str, ET.Element],
) -> dict[str, str]:
    shape = placed.geometry.shape
    attributes = {"name": geom_name(placed), **_pose(placed.T_body_geom)}
    if isinstance(shape, Box):
        attributes.update(type="box", size=_nums(np.asarray(shape.dimension) / 2))
    elif isinstance(shape, Sphere):
        attributes.update(type="sphere", size=_num(shape.radius))
    elif isinstance(shape, Cylinder):
        attributes.update(type="cylinder", size=_nums((shape.radius, shape.height / 2)))
    elif isinstance(shape, Grid):
        x, y = shape.dimension
        attributes.update(type="box", size=_nums((x / 2, y / 2, shape.thickness / 2)))
    elif isinstance(shape, Cone):
        name = f"cone:{geom_name(placed)}"
        ET.SubElement(asset, "mesh", name=name, vertex=_nums(cone_vertices(shape).ravel()))
        attributes.update(type="mesh", mesh=name)
    elif isinstance(shape, Mesh):
        file, sha256 = mesh_files[(placed.frame, placed.index)]
        name = mesh_asset_name(sha256, shape.scale)
        if name not in meshes:
            mesh = {"name": name, "file": file, "scale": _nums(shape.scale)}
            meshes[name] = ET.SubElement(asset, "mesh", mesh)
        attributes.update(type="mesh", mesh=name)
    return attributes


def cone_vertices(cone: Cone, segments: int = CONE_SEGMENTS) -> np.ndarray:
    """Points whose convex hull is ``cone`` (z from 0 to its height); a radius of 0
    gives one apex point."""
    rings = []
    for radius, z in ((cone.start_radius, 0.0), (cone.end_radius, cone.height)):
        if radius == 0.0:
            rings.append(np.array([[0.0, 0.0, z]]))
        else:
            angles = np.linspace(0.0, 2 * math.pi, segments, endpoint=False)
            ring = np.stack(
                [radius * np.cos(angles), radius * np.sin(angles), np.full(segments, z)]
            )
            rings.append(ring.T)
    return np.concatenate(rings)


def _pose(T: Transform) -> dict[str, str]:
    """MJCF ``pos`` and ``quat`` (w x y z) of ``T``; identity parts are left out."""
    (x, y, z), (qx, qy, qz, qw) = to_translation_quaternion(T)
    attributes = {}
    if (x, y, z) != (0.0, 0.0, 0.0):
        attributes["pos"] = _nums((x, y, z))
    if (qx, qy, qz) != (0.0, 0.0, 0.0):
        attributes["quat"] = _nums((qw, qx, qy, qz))
    return attributes


def _num(value: float) -> str:
    return f"{float(value):.17g}" if value != 0.0 else "0"


def _nums(values: Sequence[float] | np.ndarray) -> str:
    return " ".join(_num(v) for v in np.asarray(values, dtype=np.float64).ravel())
