"""Shared memory between the node's process and the control loop's process: named
numpy arrays in one ``multiprocessing.shared_memory`` block, and seqlocks over them.

A :class:`SharedArrays` is made by the node (``create=True``) from a layout (name →
shape and dtype) and opened by name in the loop's process. A :class:`Seqlock` guards a
group of arrays with one writer: the writer makes the sequence odd, writes, makes it
even again; a reader copies, and retries if the sequence was odd or changed meanwhile
(on x86 stores become visible in program order, which is all this needs). Writing
allocates nothing; reading copies into the caller's arrays.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from multiprocessing import shared_memory

import numpy as np

Layout = Mapping[str, tuple[tuple[int, ...], str]]

_ALIGN = 64


class SharedArrays:
    """Arrays by name in one shared memory block."""

    def __init__(self, layout: Layout, name: str | None = None, create: bool = False) -> None:
        offsets: dict[str, int] = {}
        size = 0
        for key, (shape, dtype) in layout.items():
            offsets[key] = size
            nbytes = int(np.prod(shape, dtype=np.int64)) * np.dtype(dtype).itemsize
            size += (nbytes + _ALIGN - 1) // _ALIGN * _ALIGN
        self.layout = dict(layout)
        self._memory = shared_memory.SharedMemory(name=name, create=create, size=max(size, 1))
        # (A process started with the spawn method shares its parent's resource tracker:
        # attaching registers the same name again, which is harmless; only the creator
        # unlinks it, and that unregisters it.)
        self._owner = create
        self.arrays: dict[str, np.ndarray] = {}
        for key, (shape, dtype) in layout.items():
            array = np.ndarray(shape, dtype=dtype, buffer=self._memory.buf, offset=offsets[key])
            if create:
                array.fill(0)
            self.arrays[key] = array

    @property
    def name(self) -> str:
        return self._memory.name

    def __getitem__(self, key: str) -> np.ndarray:
        return self.arrays[key]

    def close(self) -> None:
        """Detach (and, for the creator, remove) the block."""
        self.arrays.clear()
        self._memory.close()
        if self._owner:
            self._memory.unlink()


class Seqlock:
    """One writer, any readers, over ``arrays`` (views into shared memory), with the
    sequence counter ``sequence`` (an int64 array of one)."""

    def __init__(self, sequence: np.ndarray, arrays: Sequence[np.ndarray]) -> None:
        self.sequence = sequence
        self.arrays = tuple(arrays)
        self._value = int(sequence[0])

    # ---------------------------------------------------------------- writer
    def begin(self) -> None:
        self._value += 1
        self.sequence[0] = self._value

    def end(self) -> None:
        self._value += 1
        self.sequence[0] = self._value

    # ---------------------------------------------------------------- reader
    def read(self, out: Sequence[np.ndarray], attempts: int = 1000) -> int:
        """Copy the arrays into ``out`` (same shapes) consistently; the sequence number
        read (even), or -1 if the writer kept writing through every attempt."""
        for _ in range(attempts):
            before = int(self.sequence[0])
            if before % 2:
                continue
            for source, target in zip(self.arrays, out, strict=True):
                np.copyto(target, source)
            if int(self.sequence[0]) == before:
                return before
        return -1


def copies(arrays: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Arrays shaped like ``arrays`` for a reader to copy into."""
    return [np.zeros_like(a) for a in arrays]


def names_layout(
    prefix: str, n: int, fields: Sequence[str]
) -> dict[str, tuple[tuple[int, ...], str]]:
    """``prefix.field`` → (n,) float64 for each of ``fields``."""
    return {f"{prefix}.{f}": ((n,), "float64") for f in fields}
