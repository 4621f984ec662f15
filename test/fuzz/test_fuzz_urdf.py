"""Fuzzing URDF import (lxml check, then yourdfpy, in tmkit.scene): every input loads or
gives a SceneError naming file, line and column, within 1 s."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import strategies as st

from fuzz.harness import Target, Workspace, property_test
from fuzz.strategies import DEPTHS, Corpus, FuzzCase, mutated, numbers
from tmkit.scene import SceneError
from tmkit.scene.compose import load_scene
from tmkit.scene.packages import default_search_path, resolve

BAXTER = "package://example-robot-data/robots/baxter_description/urdf/baxter.urdf"
TOKENS = (
    *("<", ">", "/>", "</", '"', "'", "=", " ", "\n", "<link", "</link>", "<joint", "</joint>"),
    *('name="', 'type="revolute"', 'type="floating"', 'type="planar"', 'type="continuous"'),
    *('xyz="nan 0 0"', 'rpy="inf -inf 0"', 'xyz="1e999 0 0"', 'xyz="0 0"', 'xyz="a b c"'),
    *('<limit lower="1" upper="-1" effort="x" velocity="-1"/>', '<mimic joint="base"/>'),
    *('<axis xyz="0 0 0"/>', '<parent link="nowhere"/>', '<child link="base"/>'),
    *('<mesh filename="package://nowhere/x.stl" scale="0 nan 1"/>', '<mesh filename=""/>'),
    *('<box size="-1 0 nan"/>', '<sphere radius="inf"/>', '<cylinder radius="1"/>'),
    *("&amp;", "&#0;", "&#x110000;", "&undefined;", "<![CDATA[", "]]>", "<!--", "-->"),
    *('<!DOCTYPE r [<!ENTITY e "eee">]>', "&e;", '<?xml version="1.0" encoding="latin-1"?>'),
    *('<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]>', "&x;", "<robot>", "</robot>"),
)


def corpus(workspace: Workspace) -> Corpus:
    baxter = resolve(BAXTER, Path.cwd(), default_search_path())
    arm = workspace.root / "corpus" / "arm.urdf"
    return Corpus(
        (("corpus/baxter.urdf", baxter.read_bytes()), ("corpus/arm.urdf", arm.read_bytes())),
        TOKENS,
    )


def _single(text: str, how: str) -> FuzzCase:
    return FuzzCase((("corpus/generated.urdf", text.encode("utf-8", "surrogatepass")),),
                    "corpus/generated.urdf", how)  # fmt: skip


def _chain(links: int, joint_type: str = "revolute") -> str:
    parts = ['<robot name="r"><link name="l0"/>']
    for i in range(1, links):
        parts.append(
            f'<link name="l{i}"/><joint name="j{i}" type="{joint_type}"><parent link="l{i - 1}"/>'
            f'<child link="l{i}"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        )
    return "".join(parts) + "</robot>"


def _mimic_cycle(count: int) -> str:
    parts = ['<robot name="r"><link name="l0"/>']
    for i in range(1, count + 1):
        follows = (i % count) + 1
        parts.append(
            f'<link name="l{i}"/><joint name="j{i}" type="revolute"><parent link="l0"/>'
            f'<child link="l{i}"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
            f'<mimic joint="j{follows}"/></joint>'
        )
    return "".join(parts) + "</robot>"


def _entity_bomb(levels: int) -> str:
    entities = ['<!ENTITY e0 "lol">']
    for i in range(1, levels):
        entities.append(f'<!ENTITY e{i} "{("&e" + str(i - 1) + ";") * 10}">')
    robot = f'<robot name="&e{levels - 1};"><link name="a"/></robot>'
    return f"<!DOCTYPE robot [{''.join(entities)}]>{robot}"


_NUMBER = numbers()


@st.composite
def structural(draw: st.DrawFn) -> FuzzCase:
    """Deep XML, long kinematic chains, mimic cycles, entity expansion, odd numbers."""
    depth = draw(DEPTHS)
    n = _NUMBER
    kind = draw(st.sampled_from(["xml depth", "chain", "mimic cycle", "entities", "numbers"]))
    if kind == "xml depth":
        text = '<robot name="r"><link name="a">' + "<visual>" * depth + "</visual>" * depth
        text += "</link></robot>"
    elif kind == "chain":
        text = _chain(min(depth, 1000), draw(st.sampled_from(["revolute", "fixed", "continuous"])))
    elif kind == "mimic cycle":
        text = _mimic_cycle(min(depth, 500))
    elif kind == "entities":
        text = _entity_bomb(draw(st.integers(2, 9)))
    else:
        text = (
            '<robot name="r"><link name="a"><inertial><mass value="{}"/><inertia ixx="{}" '
            'ixy="0" ixz="0" iyy="{}" iyz="0" izz="1"/></inertial><visual><origin xyz="{} 0 0" '
            'rpy="0 {} 0"/><geometry><box size="{} 1 1"/></geometry></visual></link>'
            '<link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
            '<origin xyz="0 {} 0"/><axis xyz="{} 0 {}"/><limit lower="{}" upper="{}" '
            'effort="{}" velocity="{}"/><mimic joint="j" multiplier="{}"/></joint></robot>'
        ).format(*(draw(n) for _ in range(14)))
    return _single(text, f"{kind} {depth}")


def cases(workspace: Workspace) -> st.SearchStrategy[FuzzCase]:
    real = corpus(workspace)
    return st.one_of(mutated(real, "fuzz.urdf"), mutated(real, "fuzz.urdf"), structural())


def load(path: Path) -> object:
    return load_scene([str(path)], load_meshes=False)


TARGET = Target("URDF import", SceneError, cases, load)

test_urdf_seed_set = property_test(TARGET, 200, derandomize=True)
test_urdf_long_run = pytest.mark.slow(property_test(TARGET, 100_000, derandomize=False))
