"""The layout of compiled scene files (``.tmks``), version 2.

All integers and floats are little-endian. The file is::

    header     128 bytes   magic, version, sizes and offsets, two checksums
    tables     at 64-byte boundaries: the section directory, the string blob,
               frames, geometry, meshes, type ids, allowed pairs, lists, the robot
               description (UTF-8)
    data       at a 64-byte boundary: mesh vertex (float32 × 3) and triangle
               (uint32 × 3) buffers, each at a 64-byte boundary

Version 2 added the frame index of each frame's parent (what the loader needs to build
the graph's indexes without searching: parents come first, so there is no cycle),
grouped each record's integers and floats into vectors, and moved the robot
description out of the string blob. Files of version 1 are refused with a request to
recompile.

The tables checksum (XXH3-64) covers the header's first 56 bytes and the tables; the
data checksum covers the data section. Strings are one UTF-8 blob of NUL-separated
strings, referred to by index (each string once). Every record type is a numpy
structured dtype whose float fields sit at 8-byte offsets, so the loader's arrays are
aligned views of the memory map.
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

# Each record keeps its integers in one int32 vector and its floats in float64 vectors
# (columns named below), so the loader reads a whole table with a handful of numpy
# calls (one ``tolist`` per group) instead of one per field.

#: columns of FRAME["ints"]: string ids of the name, parent and variable (the empty
#: string for fixed frames); the parent's index in this file's frame table (always an
#: earlier frame) or -1 when the parent is outside the file (the root, or a frame of a
#: scene compiled apart); the joint kind; flags; the frame's geometry range.
(F_NAME, F_PARENT, F_VARIABLE, F_PARENT_INDEX, F_KIND, F_HAS_LIMITS, F_HAS_INERTIAL,
 F_GEOMETRY_FIRST, F_GEOMETRY_COUNT) = range(9)  # fmt: skip
#: columns of FRAME["joint"]: axis x, y, z, multiplier, offset, lower, upper, velocity
#: (NaN: unknown), effort (NaN: unknown).
J_AXIS, J_MULTIPLIER, J_OFFSET, J_LIMITS = 0, 3, 4, 5
#: columns of FRAME["inertial"]: mass, then ixx, ixy, ixz, iyy, iyz, izz.
I_MASS, I_INERTIA = 0, 1

FRAME = np.dtype(
    [
        ("ints", "<i4", (10,)),  # 9 columns and padding (floats at 8-byte offsets)
        ("T", "<f8", (4, 4)),
        ("joint", "<f8", (9,)),
        ("inertial", "<f8", (7,)),
        ("T_inertial", "<f8", (4, 4)),
    ]
)

#: columns of GEOMETRY["ints"]: shape kind, visual, collision, no_shadow, index in the
#: mesh table (-1 for primitive shapes), range in the type ids table.
G_SHAPE, G_VISUAL, G_COLLISION, G_NO_SHADOW, G_MESH, G_TYPES_FIRST, G_TYPES_COUNT = range(7)
#: columns of GEOMETRY["reals"]: 5 shape dimensions, colour r, g, b, alpha, specular
#: r, g, b.
R_DIMS, R_COLOR, R_ALPHA, R_SPECULAR = 0, 5, 8, 9

GEOMETRY = np.dtype(
    [
        ("ints", "<i4", (8,)),  # 7 columns and padding
        ("reals", "<f8", (12,)),
        ("T", "<f8", (4, 4)),
    ]
)

#: columns of MESH["ints"]: string ids of the URI, the resolved path and the SHA-256;
#: whether it has data; byte offset in the file and count of its vertices, and of its
#: triangles.
(M_URI, M_PATH, M_SHA256, M_HAS_DATA, M_VERTEX_OFFSET, M_VERTEX_COUNT, M_TRIANGLE_OFFSET,
 M_TRIANGLE_COUNT) = range(8)  # fmt: skip

MESH = np.dtype([("ints", "<u8", (8,)), ("scale", "<f8", (3,))])

U32 = np.dtype("<u4")
VERTEX = np.dtype("<f4")
INDEX = np.dtype("<u4")


def align(offset: int) -> int:
    """``offset`` rounded up to the next multiple of :data:`ALIGNMENT`."""
    return (offset + ALIGNMENT - 1) // ALIGNMENT * ALIGNMENT
