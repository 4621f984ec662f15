"""The layout of compiled scene files (``.tmks``), version 2.

All integers and floats are little-endian. The file is::

    header     128 bytes   magic, version, sizes and offsets, two checksums
    tables     at 64-byte boundaries: the section directory, the string blob,
               frames, geometry, meshes, type ids, allowed pairs, lists, the robot
               description (UTF-8)
    data       at a 64-byte boundary: mesh vertex (float32 × 3) and triangle
               (uint32 × 3) buffers, each at a 64-byte boundary

Version 2 added the frame index of each frame's parent (what the loader needs to build
the graph's indexes without searching: parents come first, so there is no cycle) and
moved the robot description out of the string blob. Files of version 1 are refused
with a request to recompile.

The tables checksum (XXH3-64) covers the header's first 56 bytes and the tables; the
data checksum covers the data section. Strings are one UTF-8 blob of NUL-separated
strings, referred to by index. Every record type is a numpy structured dtype whose
float fields sit at 8-byte offsets, so the loader's arrays are aligned views of the
memory map.
"""

from __future__ import annotations

import struct

import numpy as np

MAGIC = b"TMKSCENE"
VERSION = 2
ALIGNMENT = 64
HEADER_SIZE = 128

#: magic, version, header size, file size, tables offset, tables size, data offset,
#: data size, tables checksum, data checksum
HEADER = struct.Struct("<8sIIQQQQQQQ")
HASHED_HEADER_BYTES = 56  # magic .. data size: what the tables checksum includes

#: (offset, count) of: strings (count = bytes), frames, geometry, meshes, type ids,
#: allowed pairs, lists, the robot description (count = bytes); then the string id of
#: the root name, and (first, count) in the lists table of the sources and URDF paths.
DIRECTORY = struct.Struct("<" + "QQ" * 8 + "IIIII")

FRAME = np.dtype(
    [
        ("name", "<u4"),
        ("parent", "<u4"),
        ("variable", "<u4"),
        ("parent_index", "<i4"),  # in this file's frame table (earlier); -1: outside it
        ("kind", "u1"),
        ("has_limits", "u1"),
        ("has_inertial", "u1"),
        ("pad", "u1", (5,)),
        ("T", "<f8", (4, 4)),
        ("axis", "<f8", (3,)),
        ("multiplier", "<f8"),
        ("offset", "<f8"),
        ("limits", "<f8", (4,)),  # lower, upper, velocity (NaN: unknown), effort (NaN)
        ("geometry_first", "<u4"),
        ("geometry_count", "<u4"),
        ("mass", "<f8"),
        ("T_inertial", "<f8", (4, 4)),
        ("inertia", "<f8", (6,)),
    ]
)

GEOMETRY = np.dtype(
    [
        ("shape", "u1"),
        ("visual", "u1"),
        ("collision", "u1"),
        ("no_shadow", "u1"),
        ("mesh", "<i4"),  # index in the mesh table, -1 for primitive shapes
        ("types_first", "<u4"),
        ("types_count", "<u4"),
        ("dims", "<f8", (5,)),
        ("T", "<f8", (4, 4)),
        ("color", "<f8", (3,)),
        ("alpha", "<f8"),
        ("specular", "<f8", (3,)),
    ]
)

MESH = np.dtype(
    [
        ("uri", "<u4"),
        ("path", "<u4"),
        ("sha256", "<u4"),
        ("has_data", "<u4"),
        ("scale", "<f8", (3,)),
        ("vertex_offset", "<u8"),  # byte offset in the file
        ("vertex_count", "<u8"),
        ("triangle_offset", "<u8"),
        ("triangle_count", "<u8"),
    ]
)

U32 = np.dtype("<u4")
VERTEX = np.dtype("<f4")
INDEX = np.dtype("<u4")


def align(offset: int) -> int:
    """``offset`` rounded up to the next multiple of :data:`ALIGNMENT`."""
    return (offset + ALIGNMENT - 1) // ALIGNMENT * ALIGNMENT
