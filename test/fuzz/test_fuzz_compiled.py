"""Fuzzing compiled scenes (.tmks, tmkit.scene.compiled): truncated, corrupted and
re-sealed files load or give a SceneError naming the file, within 1 s.

"Re-sealed" files have their checksums recomputed after the damage, so the damage
reaches the table reader (which trusts what the checksum proved) instead of being
caught by the checksum: a hostile or buggy writer, not only a bad disk.
"""

from __future__ import annotations

import struct
from pathlib import Path

import pytest
import xxhash
from hypothesis import strategies as st

from fuzz.harness import Target, Workspace, property_test
from fuzz.strategies import Corpus, FuzzCase, mutated
from tmkit.scene import SceneError
from tmkit.scene import compiled_format as fmt
from tmkit.scene.compiled import load_compiled, write_compiled
from tmkit.scene.compose import load_scene

NAME = "fuzz.tmks"
#: 32- and 64-bit little-endian values that break offsets, counts and indices.
EXTREMES = tuple(
    struct.pack(form, value)
    for form, values in (("<I", (0, 1, 2**31, 2**32 - 1)), ("<Q", (2**63, 2**64 - 1)))
    for value in values
)


def corpus(workspace: Workspace) -> Corpus:
    """Compiled scenes of the shipped table and blocks, and of the Baxter blocks scene
    (written once per workspace)."""
    if "compiled" not in workspace.scratch:
        scenes = workspace.root / "config" / "scenes" / "baxter"
        files = []
        for name, sources in (
            ("table-blocks.tmks", [scenes / "table.robray", scenes / "blocks.robray"]),
            ("baxter-blocks.tmks", [scenes / "baxter-blocks.robray"]),
        ):
            path = workspace.root / "corpus" / name
            write_compiled(load_scene(sources, load_meshes=False), path)
            files.append((f"corpus/{name}", path.read_bytes()))
        workspace.scratch["compiled"] = Corpus(tuple(files), extra=EXTREMES)
    corpus = workspace.scratch["compiled"]
    assert isinstance(corpus, Corpus)
    return corpus


def reseal(data: bytes) -> bytes:
    """``data`` with its header's file size and both checksums made to match again."""
    if len(data) < fmt.HEADER_SIZE or data[:8] != fmt.MAGIC:
        return data
    fields = list(fmt.HEADER.unpack_from(data, 0))
    fields[3] = len(data)
    out = bytearray(data)
    fmt.HEADER.pack_into(out, 0, *fields)
    t_off, t_size, d_off, d_size = fields[4:8]
    digest = xxhash.xxh3_64()
    digest.update(bytes(out[: fmt.HASHED_HEADER_BYTES]))
    digest.update(bytes(out[t_off : t_off + t_size]))
    fields[8] = digest.intdigest()
    fields[9] = xxhash.xxh3_64_intdigest(bytes(out[d_off : d_off + d_size]))
    fmt.HEADER.pack_into(out, 0, *fields)
    return bytes(out)


@st.composite
def resealed(draw: st.DrawFn, real: Corpus) -> FuzzCase:
    case = draw(mutated(real, NAME, max_steps=4))
    (name, data), = case.files  # fmt: skip
    return FuzzCase(((name, reseal(data)),), name, case.how + ", re-sealed")


def cases(workspace: Workspace) -> st.SearchStrategy[FuzzCase]:
    real = corpus(workspace)
    return st.one_of(mutated(real, NAME), resealed(real), resealed(real))


def load(path: Path) -> object:
    graph = load_compiled(path)
    # a compiled scene's frames are built on first use: build them all, as users do
    return [(frame.geometry, frame.joint, frame.inertial) for frame in graph.frames()]


TARGET = Target("compiled scenes", SceneError, cases, load, located="file")

test_compiled_seed_set = property_test(TARGET, 250, derandomize=True)
test_compiled_long_run = pytest.mark.slow(property_test(TARGET, 100_000, derandomize=False))
