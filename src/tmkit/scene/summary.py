"""What ``tmkit scene check`` and ``tmkit scene info`` report about a scene.

:func:`summarize` counts a scene's (or a compiled fragment's) frames, joints,
variables, geometry, meshes and allowed pairs; :func:`format_summary` renders the
counts as text for the command line.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass

from tmkit.scene.frame import Frame, JointKind
from tmkit.scene.geometry import Mesh, MeshData
from tmkit.scene.graph import SceneGraph, SceneMetadata


@dataclass(frozen=True)
class SceneSummary:
    root: str
    frames: int
    fixed: int
    revolute: int
    prismatic: int
    variables: tuple[str, ...]
    mimic: int
    limited: int
    shapes: tuple[tuple[str, int], ...]
    visual: int
    collision: int
    meshes: int
    vertices: int
    triangles: int
    types: tuple[tuple[str, int], ...]
    allowed: int
    sources: tuple[str, ...]
    robot: bool
    external_parents: tuple[str, ...]


def summarize(graph: SceneGraph) -> SceneSummary:
    """The counts of a whole scene graph."""
    return summarize_frames(
        list(graph.frames()), len(graph.allowed_collisions), graph.root, graph.metadata
    )


def summarize_frames(
    frames: Iterable[Frame], allowed: int, root: str, metadata: SceneMetadata
) -> SceneSummary:
    """The counts of ``frames`` (a scene, or a fragment whose parents may lie outside)."""
    frame_list = list(frames)
    names = {f.name for f in frame_list}
    kinds = Counter(f.joint.kind if f.joint else JointKind.FIXED for f in frame_list)
    variables: dict[str, None] = {}
    mimic = limited = 0
    shapes: Counter[str] = Counter()
    types: Counter[str] = Counter()
    visual = collision = 0
    mesh_data: dict[int, MeshData] = {}
    for frame in frame_list:
        joint = frame.joint
        if joint is not None:
            if joint.variable in variables:
                mimic += 1
            else:
                variables[joint.variable] = None
            limited += joint.limits is not None and joint.limits.bounded
        for geometry in frame.geometry:
            shapes[geometry.shape.kind.name.lower()] += 1
            visual += geometry.visual
            collision += geometry.collision
            if isinstance(geometry.shape, Mesh) and geometry.shape.data is not None:
                mesh_data[id(geometry.shape.data)] = geometry.shape.data
        for type_name in frame.types:
            types[type_name] += 1
    return SceneSummary(
        root=root,
        frames=len(frame_list),
        fixed=kinds[JointKind.FIXED],
        revolute=kinds[JointKind.REVOLUTE],
        prismatic=kinds[JointKind.PRISMATIC],
        variables=tuple(variables),
        mimic=mimic,
        limited=limited,
        shapes=tuple(sorted(shapes.items())),
        visual=visual,
        collision=collision,
        meshes=len(mesh_data),
        vertices=sum(len(d.vertices) for d in mesh_data.values()),
        triangles=sum(len(d.triangles) for d in mesh_data.values()),
        types=tuple(sorted(types.items())),
        allowed=allowed,
        sources=metadata.sources,
        robot=bool(metadata.robot_description),
        external_parents=tuple(
            sorted({f.parent for f in frame_list if f.parent != root and f.parent not in names})
        ),
    )


def format_summary(summary: SceneSummary) -> str:
    """The summary as lines of text."""
    joints = summary.revolute + summary.prismatic
    lines = [
        f"frames:      {summary.frames} under root '{summary.root}' "
        f"({summary.fixed} fixed, {summary.revolute} revolute, {summary.prismatic} prismatic)",
        f"joints:      {joints} ({summary.mimic} sharing a variable, "
        f"{summary.limited} with position limits)",
        f"variables:   {len(summary.variables)}"
        + (f": {', '.join(summary.variables)}" if summary.variables else ""),
        "geometry:    "
        + (", ".join(f"{count} {shape}" for shape, count in summary.shapes) or "none")
        + f" ({summary.visual} visual, {summary.collision} collision)",
        f"meshes:      {summary.meshes} loaded ({summary.vertices} vertices, "
        f"{summary.triangles} triangles)",
        "types:       "
        + (", ".join(f"{name} ({count})" for name, count in summary.types) or "none"),
        f"allowed:     {summary.allowed} allowed collision pairs",
        f"robot:       {'URDF robot description included' if summary.robot else 'none'}",
    ]
    if summary.external_parents:
        lines.append(
            "extends:     frames hang under frames of another scene: "
            + ", ".join(summary.external_parents)
        )
    if summary.sources:
        lines.append(f"sources:     {', '.join(summary.sources)}")
    return "\n".join(lines)
