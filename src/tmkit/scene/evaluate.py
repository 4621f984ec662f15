"""Evaluate parsed scene files: defs, classes and ``isa``, frames and their geometry.

Statements take effect in order, across included files (one environment per scene
load, as if the files were included one after the other). Frame attributes given in a
block win over those its classes provide; among classes a later ``isa`` wins. A
geometry's type set is every class or type name it reaches through ``isa``. The
frames, allowed collisions and includes found go to a :class:`SceneSink` (the scene
composer), which resolves parents once every file has been read.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Protocol

import numpy as np

from tmkit.errors import one_of
from tmkit.scene.attributes import (
    FRAME_ATTRIBUTES,
    GEOMETRY_ATTRIBUTES,
    JOINT_ATTRIBUTES,
    AttributeSpec,
    convert,
    number,
    vector,
    word,
)
from tmkit.scene.errors import SceneError
from tmkit.scene.expressions import FIXED_CONSTANTS, Value, evaluate
from tmkit.scene.frame import Frame, Joint, JointKind, Limits
from tmkit.scene.geometry import Geometry
from tmkit.scene.parser import MAX_NESTING
from tmkit.scene.shapes import GeometryContext, build_geometry
from tmkit.scene.syntax import (
    AllowCollision,
    Attribute,
    ClassDef,
    Def,
    FrameBlock,
    GeometryBlock,
    Include,
    SceneFile,
    Span,
)
from tmkit.scene.transforms import from_rotation_translation, quaternion_to_matrix, rpy_to_matrix

Attributes = dict[str, tuple[object, Attribute]]


class SceneSink(Protocol):
    """Where the evaluator puts what it finds (implemented by the composer)."""

    def add_frame(self, frame: Frame, parent_span: Span | None) -> None: ...

    def add_allowed(self, a: str, span_a: Span, b: str, span_b: Span) -> None: ...

    def include(self, reference: str, span: Span, directory: Path) -> None: ...

    def geometry_context(self) -> GeometryContext: ...


class SceneFileEvaluator:
    """The environment of one scene load: defs, classes, and the types used so far."""

    def __init__(self, sink: SceneSink, root: str) -> None:
        self.sink = sink
        self.root = root
        self.defs: dict[str, Value] = {}
        self.def_spans: dict[str, Span] = {}
        self.classes: dict[str, ClassDef] = {}
        self.plain_types: dict[str, Span] = {}

    def evaluate_file(self, tree: SceneFile, directory: Path) -> None:
        for statement in tree.statements:
            if isinstance(statement, FrameBlock):
                self.frame(statement, None, directory)
            elif isinstance(statement, Def):
                self.definition(statement)
            elif isinstance(statement, ClassDef):
                self.class_def(statement)
            elif isinstance(statement, Include):
                self.sink.include(statement.path, statement.path_span, directory)
            elif isinstance(statement, AllowCollision):
                self.sink.add_allowed(
                    statement.frame_a, statement.span_a, statement.frame_b, statement.span_b
                )

    # ------------------------------------------------------------ defs and classes
    def definition(self, statement: Def) -> None:
        name = statement.name
        if name in FIXED_CONSTANTS:
            raise SceneError(
                f"'{name}' is a constant and cannot be redefined",
                location=statement.name_span.location(),
                expected="another name",
            )
        if name in self.defs:
            raise SceneError(
                f"'{name}' is already defined (at {self.def_spans[name].location()})",
                location=statement.name_span.location(),
                expected="a name not defined before",
            )
        self.defs[name] = evaluate(statement.value, self.defs)
        self.def_spans[name] = statement.name_span

    def class_def(self, statement: ClassDef) -> None:
        name = statement.name
        if name in self.classes:
            raise SceneError(
                f"class '{name}' is already defined (at {self.classes[name].name_span.location()})",
                location=statement.name_span.location(),
                expected="a class name not defined before",
            )
        if name in self.plain_types:
            raise SceneError(
                f"class '{name}' is defined after 'isa {name}' used it as a plain type "
                f"(at {self.plain_types[name].location()})",
                location=statement.name_span.location(),
                expected="classes defined before they are used",
            )
        self.classes[name] = statement

    def apply_isa(
        self,
        attribute: Attribute,
        schema: Mapping[str, AttributeSpec],
        out: Attributes,
        types: set[str] | None,
        chain: tuple[str, ...] = (),
    ) -> None:
        """Put the attributes of the class named by ``isa`` into ``out`` (its own
        ``isa`` first) and its name into ``types``; for geometry (``types`` given) a
        name that is not a class is a plain type."""
        spec_map = schema
        name = str(convert(attribute, spec_map["isa"], self.defs))
        name_span = attribute.value.span if attribute.value else attribute.name_span
        where = name_span.location()
        if name in chain:
            raise SceneError(
                f"class '{name}' includes itself: {' -> '.join((*chain, name))}",
                location=where,
                expected="classes without cycles",
            )
        if len(chain) >= MAX_NESTING:
            raise SceneError(
                f"classes nested more than {MAX_NESTING} levels deep through 'isa' "
                f"({' -> '.join(chain[:3])} -> ... -> {name})",
                location=where,
                expected=f"at most {MAX_NESTING} levels of classes",
            )
        definition = self.classes.get(name)
        if definition is None:
            if types is None:
                raise SceneError(
                    f"unknown class '{name}'", location=where, expected=one_of(self.classes)
                )
            types.add(name)
            self.plain_types.setdefault(name, name_span)
            return
        if types is not None:
            types.add(name)
        for inner in definition.attributes:
            if inner.name == "isa":
                self.apply_isa(inner, spec_map, out, types, (*chain, name))
                continue
            spec = spec_map.get(inner.name)
            if spec is None:
                what = "geometry" if types is not None else "a frame"
                raise SceneError(
                    f"class '{name}' sets '{inner.name}', which {what} does not have "
                    f"(applied at {where})",
                    location=inner.name_span.location(),
                    expected=one_of(spec_map),
                )
            out[inner.name] = (convert(inner, spec, self.defs), inner)

    def collect(
        self,
        attributes: list[Attribute],
        schema: Mapping[str, AttributeSpec],
        context: str,
        types: set[str] | None,
    ) -> Attributes:
        """The attributes of a block merged with its classes' (explicit ones win)."""
        explicit: Attributes = {}
        from_classes: Attributes = {}
        for attribute in attributes:
            if attribute.name == "isa":
                self.apply_isa(attribute, schema, from_classes, types)
                continue
            spec = schema.get(attribute.name)
            if spec is None:
                hint = ""
                if context == "a frame" and attribute.name in GEOMETRY_ATTRIBUTES:
                    hint = " (it belongs in a 'geometry { ... }' block)"
                raise SceneError(
                    f"unknown attribute '{attribute.name}' for {context}{hint}",
                    location=attribute.name_span.location(),
                    expected=one_of(schema),
                )
            if attribute.name in explicit:
                first = explicit[attribute.name][1].name_span.location()
                raise SceneError(
                    f"attribute '{attribute.name}' is given twice (first at {first})",
                    location=attribute.name_span.location(),
                    expected="each attribute once per block",
                )
            explicit[attribute.name] = (convert(attribute, spec, self.defs), attribute)
        return {**from_classes, **explicit}

    # ------------------------------------------------------------ frames
    def frame(self, block: FrameBlock, outer: str | None, directory: Path) -> None:
        attributes = [item for item in block.items if isinstance(item, Attribute)]
        values = self.collect(attributes, FRAME_ATTRIBUTES, "a frame", None)
        parent_span: Span | None = None
        if outer is not None:
            if "parent" in values:
                raise SceneError(
                    f"frame '{block.name}' is nested in frame '{outer}' and also names a parent",
                    location=values["parent"][1].span.location(),
                    expected=f"no 'parent' in a nested frame (its parent is '{outer}')",
                )
            parent = outer
        elif "parent" in values:
            parent = word(values, "parent", self.root)
            value = values["parent"][1].value
            parent_span = value.span if value is not None else None
        else:
            parent = self.root
        translation = vector(values, "translation", (0.0, 0.0, 0.0))
        if "quaternion" in values:
            try:
                rotation = quaternion_to_matrix(vector(values, "quaternion", (0, 0, 0, 1)))
            except ValueError:
                raise _at(
                    values["quaternion"][1],
                    "a quaternion of length 0 is not a rotation",
                    "[x, y, z, w], not all 0",
                ) from None
        else:
            rotation = rpy_to_matrix(vector(values, "rpy", (0.0, 0.0, 0.0)))
        T = from_rotation_translation(rotation, translation)
        joint = self.joint(block, values)
        geometry = tuple(
            self.geometry(item, directory)
            for item in block.items
            if isinstance(item, GeometryBlock)
        )
        frame = Frame(
            name=block.name,
            parent=parent,
            T_parent_frame=T,
            joint=joint,
            geometry=geometry,
            origin=block.name_span.location(),
        )
        self.sink.add_frame(frame, parent_span)
        for item in block.items:
            if isinstance(item, FrameBlock):
                self.frame(item, block.name, directory)

    def joint(self, block: FrameBlock, values: Attributes) -> Joint | None:
        kind_word = word(values, "type", "fixed")
        if kind_word == "fixed":
            for name in sorted(JOINT_ATTRIBUTES & values.keys()):
                raise _at(
                    values[name][1],
                    f"attribute '{name}' needs a moving joint, but frame '{block.name}' is fixed",
                    f"'type revolute;' or 'type prismatic;' in the frame, or no '{name}'",
                )
            return None
        axis = np.asarray(vector(values, "axis", (0.0, 0.0, 1.0)), dtype=np.float64)
        norm = float(np.linalg.norm(axis))
        if norm < 1e-12:
            raise _at(values["axis"][1], "a joint axis of length 0", "[x, y, z], not all 0")
        unit = axis / norm
        limits = None
        if "limits" in values:
            lower, upper = vector(values, "limits", (0.0, 0.0))
            if not lower <= upper or math.isnan(lower) or math.isnan(upper):
                raise _at(
                    values["limits"][1],
                    f"limits [{lower:g}, {upper:g}] are empty",
                    "[lower, upper] with lower <= upper",
                )
            limits = Limits(float(lower), float(upper))
        return Joint(
            kind=JointKind.REVOLUTE if kind_word == "revolute" else JointKind.PRISMATIC,
            axis=(float(unit[0]), float(unit[1]), float(unit[2])),
            variable=word(values, "variable", block.name),
            offset=number(values, "offset", 0.0),
            limits=limits,
        )

    def geometry(self, block: GeometryBlock, directory: Path) -> Geometry:
        types: set[str] = set()
        values = self.collect(list(block.attributes), GEOMETRY_ATTRIBUTES, "geometry", types)
        return build_geometry(
            block, values, frozenset(types), directory, self.sink.geometry_context()
        )


def _at(attribute: Attribute | None, message: str, expected: str) -> SceneError:
    location = None
    if attribute is not None:
        location = (attribute.value.span if attribute.value else attribute.name_span).location()
    return SceneError(message, location=location, expected=expected)
