"""Build :class:`~tmkit.scene.geometry.Geometry` from a scene file's geometry block.

Each shape needs its own attributes (a box its ``dimension``, a sphere its ``radius``,
...) and accepts no other shape's; lengths must be positive and colours in 0..1. A
``mesh "file"`` attribute makes a mesh (relative to the scene file, or a ``file://`` /
``package://`` URI), with an optional ``scale`` (a number or [x, y, z]).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Protocol

from tmkit.scene.attributes import Attributes, flag, number, vector, word
from tmkit.scene.errors import SceneError
from tmkit.scene.geometry import (
    DEFAULT_COLOR,
    Box,
    Cone,
    Cylinder,
    Geometry,
    Grid,
    Mesh,
    MeshData,
    Shape,
    Sphere,
)
from tmkit.scene.syntax import Attribute, GeometryBlock, Span

#: The attributes each shape needs; any other shape attribute is refused.
REQUIRED: Mapping[str, tuple[str, ...]] = {
    "box": ("dimension",),
    "sphere": ("radius",),
    "cylinder": ("height", "radius"),
    "cone": ("height", "start_radius", "end_radius"),
    "grid": ("dimension", "delta", "thickness"),
    "mesh": ("mesh",),
}
OPTIONAL: Mapping[str, tuple[str, ...]] = {"mesh": ("scale",)}
SHAPE_ATTRIBUTES = frozenset(
    {"dimension", "radius", "height", "start_radius", "end_radius", "thickness", "delta"}
    | {"mesh", "scale"}
)


class GeometryContext(Protocol):
    """Resolves and loads mesh files for geometry (search path, mesh cache)."""

    def mesh(self, reference: str, span: Span, directory: Path) -> tuple[Path, MeshData | None]:
        """The file ``reference`` names (relative to ``directory``) and its triangles
        (``None`` when meshes are not loaded); a :class:`SceneError` at ``span``."""
        ...


def build_geometry(
    block: GeometryBlock,
    values: Attributes,
    types: frozenset[str],
    directory: Path,
    context: GeometryContext,
) -> Geometry:
    """The geometry of ``block`` from its merged attribute ``values``."""
    kind = _shape_kind(block, values)
    allowed = set(REQUIRED[kind]) | set(OPTIONAL.get(kind, ()))
    for name in sorted(SHAPE_ATTRIBUTES & values.keys()):
        if name not in allowed:
            raise _fail(
                values[name][1],
                f"attribute '{name}' does not apply to a {kind}",
                "only: " + ", ".join(sorted(allowed)),
            )
    for name in REQUIRED[kind]:
        if name not in values:
            raise SceneError(
                f"{kind} geometry needs '{name}'",
                location=block.span.location(),
                expected=f"'{name}' in the geometry block (a {kind} needs: "
                + ", ".join(REQUIRED[kind])
                + ")",
            )
    shape = _shape(kind, values, directory, context)
    color = _unit_values(values, "color", DEFAULT_COLOR)
    alpha = _unit_values(values, "alpha", (color[3] if len(color) == 4 else 1.0,))[0]
    specular = _unit_values(values, "specular", (0.0, 0.0, 0.0))
    return Geometry(
        shape=shape,
        color=(color[0], color[1], color[2]),
        alpha=alpha,
        specular=(specular[0], specular[1], specular[2]),
        visual=flag(values, "visual", True),
        collision=flag(values, "collision", True),
        no_shadow=flag(values, "no_shadow", False),
        types=types,
    )


def _shape_kind(block: GeometryBlock, values: Attributes) -> str:
    if "mesh" in values:
        if "shape" in values:
            raise _fail(
                values["shape"][1],
                "geometry has both a 'shape' and a 'mesh'",
                "either 'shape KIND;' or 'mesh \"file\";'",
            )
        return "mesh"
    if "shape" not in values:
        raise SceneError(
            "geometry has no shape",
            location=block.span.location(),
            expected="'shape box|sphere|cylinder|cone|grid;' or 'mesh \"file\";'",
        )
    return word(values, "shape", "box")


def _shape(kind: str, values: Attributes, directory: Path, context: GeometryContext) -> Shape:
    if kind == "mesh":
        reference = word(values, "mesh", "")
        attribute = values["mesh"][1]
        span = attribute.value.span if attribute.value is not None else attribute.name_span
        path, data = context.mesh(reference, span, directory)
        sx, sy, sz = _positive(values, "scale", 3, (1.0, 1.0, 1.0))
        return Mesh(uri=reference, path=str(path), scale=(sx, sy, sz), data=data)
    if kind == "box":
        x, y, z = _positive(values, "dimension", 3)
        return Box((x, y, z))
    if kind == "sphere":
        return Sphere(_length(values, "radius"))
    if kind == "cylinder":
        return Cylinder(_length(values, "height"), _length(values, "radius"))
    if kind == "cone":
        start = _length(values, "start_radius", allow_zero=True)
        end = _length(values, "end_radius", allow_zero=True)
        if start == 0.0 and end == 0.0:
            raise _fail(values["end_radius"][1], "a cone with both radii 0", "a radius above 0")
        return Cone(_length(values, "height"), start, end)
    dx, dy = _positive(values, "dimension", 2)
    cx, cy = _positive(values, "delta", 2)
    return Grid((dx, dy), (cx, cy), _length(values, "thickness"))


def _length(values: Attributes, name: str, allow_zero: bool = False) -> float:
    value = number(values, name, 0.0)
    if (value > 0.0 or (allow_zero and value == 0.0)) and math.isfinite(value):
        return value
    raise _fail(
        values[name][1],
        f"'{name}' must be {'>= 0' if allow_zero else 'positive'}, not {value:g}",
        "a length >= 0 (m)" if allow_zero else "a length > 0 (m)",
    )


def _positive(
    values: Attributes, name: str, size: int, default: tuple[float, ...] = ()
) -> tuple[float, ...]:
    """The ``size`` numbers of attribute ``name`` (a single number repeats), all > 0."""
    if name not in values:
        return default
    attribute = values[name][1]
    numbers = vector(values, name, (0.0,) * size)
    if len(numbers) != size:
        raise _fail(
            attribute,
            f"'{name}' needs {size} numbers here, found {len(numbers)}",
            f"a vector of {size} numbers",
        )
    if not all(n > 0.0 and math.isfinite(n) for n in numbers):
        raise _fail(attribute, f"'{name}' values must be positive", "numbers > 0")
    return numbers


def _unit_values(values: Attributes, name: str, default: tuple[float, ...]) -> tuple[float, ...]:
    if name not in values:
        return default
    raw = values[name][0]
    numbers = (raw,) if isinstance(raw, float) else vector(values, name, default)
    if not all(0.0 <= n <= 1.0 for n in numbers):
        raise _fail(values[name][1], f"'{name}' values must be in 0..1", "numbers from 0 to 1")
    return numbers


def _fail(attribute: Attribute, message: str, expected: str) -> SceneError:
    span = attribute.value.span if attribute.value is not None else attribute.name_span
    return SceneError(message, location=span.location(), expected=expected)
