"""Check a URDF document before import, with line numbers in every error.

Checks the XML syntax, the structure (``robot`` with named links and joints, known
joint types, ``parent``/``child`` naming existing links, one root link, a tree),
numbers where numbers belong, joint axes, limits, mimic targets and geometry elements.
What it finds is the index :class:`UrdfElements` of line numbers that the importer
uses to place its own errors (a missing mesh, a mimic cycle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from tmkit.errors import SourceLocation, one_of
from tmkit.scene.errors import LineIndex, SceneError, location_on_line

JOINT_TYPES = ("continuous", "fixed", "prismatic", "revolute")


@dataclass
class UrdfElements:
    """Line numbers of a URDF's elements by (kind, key), and its root link."""

    file: str
    lines: dict[tuple[str, str], tuple[int, str]] = field(default_factory=dict)
    root_link: str = ""
    _index: LineIndex | None = field(default=None, repr=False, compare=False)

    def location(self, text: str, kind: str, key: str) -> SourceLocation | None:
        entry = self.lines.get((kind, key))
        if entry is None:
            return None
        if self._index is None or self._index.text is not text:
            self._index = LineIndex(text)  # every frame gets a location: index lines once
        return self._index.location(self.file, *entry)


def check_urdf(file: str, text: str, content: bytes) -> UrdfElements:
    """Check the URDF ``content`` (``text`` is its decoded form); raise
    :class:`SceneError` at the first problem."""
    from lxml import etree  # type: ignore[import-untyped]

    try:
        root = etree.fromstring(content, parser=etree.XMLParser(remove_comments=True))
    except etree.XMLSyntaxError as error:
        line, column = error.position if error.position else (1, 1)
        raise SceneError(
            f"malformed XML: {error.msg}",
            location=location_on_line(file, text, line, column=column),
            expected="well-formed URDF XML",
        ) from None
    checker = _Checker(file, text)
    return checker.robot(root)


class _Checker:
    def __init__(self, file: str, text: str) -> None:
        self.file = file
        self.text = text
        self.elements = UrdfElements(file)

    def fail(self, element: Any, message: str, expected: str, needle: str = "<") -> SceneError:
        line = getattr(element, "sourceline", None) or 1
        tag = getattr(element, "tag", "")
        hint = needle if needle != "<" else f"<{tag}"
        return SceneError(
            message, location=location_on_line(self.file, self.text, line, hint), expected=expected
        )

    def numbers(self, element: Any, attribute: str, count: int | tuple[int, ...]) -> None:
        raw = element.get(attribute)
        if raw is None:
            return
        counts = (count,) if isinstance(count, int) else count
        try:
            values = [float(v) for v in raw.split()]
        except ValueError:
            values = []
        if len(values) not in counts or not all(math.isfinite(v) for v in values):
            wanted = " or ".join(str(c) for c in counts)
            raise self.fail(
                element,
                f'attribute {attribute}="{raw}" of <{element.tag}> is not {wanted} number(s)',
                f"{wanted} numbers separated by spaces",
                needle=f'{attribute}="',
            )

    def required(self, element: Any, attribute: str, what: str) -> str:
        value = element.get(attribute)
        if not value:
            raise self.fail(element, f"<{element.tag}> has no '{attribute}'", what)
        return str(value)

    def robot(self, root: Any) -> UrdfElements:
        if root.tag != "robot":
            raise self.fail(root, f"the document is a <{root.tag}>, not a <robot>", "<robot>")
        self.required(root, "name", "a robot name")
        links: dict[str, Any] = {}
        for link in root.findall("link"):
            name = self.required(link, "name", "a link name")
            if name in links:
                raise self.fail(link, f"duplicate link '{name}'", "unique link names")
            links[name] = link
            self.elements.lines[("link", name)] = (link.sourceline, f'"{name}"')
            self.link(link, name)
        if not links:
            raise self.fail(root, "the robot has no links", "at least one <link>")
        for material in root.findall("material"):
            if material.find("color") is not None:
                self.numbers(material.find("color"), "rgba", 4)
        parents: dict[str, str] = {}
        joints: dict[str, Any] = {}
        for joint in root.findall("joint"):
            name = self.required(joint, "name", "a joint name")
            if name in joints:
                raise self.fail(joint, f"duplicate joint '{name}'", "unique joint names")
            if name in links:
                raise self.fail(
                    joint,
                    f"joint '{name}' has the name of a link (both become frames)",
                    "joint names different from link names",
                )
            joints[name] = joint
            self.elements.lines[("joint", name)] = (joint.sourceline, f'"{name}"')
            parent, child = self.joint(joint, name, links)
            if child in parents:
                raise self.fail(
                    joint,
                    f"link '{child}' is the child of joints '{parents[child]}' and '{name}'",
                    "each link the child of at most one joint",
                )
            parents[child] = name
            self.elements.lines[("child", child)] = (joint.sourceline, f'"{name}"')
            del parent
        for name, joint in joints.items():
            mimic = joint.find("mimic")
            if mimic is not None:
                target = self.required(mimic, "joint", "the name of the joint to follow")
                if target not in joints or joints[target].get("type") == "fixed":
                    moving = [n for n, j in joints.items() if j.get("type") != "fixed"]
                    raise self.fail(
                        mimic,
                        f"joint '{name}' mimics '{target}', which is not a moving joint",
                        one_of(moving),
                        needle=f'"{target}"',
                    )
                self.numbers(mimic, "multiplier", 1)
                self.numbers(mimic, "offset", 1)
        roots = [name for name in links if name not in parents]
        if len(roots) != 1:
            raise self.fail(
                root,
                f"the robot has {len(roots)} root links"
                + (f": {', '.join(roots)}" if roots else " (its joints form a cycle)"),
                "exactly one link that is no joint's child",
            )
        self.elements.root_link = roots[0]
        self.reachable(roots[0], links, joints, root)
        return self.elements

    def reachable(
        self, start: str, links: dict[str, Any], joints: dict[str, Any], root: object
    ) -> None:
        below: dict[str, list[str]] = {}
        for joint in joints.values():
            parent = joint.find("parent").get("link")
            below.setdefault(parent, []).append(joint.find("child").get("link"))
        seen = {start}
        stack = [start]
        while stack:
            for child in below.get(stack.pop(), []):
                if child not in seen:
                    seen.add(child)
                    stack.append(child)
        cut_off = sorted(set(links) - seen)
        if cut_off:
            raise self.fail(
                root,
                f"links form a cycle not connected to the root '{start}': {', '.join(cut_off)}",
                "a tree of links",
            )

    def joint(self, joint: Any, name: str, links: dict[str, Any]) -> tuple[str, str]:
        kind = self.required(joint, "type", "a joint type")
        if kind not in JOINT_TYPES:
            raise self.fail(
                joint, f"joint '{name}' has type '{kind}'", one_of(JOINT_TYPES), f'"{kind}"'
            )
        ends = []
        for tag in ("parent", "child"):
            element = joint.find(tag)
            if element is None:
                raise self.fail(joint, f"joint '{name}' has no <{tag}>", f'<{tag} link="..."/>')
            link = self.required(element, "link", "a link name")
            if link not in links:
                raise self.fail(
                    element,
                    f"joint '{name}' names unknown {tag} link '{link}'",
                    one_of(links),
                    needle=f'"{link}"',
                )
            ends.append(link)
        self.origin(joint)
        for tag, attributes in (
            ("calibration", ("rising", "falling")),
            (
                "safety_controller",
                ("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity"),
            ),
        ):
            element = joint.find(tag)
            for attribute in attributes if element is not None else ():
                self.numbers(element, attribute, 1)
        axis = joint.find("axis")
        if axis is not None:
            self.numbers(axis, "xyz", 3)
            raw = axis.get("xyz")
            if raw is not None and all(float(v) == 0.0 for v in raw.split()):
                raise self.fail(axis, f"joint '{name}' has an axis of length 0", "a unit vector")
        limit = joint.find("limit")
        if kind in ("revolute", "prismatic") and limit is None:
            raise self.fail(
                joint, f"{kind} joint '{name}' has no <limit>", "<limit lower= upper= .../>"
            )
        if limit is not None:
            for attribute in ("lower", "upper", "velocity", "effort"):
                self.numbers(limit, attribute, 1)
            lower, upper = float(limit.get("lower", 0)), float(limit.get("upper", 0))
            if kind != "continuous" and lower > upper:
                raise self.fail(
                    limit,
                    f"joint '{name}' has lower limit {lower} > upper {upper}",
                    "lower <= upper",
                )
        return ends[0], ends[1]

    def origin(self, element: Any) -> None:
        origin = element.find("origin")
        if origin is not None:
            self.numbers(origin, "xyz", 3)
            self.numbers(origin, "rpy", 3)

    def link(self, link: Any, name: str) -> None:
        for role in ("visual", "collision"):
            for index, element in enumerate(link.findall(role)):
                self.origin(element)
                self.geometry(element, name, role, index)
                material = element.find("material")
                if material is not None and material.find("color") is not None:
                    self.numbers(material.find("color"), "rgba", 4)
        inertial = link.find("inertial")
        if inertial is not None:
            self.origin(inertial)
            mass = inertial.find("mass")
            if mass is not None:
                self.numbers(mass, "value", 1)
            inertia = inertial.find("inertia")
            if inertia is not None:
                for attribute in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
                    self.numbers(inertia, attribute, 1)

    def geometry(self, element: Any, link: str, role: str, index: int) -> None:
        geometry = element.find("geometry")
        shapes = [] if geometry is None else [c for c in geometry if isinstance(c.tag, str)]
        if len(shapes) != 1:
            raise self.fail(
                geometry if geometry is not None else element,
                f"a <{role}> of link '{link}' needs exactly one shape in <geometry>",
                "one of: <box>, <cylinder>, <sphere>, <mesh>",
            )
        shape = shapes[0]
        if shape.tag == "box":
            self.required(shape, "size", 'size="x y z"')
            self.numbers(shape, "size", 3)
        elif shape.tag == "sphere":
            self.required(shape, "radius", "a radius")
            self.numbers(shape, "radius", 1)
        elif shape.tag == "cylinder":
            for attribute in ("radius", "length"):
                self.required(shape, attribute, f"a {attribute}")
                self.numbers(shape, attribute, 1)
        elif shape.tag == "mesh":
            filename = self.required(shape, "filename", "a mesh file name")
            self.numbers(shape, "scale", (1, 3))
            self.elements.lines[("mesh", f"{link}/{role}/{index}")] = (
                shape.sourceline,
                filename,
            )
        else:
            raise self.fail(
                shape,
                f"unknown shape <{shape.tag}> in link '{link}'",
                "one of: <box>, <cylinder>, <sphere>, <mesh>",
            )
