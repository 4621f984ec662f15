"""The scene graph of one complete compiled scene, built from its tables directly.

A compiled file stores, for each frame, the index of its parent in the file's frame
table (format version 2). When every parent index points to an earlier frame (or the
frame hangs under the root), the frames form a tree with no search for cycles or
unknown parents; the rest of what :func:`~tmkit.scene.graph_index.index_frames`
checks (unique names, allowed pairs that name frames) is a few vectorized tests on
the tables. A file that passes builds its graph's indexes from names alone, without
those searches and without building a frame (its frame map starts from the file's
:class:`~tmkit.scene.compiled_frames.FrameTable`, which builds each frame on first
use); one that does not (an environment compiled against a robot, whose parents are
in another file, or a damaged file) goes through the general composition, which
explains what is wrong in terms of the file.
"""

from __future__ import annotations

import operator

import numpy as np

from tmkit.scene import compiled_format as fmt
from tmkit.scene.compiled_reader import Tables
from tmkit.scene.errors import SceneError
from tmkit.scene.fragment import combine
from tmkit.scene.graph import SceneGraph
from tmkit.scene.graph_index import index_tree


def graph_of(tables: Tables, source: str) -> SceneGraph:
    """The checked scene graph of ``tables`` (read from file ``source``)."""
    allowed = _tree_pairs(tables)
    if allowed is None:
        try:
            return combine([tables.fragment(source)])
        except SceneError as error:
            if error.location is not None or source in error.message:
                raise
            # A sealed file whose frames do not form a scene (a cycle, an unknown
            # parent): say which file.
            raise SceneError(
                f"compiled scene {source}: {error.message}", expected=error.expected
            ) from error
    index = index_tree(tables.frames, tables.names, tables.parents, allowed)
    return SceneGraph(
        tables.root,
        index.frames,
        index.children,
        index.allowed,
        tables.metadata,
        stamp=index.stamp,
    )


def _tree_pairs(tables: Tables) -> frozenset[tuple[str, str]] | None:
    """The allowed pairs, each as (a, b) with a <= b, when the frames of ``tables``
    form a tree under the root by themselves and every pair names two of them; else
    ``None``."""
    ints = tables.frame_ints
    names = tables.names
    count = len(names)
    name_set = set(names)
    if len(name_set) != count or tables.root in name_set:
        return None
    parent_index = ints[:, fmt.F_PARENT_INDEX]
    parent_ids = ints[:, fmt.F_PARENT]
    name_ids = ints[:, fmt.F_NAME]
    inside = parent_index >= 0
    # parents first: each parent index is -1 (outside) or that of an earlier frame
    if count and not bool(np.all((parent_index >= -1) & (parent_index < np.arange(count)))):
        return None
    # the name a parent index points to is the parent named, and outside is the root
    if not np.array_equal(parent_ids[inside], name_ids[parent_index[inside]]):
        return None
    if not bool(np.all(parent_ids[~inside] == tables.root_id)):
        return None
    ids = tables.allowed_ids
    if len(ids):
        is_frame = np.zeros(len(tables.strings), dtype=bool)
        is_frame[name_ids] = True
        if not bool(is_frame[ids].all()):
            return None
    name_of = tables.strings.__getitem__
    first = list(map(name_of, ids[0::2].tolist()))
    second = list(map(name_of, ids[1::2].tolist()))
    if all(map(operator.le, first, second)):  # as the writer stores them
        return frozenset(zip(first, second, strict=True))
    return frozenset((a, b) if a <= b else (b, a) for a, b in zip(first, second, strict=True))
