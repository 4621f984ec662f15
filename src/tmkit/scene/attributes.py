"""The attributes frames and geometry accept in scene files, and their value types.

Each attribute has a kind: a number, a vector of given lengths, a word (a name, written
bare or in quotes, possibly from a fixed list), a string, a boolean (0 or 1) or a flag
(no value, or 0/1). Converting an attribute checks its type and reports a wrong one at
the value, saying what was expected.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from tmkit.scene.errors import SceneError
from tmkit.scene.expressions import Value, evaluate
from tmkit.scene.syntax import Attribute, Name, String


class Kind(enum.Enum):
    NUMBER = "a number"
    VECTOR = "a vector"
    NUMBER_OR_VECTOR = "a number or a vector"
    WORD = "a name"
    STRING = 'a string "..."'
    BOOL = "0 or 1"
    FLAG = "no value, or 0 or 1"


@dataclass(frozen=True)
class AttributeSpec:
    kind: Kind
    sizes: tuple[int, ...] = ()  # allowed vector lengths
    words: tuple[str, ...] = ()  # allowed words (empty: any name)
    repeatable: bool = False
    example: str = ""

    def expected(self) -> str:
        if self.example:
            return self.example
        if self.words:
            return "one of: " + ", ".join(self.words)
        if self.kind is Kind.VECTOR:
            return " or ".join(f"a vector of {n} numbers" for n in self.sizes)
        return self.kind.value


JOINT_TYPES = ("fixed", "revolute", "prismatic")
SHAPES = ("box", "cone", "cylinder", "grid", "sphere")

FRAME_ATTRIBUTES: Mapping[str, AttributeSpec] = MappingProxyType(
    {
        "parent": AttributeSpec(Kind.WORD, example="a frame name"),
        "translation": AttributeSpec(Kind.VECTOR, (3,), example="[x, y, z] in m"),
        "quaternion": AttributeSpec(Kind.VECTOR, (4,), example="[x, y, z, w]"),
        "rpy": AttributeSpec(Kind.VECTOR, (3,), example="[roll, pitch, yaw] in rad"),
        "type": AttributeSpec(Kind.WORD, words=JOINT_TYPES),
        "axis": AttributeSpec(Kind.VECTOR, (3,), example="[x, y, z], not all 0"),
        "offset": AttributeSpec(Kind.NUMBER),
        "variable": AttributeSpec(Kind.WORD, example="a variable name"),
        "limits": AttributeSpec(Kind.VECTOR, (2,), example="[lower, upper] with lower <= upper"),
        "isa": AttributeSpec(Kind.WORD, repeatable=True, example="a class name"),
    }
)

GEOMETRY_ATTRIBUTES: Mapping[str, AttributeSpec] = MappingProxyType(
    {
        "shape": AttributeSpec(Kind.WORD, words=SHAPES),
        "mesh": AttributeSpec(Kind.STRING, example='a mesh file "path"'),
        "dimension": AttributeSpec(Kind.VECTOR, (2, 3)),
        "radius": AttributeSpec(Kind.NUMBER),
        "height": AttributeSpec(Kind.NUMBER),
        "start_radius": AttributeSpec(Kind.NUMBER),
        "end_radius": AttributeSpec(Kind.NUMBER),
        "thickness": AttributeSpec(Kind.NUMBER),
        "delta": AttributeSpec(Kind.VECTOR, (2,)),
        "scale": AttributeSpec(Kind.NUMBER_OR_VECTOR, (3,), example="a number or [x, y, z]"),
        "color": AttributeSpec(Kind.VECTOR, (3, 4), example="[r, g, b] or [r, g, b, a] in 0..1"),
        "alpha": AttributeSpec(Kind.NUMBER, example="a number in 0..1"),
        "specular": AttributeSpec(Kind.VECTOR, (3,), example="[r, g, b] in 0..1"),
        "visual": AttributeSpec(Kind.BOOL),
        "collision": AttributeSpec(Kind.BOOL),
        "no_shadow": AttributeSpec(Kind.FLAG),
        "isa": AttributeSpec(Kind.WORD, repeatable=True, example="a class name or type"),
    }
)

#: Attributes a fixed frame must not have.
JOINT_ATTRIBUTES = frozenset({"axis", "offset", "variable", "limits"})


def convert(attribute: Attribute, spec: AttributeSpec, defs: Mapping[str, Value]) -> object:
    """The typed value of ``attribute``: float, tuple of floats, str or bool."""
    value = attribute.value
    where = (value.span if value is not None else attribute.name_span).location()

    def wrong(found: str) -> SceneError:
        return SceneError(
            f"attribute '{attribute.name}' needs {spec.kind.value}, found {found}",
            location=where,
            expected=spec.expected(),
        )

    if value is None:
        if spec.kind is Kind.FLAG:
            return True
        raise wrong("no value")
    if spec.kind is Kind.WORD:
        if isinstance(value, Name | String):
            word = value.name if isinstance(value, Name) else value.value
            if spec.words and word not in spec.words:
                raise SceneError(
                    f"unknown {attribute.name} '{word}'", location=where, expected=spec.expected()
                )
            return word
        raise wrong(_describe(value))
    if spec.kind is Kind.STRING:
        if isinstance(value, String):
            return value.value
        raise wrong(_describe(value))
    if isinstance(value, String):
        raise wrong("a string")
    number = evaluate(value, defs)
    if not all(math.isfinite(v) for v in (number if isinstance(number, tuple) else (number,))):
        raise SceneError(
            f"attribute '{attribute.name}' has a value that is not a finite number",
            location=where,
            expected=spec.expected() + " (finite)",
        )
    if spec.kind in (Kind.BOOL, Kind.FLAG):
        if number in (0.0, 1.0):
            return number == 1.0
        raise wrong(_describe_value(number))
    if spec.kind is Kind.NUMBER:
        if isinstance(number, float):
            return number
        raise wrong(_describe_value(number))
    if isinstance(number, tuple) and len(number) in spec.sizes:
        return number
    if spec.kind is Kind.NUMBER_OR_VECTOR and isinstance(number, float):
        return number
    raise wrong(_describe_value(number))


def _describe(value: object) -> str:
    if isinstance(value, String):
        return "a string"
    if isinstance(value, Name):
        return f"the name '{value.name}'"
    return "an expression"


def _describe_value(value: Value) -> str:
    if isinstance(value, tuple):
        return f"a vector of {len(value)} numbers"
    return f"the number {value:g}"


#: Attribute name → (converted value, the attribute as written).
Attributes = Mapping[str, tuple[object, Attribute]]


def number(values: Attributes, name: str, default: float) -> float:
    """The number attribute ``name`` of converted ``values`` (``default`` if absent)."""
    entry = values.get(name)
    return float(entry[0]) if entry is not None and isinstance(entry[0], float) else default


def vector(values: Attributes, name: str, default: tuple[float, ...]) -> tuple[float, ...]:
    """The vector attribute ``name`` (a number given for it repeats to all entries)."""
    entry = values.get(name)
    if entry is None:
        return default
    value = entry[0]
    if isinstance(value, float):
        return (value,) * max(1, len(default))
    return tuple(float(v) for v in value) if isinstance(value, tuple) else default


def word(values: Attributes, name: str, default: str) -> str:
    entry = values.get(name)
    return entry[0] if entry is not None and isinstance(entry[0], str) else default


def flag(values: Attributes, name: str, default: bool) -> bool:
    entry = values.get(name)
    return entry[0] if entry is not None and isinstance(entry[0], bool) else default
