"""Robustness: damaged scene files, URDFs and compiled scenes give a SceneError (or
load), never another exception — so the command line never shows a traceback."""

from __future__ import annotations

import contextlib
import random
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tmkit.scene import SceneError
from tmkit.scene.compiled import load_compiled, write_compiled
from tmkit.scene.compose import load_scene

SCENES = Path(__file__).resolve().parents[2] / "config" / "scenes" / "baxter"
TABLE = (SCENES / "table.robray").read_text() + (SCENES / "blocks.robray").read_text()
SMALL_URDF = """<robot name="r">
  <material name="m"><color rgba="1 0 0 1"/></material>
  <link name="a"><inertial><origin xyz="0 0 0"/><mass value="1"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><box size="1 1 1"/></geometry>
      <material name="m"/></visual>
    <collision><geometry><cylinder radius="0.1" length="0.2"/></geometry></collision></link>
  <link name="b"/><link name="c"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="k" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="1" velocity="1" effort="1"/><mimic joint="j" multiplier="2"/></joint>
</robot>
"""
TOKENS = [
    *(" ", "{", "}", ";", "[", "]", ",", "(", ")", "-", "*", "/", "^", '"', "#", "/*", "\n"),
    *("frame", "geometry", "class", "isa", "parent", "def", "include", "0", ".5", "1e3"),
    *("block", "shape", "box", "dimension", "type", "revolute", "limits", "π"),
]


def mutate(text: str, rng: random.Random, edits: int) -> str:
    chars = list(text)
    for _ in range(edits):
        position = rng.randrange(len(chars) + 1)
        action = rng.random()
        if action < 0.4 and chars:
            del chars[min(position, len(chars) - 1)]
        elif action < 0.8:
            chars.insert(position, rng.choice(TOKENS))
        elif chars:
            chars[min(position, len(chars) - 1)] = rng.choice(TOKENS)
    return "".join(chars)


def loads_or_scene_error(sources: list[Path]) -> None:
    try:
        load_scene(sources, load_meshes=False)
    except SceneError as error:
        rendered = str(error)
        assert rendered and "Traceback" not in rendered


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.integers(0, 2**32 - 1), st.integers(1, 6))
def test_mutated_scene_files(tmp_path: Path, seed: int, edits: int) -> None:
    path = tmp_path / "scene.robray"
    path.write_text(mutate(TABLE, random.Random(seed), edits))
    loads_or_scene_error([path])


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.text(max_size=200))
def test_arbitrary_text(tmp_path: Path, text: str) -> None:
    path = tmp_path / "scene.robray"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    loads_or_scene_error([path])


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.integers(0, 2**32 - 1), st.integers(1, 4))
def test_mutated_urdf(tmp_path: Path, seed: int, edits: int) -> None:
    rng = random.Random(seed)
    chars = list(SMALL_URDF)
    pieces = ['"', "<", ">", "/", " ", "x", "-", "0", "1e9", "nan", "inf", "name=", "joint"]
    for _ in range(edits):
        position = rng.randrange(len(chars))
        if rng.random() < 0.5:
            del chars[position]
        else:
            chars.insert(position, rng.choice(pieces))
    path = tmp_path / "robot.urdf"
    path.write_text("".join(chars))
    loads_or_scene_error([path])


@pytest.fixture(scope="module")
def compiled_bytes(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    path = tmp_path_factory.mktemp("fuzz") / "table.tmks"
    write_compiled(load_scene([SCENES / "table.robray", SCENES / "blocks.robray"]), path)
    return path.read_bytes()


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.integers(0, 2**32 - 1), st.integers(1, 8), st.booleans())
def test_damaged_compiled_scenes(
    tmp_path: Path, compiled_bytes: bytes, seed: int, flips: int, truncate: bool
) -> None:
    rng = random.Random(seed)
    data = bytearray(compiled_bytes)
    for _ in range(flips):
        data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
    if truncate:
        data = data[: rng.randrange(len(data))]
    path = tmp_path / "damaged.tmks"
    path.write_bytes(bytes(data))
    with contextlib.suppress(SceneError):
        load_compiled(path)
