"""Encode a scene fragment as the bytes of a compiled scene (``.tmks``).

The same fragment always gives the same bytes. Mesh data shared by several geometries
(one :class:`~tmkit.scene.geometry.MeshData`) is stored once.
"""

from __future__ import annotations

import math

import numpy as np
import xxhash

from tmkit.scene import compiled_format as fmt
from tmkit.scene.errors import SceneError
from tmkit.scene.fragment import SceneFragment
from tmkit.scene.geometry import Mesh, MeshData


class _Strings:
    def __init__(self) -> None:
        self.ids: dict[str, int] = {}

    def __call__(self, text: str) -> int:
        if "\0" in text:
            raise SceneError(
                f"cannot compile a name or text containing a NUL character: {text[:40]!r}",
                expected="text without NUL characters",
            )
        index = self.ids.get(text)
        if index is None:
            index = self.ids[text] = len(self.ids)
        return index

    def blob(self) -> bytes:
        return "\0".join(self.ids).encode("utf-8")


def encode(fragment: SceneFragment) -> bytes:
    """The compiled-scene bytes of ``fragment``."""
    strings = _Strings()
    frames = np.zeros(len(fragment.frames), dtype=fmt.FRAME)
    geometry_count = sum(len(f.geometry) for f in fragment.frames)
    geometry = np.zeros(geometry_count, dtype=fmt.GEOMETRY)
    mesh_shapes: list[Mesh] = []
    mesh_index: dict[int, int] = {}
    type_ids: list[int] = []
    position_of: dict[str, int] = {}
    g = 0
    for i, frame in enumerate(fragment.frames):
        record = frames[i]
        ints = record["ints"]
        ints[fmt.F_NAME] = strings(frame.name)
        ints[fmt.F_PARENT] = strings(frame.parent)
        ints[fmt.F_PARENT_INDEX] = position_of.get(frame.parent, -1)
        position_of[frame.name] = i
        ints[fmt.F_VARIABLE] = strings("")
        record["T"] = frame.T_parent_frame
        record["joint"][fmt.J_MULTIPLIER] = 1.0
        record["joint"][fmt.J_LIMITS :] = (-math.inf, math.inf, math.nan, math.nan)
        joint = frame.joint
        if joint is not None:
            ints[fmt.F_KIND] = int(joint.kind)
            ints[fmt.F_VARIABLE] = strings(joint.variable)
            record["joint"][: fmt.J_LIMITS] = (*joint.axis, joint.multiplier, joint.offset)
            if joint.limits is not None:
                limits = joint.limits
                ints[fmt.F_HAS_LIMITS] = 1
                record["joint"][fmt.J_LIMITS :] = (
                    limits.lower,
                    limits.upper,
                    math.nan if limits.velocity is None else limits.velocity,
                    math.nan if limits.effort is None else limits.effort,
                )
        record["T_inertial"] = np.eye(4)
        if frame.inertial is not None:
            ints[fmt.F_HAS_INERTIAL] = 1
            record["inertial"] = (frame.inertial.mass, *frame.inertial.inertia)
            record["T_inertial"] = frame.inertial.T_frame_inertial
        ints[fmt.F_GEOMETRY_FIRST] = g
        ints[fmt.F_GEOMETRY_COUNT] = len(frame.geometry)
        for item in frame.geometry:
            out = geometry[g]
            g += 1
            shape = item.shape
            mesh_id = -1
            reals = out["reals"]
            if isinstance(shape, Mesh):
                key = id(shape)
                if key not in mesh_index:
                    mesh_index[key] = len(mesh_shapes)
                    mesh_shapes.append(shape)
                mesh_id = mesh_index[key]
            else:
                dims = shape.dimensions
                reals[fmt.R_DIMS : fmt.R_DIMS + len(dims)] = dims
            reals[fmt.R_COLOR : fmt.R_ALPHA] = item.color
            reals[fmt.R_ALPHA] = item.alpha
            reals[fmt.R_SPECULAR :] = item.specular
            out["T"] = item.T_frame_geometry
            out["ints"][: fmt.G_TYPES_COUNT + 1] = (
                int(shape.kind),
                item.visual,
                item.collision,
                item.no_shadow,
                mesh_id,
                len(type_ids),
                len(item.types),
            )
            type_ids.extend(strings(t) for t in sorted(item.types))
    allowed = [strings(name) for pair in fragment.allowed for name in pair]
    lists = [strings(s) for s in fragment.metadata.sources]
    urdf_first = len(lists)
    lists += [strings(s) for s in fragment.metadata.urdf_paths]
    root_id = strings(fragment.root)
    description = fragment.metadata.robot_description.encode("utf-8")
    meshes = np.zeros(len(mesh_shapes), dtype=fmt.MESH)
    mesh_ints = meshes["ints"]
    for i, mesh in enumerate(mesh_shapes):
        mesh_ints[i, fmt.M_URI] = strings(mesh.uri)
        mesh_ints[i, fmt.M_PATH] = strings(mesh.path)
        mesh_ints[i, fmt.M_SHA256] = strings(mesh.data.sha256 if mesh.data is not None else "")
        meshes[i]["scale"] = mesh.scale
    blob = strings.blob()
    parts: list[tuple[int, bytes]] = []  # (offset, bytes), in file order
    position = fmt.HEADER_SIZE
    directory_offset = position
    position = fmt.align(position + fmt.DIRECTORY.size)
    sections: list[bytes | None] = [
        blob,
        frames.tobytes(),
        geometry.tobytes(),
        None,  # the mesh table: filled in once the data offsets are known
        np.asarray(type_ids, dtype=fmt.U32).tobytes(),
        np.asarray(allowed, dtype=fmt.U32).tobytes(),
        np.asarray(lists, dtype=fmt.U32).tobytes(),
        description,
    ]
    offsets = []
    for content in sections:
        offsets.append(position)
        if content:
            parts.append((position, content))
        position = fmt.align(position + (meshes.nbytes if content is None else len(content)))
    tables_end = position
    data_offset = fmt.align(tables_end)
    position = data_offset
    buffers: dict[int, tuple[int, int]] = {}
    data_parts: list[tuple[int, bytes]] = []
    for i, mesh in enumerate(mesh_shapes):
        data = mesh.data
        if data is None:
            continue
        mesh_ints[i, fmt.M_HAS_DATA] = 1
        key = id(data)
        if key not in buffers:
            vertex_offset = position
            vertex_bytes = _vertices(data)
            position = fmt.align(position + len(vertex_bytes))
            triangle_offset = position
            triangle_bytes = np.ascontiguousarray(data.triangles, dtype=fmt.INDEX).tobytes()
            position = fmt.align(position + len(triangle_bytes))
            data_parts += [(vertex_offset, vertex_bytes), (triangle_offset, triangle_bytes)]
            buffers[key] = (vertex_offset, triangle_offset)
        mesh_ints[i, fmt.M_VERTEX_OFFSET], mesh_ints[i, fmt.M_TRIANGLE_OFFSET] = buffers[key]
        mesh_ints[i, fmt.M_VERTEX_COUNT] = len(data.vertices)
        mesh_ints[i, fmt.M_TRIANGLE_COUNT] = len(data.triangles)
    parts.append((offsets[3], meshes.tobytes()))
    file_size = max(position, data_offset)
    directory = fmt.DIRECTORY.pack(
        offsets[0], len(blob),
        offsets[1], len(frames),
        offsets[2], len(geometry),
        offsets[3], len(meshes),
        offsets[4], len(type_ids),
        offsets[5], len(fragment.allowed),
        offsets[6], len(lists),
        offsets[7], len(description),
        root_id, 0, len(fragment.metadata.sources), urdf_first,
        len(fragment.metadata.urdf_paths),
    )  # fmt: skip
    out = bytearray(file_size)
    out[directory_offset : directory_offset + len(directory)] = directory
    for offset, content in parts + data_parts:
        out[offset : offset + len(content)] = content
    tables_size = tables_end - fmt.HEADER_SIZE
    data_size = file_size - data_offset
    header = bytearray(
        fmt.HEADER.pack(
            fmt.MAGIC,
            fmt.VERSION,
            fmt.HEADER_SIZE,
            file_size,
            fmt.HEADER_SIZE,
            tables_size,
            data_offset,
            data_size,
            0,
            0,
        )
    )
    out[: len(header)] = header
    digest = xxhash.xxh3_64()
    digest.update(bytes(out[: fmt.HASHED_HEADER_BYTES]))
    digest.update(bytes(out[fmt.HEADER_SIZE : fmt.HEADER_SIZE + tables_size]))
    tables_hash = digest.intdigest()
    data_hash = xxhash.xxh3_64_intdigest(bytes(out[data_offset:file_size]))
    out[: fmt.HEADER.size] = fmt.HEADER.pack(
        fmt.MAGIC,
        fmt.VERSION,
        fmt.HEADER_SIZE,
        file_size,
        fmt.HEADER_SIZE,
        tables_size,
        data_offset,
        data_size,
        tables_hash,
        data_hash,
    )
    return bytes(out)


def _vertices(data: MeshData) -> bytes:
    return np.ascontiguousarray(data.vertices, dtype=fmt.VERTEX).tobytes()
