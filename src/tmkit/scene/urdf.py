"""Import a URDF robot (through yourdfpy) as scene frames.

Links and joints both become frames and keep their names: joint ``J`` from link ``P``
to link ``C`` gives frame ``J`` (parent ``P``, the joint's origin, its type, axis and
limits) and frame ``C`` (parent ``J``, identity, the link's geometry and inertia). The
root link hangs under the scene's global root; a root link named like the global root
*is* the root. A joint's variable is its name; a mimic joint uses the variable of the
joint it follows (through chains of mimics) with the composed multiplier and offset.
``continuous`` joints are revolute without position limits. Each ``<visual>`` becomes
visual-only geometry and each ``<collision>`` collision-only geometry.

The XML is checked first with line numbers (lxml), so a bad URDF gives a
:class:`SceneError` naming the file and line rather than a Python exception.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tmkit.errors import SourceLocation
from tmkit.scene.errors import SceneError
from tmkit.scene.frame import Frame, Inertial, Joint, JointKind, Limits
from tmkit.scene.geometry import DEFAULT_COLOR, Box, Cylinder, Geometry, Mesh, Shape, Sphere
from tmkit.scene.meshes import MeshCache
from tmkit.scene.packages import SearchPath, resolve
from tmkit.scene.urdf_check import UrdfElements, check_urdf


@dataclass(frozen=True)
class UrdfImport:
    """The frames of one URDF (parents before children) and its text."""

    frames: tuple[Frame, ...]
    text: str
    robot_name: str


def import_urdf(
    path: Path,
    *,
    root: str,
    search_path: SearchPath,
    meshes: MeshCache | None,
    display_name: str | None = None,
) -> UrdfImport:
    """The frames of the URDF file ``path``. Meshes are resolved through
    ``search_path`` (relative ones against the URDF's directory) and loaded into
    ``meshes`` unless it is ``None``."""
    import yourdfpy

    name = display_name or str(path)
    try:
        content = path.read_bytes()
    except OSError as error:
        raise SceneError(
            f"cannot read URDF {name}: {error.strerror}", expected="a readable URDF file"
        ) from None
    text = content.decode("utf-8", errors="replace")
    elements = check_urdf(name, text, content)
    model = yourdfpy.URDF.load(
        io.BytesIO(content),
        build_scene_graph=False,
        load_meshes=False,
        build_collision_scene_graph=False,
        load_collision_meshes=False,
    ).robot
    materials = {m.name: m for m in model.materials if m.name}
    links = {link.name: link for link in model.links}
    joints = {joint.name: joint for joint in model.joints}
    importer = _Importer(name, text, elements, path.parent, search_path, meshes, materials)
    frames: list[Frame] = []
    children: dict[str, list[str]] = {}
    for joint in model.joints:
        children.setdefault(joint.parent, []).append(joint.name)
    root_link = elements.root_link
    if root_link == root:
        if links[root_link].visuals or links[root_link].collisions:
            raise SceneError(
                f"link '{root}' has geometry, but a link named like the global root is the root",
                location=elements.location(text, "link", root_link),
                expected="no geometry on the root link, or another root name",
            )
    else:
        frames.append(importer.link_frame(links[root_link], root))
    stack = list(reversed(children.get(root_link, [])))
    while stack:
        joint = joints[stack.pop()]
        parent = root if joint.parent == root else joint.parent
        frames.append(importer.joint_frame(joint, parent, joints))
        frames.append(importer.link_frame(links[joint.child], joint.name))
        stack.extend(reversed(children.get(joint.child, [])))
    return UrdfImport(tuple(frames), text, model.name)


class _Importer:
    def __init__(
        self,
        name: str,
        text: str,
        elements: UrdfElements,
        directory: Path,
        search_path: SearchPath,
        meshes: MeshCache | None,
        materials: dict[str, Any],
    ) -> None:
        self.name = name
        self.text = text
        self.elements = elements
        self.directory = directory
        self.search_path = search_path
        self.meshes = meshes
        self.materials = materials

    def where(self, kind: str, key: str) -> SourceLocation | None:
        return self.elements.location(self.text, kind, key)

    def joint_frame(self, joint: Any, parent: str, joints: dict[str, Any]) -> Frame:
        j = joint  # a yourdfpy Joint
        origin = _matrix(getattr(j, "origin", None))
        if j.type == "fixed":
            return Frame(j.name, parent, origin, origin=self.where("joint", j.name))
        axis = np.asarray(j.axis if j.axis is not None else (1.0, 0.0, 0.0), dtype=np.float64)
        unit = axis / float(np.linalg.norm(axis))
        variable, multiplier, offset = self.mimic_chain(j, joints)
        limit = j.limit
        limits = None
        if limit is not None:
            lower, upper = -math.inf, math.inf
            if j.type != "continuous":
                lower = float(limit.lower) if limit.lower is not None else 0.0
                upper = float(limit.upper) if limit.upper is not None else 0.0
            limits = Limits(
                lower,
                upper,
                float(limit.velocity) if limit.velocity is not None else None,
                float(limit.effort) if limit.effort is not None else None,
            )
        kind = JointKind.PRISMATIC if j.type == "prismatic" else JointKind.REVOLUTE
        return Frame(
            j.name,
            parent,
            origin,
            joint=Joint(
                kind,
                (float(unit[0]), float(unit[1]), float(unit[2])),
                variable,
                multiplier,
                offset,
                limits,
            ),
            origin=self.where("joint", j.name),
        )

    def mimic_chain(self, joint: Any, joints: dict[str, Any]) -> tuple[str, float, float]:
        """The variable a joint follows and the composed multiplier and offset."""
        name = joint.name
        multiplier, offset = 1.0, 0.0
        seen = [name]
        current = joint
        while current.mimic is not None:
            mimic = current.mimic
            m = float(mimic.multiplier) if mimic.multiplier is not None else 1.0
            o = float(mimic.offset) if mimic.offset is not None else 0.0
            multiplier, offset = multiplier * m, multiplier * o + offset
            if mimic.joint in seen:
                raise SceneError(
                    f"mimic joints follow each other in a cycle: {' -> '.join(seen)}",
                    location=self.where("joint", name),
                    expected="a mimic chain that ends at an independent joint",
                )
            seen.append(mimic.joint)
            current = joints[mimic.joint]
        return current.name, multiplier, offset

    def link_frame(self, link: Any, parent: str) -> Frame:
        name = link.name
        geometry: list[Geometry] = []
        for index, visual in enumerate(link.visuals):
            shape = self.shape(visual.geometry, name, "visual", index)
            color, alpha = self.color(visual.material)
            geometry.append(
                Geometry(shape, _matrix(visual.origin), color, alpha, visual=True, collision=False)
            )
        for index, collision in enumerate(link.collisions):
            shape = self.shape(collision.geometry, name, "collision", index)
            geometry.append(
                Geometry(shape, _matrix(collision.origin), visual=False, collision=True)
            )
        inertial = None
        source = link.inertial
        if source is not None and source.mass is not None:
            inertia = np.asarray(source.inertia if source.inertia is not None else np.zeros((3, 3)))
            inertial = Inertial(
                float(source.mass),
                _matrix(source.origin),
                (
                    float(inertia[0, 0]),
                    float(inertia[0, 1]),
                    float(inertia[0, 2]),
                    float(inertia[1, 1]),
                    float(inertia[1, 2]),
                    float(inertia[2, 2]),
                ),
            )
        return Frame(
            name,
            parent,
            geometry=tuple(geometry),
            inertial=inertial,
            origin=self.where("link", name),
        )

    def shape(self, geometry: Any, link: str, role: str, index: int) -> Shape:
        g = geometry
        if g.box is not None:
            size = [float(v) for v in g.box.size]
            return Box((size[0], size[1], size[2]))
        if g.sphere is not None:
            return Sphere(float(g.sphere.radius))
        if g.cylinder is not None:
            return Cylinder(float(g.cylinder.length), float(g.cylinder.radius))
        mesh = g.mesh
        location = self.where("mesh", f"{link}/{role}/{index}")
        path = resolve(mesh.filename, self.directory, self.search_path, location, "mesh file")
        scale = (1.0, 1.0, 1.0)
        if mesh.scale is not None:
            raw = np.atleast_1d(np.asarray(mesh.scale, dtype=np.float64))
            values = np.broadcast_to(raw if raw.size == 3 else raw[:1], (3,))
            scale = (float(values[0]), float(values[1]), float(values[2]))
        data = self.meshes.load(path, location) if self.meshes is not None else None
        return Mesh(uri=mesh.filename, path=str(path), scale=scale, data=data)

    def color(self, material: Any) -> tuple[tuple[float, float, float], float]:
        rgba = None
        if material is not None:
            if material.color is not None:
                rgba = material.color.rgba
            elif material.name in self.materials:
                named = self.materials[material.name]
                rgba = named.color.rgba if named.color is not None else None
        if rgba is None:
            return DEFAULT_COLOR, 1.0
        values = [min(1.0, max(0.0, float(v))) for v in rgba]
        return (values[0], values[1], values[2]), values[3] if len(values) > 3 else 1.0


def _matrix(origin: Any) -> np.ndarray:
    if origin is None:
        return np.eye(4)
    return np.asarray(origin, dtype=np.float64)
