"""Compiled scenes: write a scene to one binary file, load it by memory-mapping.

Loading parses nothing: the file is mapped read-only, its header and checksums are
checked, its tables are range-checked, and the graph's indexes are built from them;
each frame (with its geometry and meshes) is built from aligned numpy views of the map
the first time it is used (:mod:`tmkit.scene.compiled_frames`), behind the same
:class:`~tmkit.scene.graph.SceneGraph` API. Mesh vertices and triangles stay in the
mapped file (no per-vertex copy), so processes that load one compiled scene share its
pages. A robot and an environment compiled separately compose at load
(:func:`load_compiled` with several files); an environment compiled against a base
scene (``base=``) holds only its own frames. The layout is in
:mod:`tmkit.scene.compiled_format`.
"""

from __future__ import annotations

import mmap
import os
import stat
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xxhash

from tmkit.scene import compiled_format as fmt
from tmkit.scene.atomic import write_atomically
from tmkit.scene.compiled_graph import graph_of
from tmkit.scene.compiled_reader import read_tables
from tmkit.scene.compiled_writer import encode
from tmkit.scene.errors import SceneError
from tmkit.scene.fragment import SceneFragment, combine
from tmkit.scene.graph import SceneGraph


@dataclass(frozen=True)
class CompiledInfo:
    """What the header of a compiled scene says (for ``tmkit scene info``)."""

    version: int
    file_size: int
    tables_size: int
    data_size: int
    tables_checksum: int
    data_checksum: int


def write_compiled(graph: SceneGraph, path: str | Path, base: SceneGraph | None = None) -> int:
    """Write ``graph`` (without the frames and pairs of ``base``) to ``path``
    atomically; the number of bytes written."""
    content = encode(SceneFragment.of_graph(graph, exclude=base))
    write_atomically(
        Path(path),
        content,
        what="",
        no_directory="an existing, writable directory for the output",
        no_write="a writable output path",
    )
    return len(content)


def load_compiled(paths: str | Path | Sequence[str | Path], verify: bool = True) -> SceneGraph:
    """The scene graph of one compiled file, or of several composed in order (a robot,
    then environments built against it). ``verify=False`` skips the checksum of the
    mesh data (the tables' checksum is always checked)."""
    if isinstance(paths, str | Path):
        return _Mapped(paths, verify).graph()
    items = list(paths)
    if len(items) == 1:
        return _Mapped(items[0], verify).graph()
    return combine([load_fragment(p, verify) for p in items])


def read_info(path: str | Path) -> CompiledInfo:
    """The header of a compiled scene, after checking both checksums."""
    view = _Mapped(path, verify=True)
    return view.info


def load_fragment(path: str | Path, verify: bool = True) -> SceneFragment:
    """The frames, allowed pairs and provenance of one compiled file."""
    mapped = _Mapped(path, verify)
    return read_tables(mapped).fragment(mapped.name)


class _Mapped:
    """A checked memory map of one compiled scene."""

    def __init__(self, path: str | Path, verify: bool) -> None:
        self.name = os.fspath(path)
        try:
            descriptor = os.open(path, os.O_RDONLY | os.O_CLOEXEC | os.O_NONBLOCK)
            try:
                status = os.fstat(descriptor)
                if not stat.S_ISREG(status.st_mode):
                    raise SceneError(
                        f"cannot read compiled scene {path}: it is not a regular file",
                        expected="a readable .tmks file",
                    )
                size = status.st_size
                if size < fmt.HEADER_SIZE:
                    raise self.error(
                        f"is truncated: {size} bytes, less than the {fmt.HEADER_SIZE}-byte header"
                    )
                self.map = mmap.mmap(descriptor, 0, access=mmap.ACCESS_READ)
            finally:
                os.close(descriptor)
        except OSError as error:
            raise SceneError(
                f"cannot read compiled scene {path}: {error.strerror}",
                expected="a readable .tmks file",
            ) from None
        fields = fmt.HEADER.unpack_from(self.map, 0)
        magic, version, header_size, file_size = fields[:4]
        if magic != fmt.MAGIC:
            raise self.error(f"is not a compiled TMKit scene (it starts with {bytes(magic)!r})")
        if version != fmt.VERSION or header_size != fmt.HEADER_SIZE:
            raise SceneError(
                f"compiled scene {path} has format version {version}; this tmkit reads "
                f"version {fmt.VERSION}",
                expected="a scene recompiled with this tmkit: tmkit scene compile ...",
            )
        if file_size != size:
            raise self.error(
                f"is truncated or damaged: its header says {file_size} bytes, the file has {size}"
            )
        tables_offset, tables_size, data_offset, data_size, tables_hash, data_hash = fields[4:]
        if tables_offset + tables_size > size or data_offset + data_size > size:
            raise self.error("is damaged: its sections lie outside the file")
        self.info = CompiledInfo(version, file_size, tables_size, data_size, tables_hash, data_hash)
        buffer = memoryview(self.map)
        digest = xxhash.xxh3_64()
        digest.update(buffer[: fmt.HASHED_HEADER_BYTES])
        digest.update(buffer[tables_offset : tables_offset + tables_size])
        if digest.intdigest() != tables_hash:
            raise self.error("has a checksum mismatch in its tables (the file is damaged)")
        if (
            verify
            and xxhash.xxh3_64_intdigest(buffer[data_offset : data_offset + data_size]) != data_hash
        ):
            raise self.error("has a checksum mismatch in its mesh data (the file is damaged)")
        del buffer
        self.tables_offset = tables_offset

    def error(self, what: str) -> SceneError:
        return SceneError(
            f"compiled scene {self.name} {what}",
            expected="a complete .tmks file written by tmkit scene compile",
        )

    def array(self, dtype: np.dtype, offset: int, count: int) -> np.ndarray:
        if offset + count * dtype.itemsize > len(self.map):
            raise self.error("is damaged: a table lies outside the file")
        return np.frombuffer(self.map, dtype=dtype, count=count, offset=offset)

    def graph(self) -> SceneGraph:
        """The checked scene graph of this one file."""
        return graph_of(read_tables(self), self.name)
