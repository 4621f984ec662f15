"""Fuzzing scene files (the curly-brace language, includes): every input loads or gives a
SceneError naming file, line and column, within 1 s."""

from __future__ import annotations

import pytest
from hypothesis import strategies as st

from fuzz.harness import Target, Workspace, property_test
from fuzz.strategies import DEPTHS, Corpus, FuzzCase, mutated, nested, numbers
from tmkit.scene import SceneError
from tmkit.scene.compose import load_scene

TOKENS = (
    *(" ", "{", "}", ";", "[", "]", ",", "(", ")", "-", "+", "*", "/", "^", "**", '"', "\n"),
    *("#", "//", "/*", "*/", "frame", "geometry", "class", "isa", "parent", "def", "include"),
    *("allow_collision", "shape", "box", "sphere", "grid", "mesh", "dimension", "type"),
    *("revolute", "prismatic", "limits", "axis", "variable", "translation", "rpy", "pi"),
    *("quaternion", "deg", "cm", 'include "table.robray";', 'include "fuzz.robray";'),
)
SCENE_DIR = "config/scenes/baxter"
#: Include references that name no scene file, or name one in an odd way.
ODD_REFERENCES = (
    *("table.robray", "./inc0.robray", "../baxter/inc1.robray", "", "/", ".robray"),
    *("package://", "package://nowhere/x.robray", "package://a", "file:///none.robray"),
    *("inc0.ROBRAY", "a" * 5000 + ".robray", "../" * 300 + "x.robray", "inc\x000.robray"),
    *("inc0.robray\n", "no-suffix", "x.urdf", "x.tmks", "x.srdf", "/dev/null"),
)


def corpus(workspace: Workspace) -> Corpus:
    files = sorted((workspace.root / "config").rglob("*.robray"))
    return Corpus(
        tuple((str(p.relative_to(workspace.root)), p.read_bytes()) for p in files), TOKENS
    )


def _single(text: str, how: str) -> FuzzCase:
    name = f"{SCENE_DIR}/generated.robray"
    return FuzzCase(((name, text.encode("utf-8", "surrogatepass")),), name, how)


_NUMBER = numbers()


@st.composite
def include_graphs(draw: st.DrawFn, real: Corpus) -> FuzzCase:
    """2..4 files including each other (cycles, self-includes, diamonds), real
    siblings, odd references, and lines of real files."""
    count = draw(st.integers(2, 4))
    references = st.one_of(
        st.integers(0, count - 1).map(lambda j: f"inc{j}.robray"),
        st.sampled_from(ODD_REFERENCES),
    )
    lines = [line for _, data in real.files for line in data.split(b"\n") if line.strip()]
    files = []
    for i in range(count):
        parts: list[bytes] = []
        for k in range(draw(st.integers(1, 6))):
            kind = draw(st.sampled_from(["include", "include", "frame", "line"]))
            if kind == "include":
                reference = draw(references).replace("\\", "\\\\").replace('"', '\\"')
                parts.append(f'include "{reference}";'.encode("utf-8", "surrogatepass"))
            elif kind == "frame":
                parts.append(f"frame f{i}_{k} {{ translation [0, 0, {k}]; }}".encode())
            else:
                parts.append(draw(st.sampled_from(lines)))
        files.append((f"{SCENE_DIR}/inc{i}.robray", b"\n".join(parts) + b"\n"))
    return FuzzCase(tuple(files), files[0][0], f"include graph of {count} files")


@st.composite
def deep(draw: st.DrawFn) -> FuzzCase:
    """Deep nesting and long chains of every recursive construct."""
    depth = draw(DEPTHS)
    kind = draw(st.sampled_from(sorted(_DEEP)))
    return _single(_DEEP[kind](depth), f"{kind} depth {depth}")


_DEEP = {
    "parentheses": lambda d: "def x " + nested("(", ")", "1", d) + ";",
    "unary minus": lambda d: "def x " + "-" * d + "1;",
    "unary mixed": lambda d: "def x " + "-+" * d + "1;",
    "power chain": lambda d: "def x 1" + "^1" * d + ";",
    "power stars": lambda d: "def x 1" + "**1" * d + ";",
    "sum chain": lambda d: "def x 1" + " + 1" * d + ";",
    "product chain": lambda d: "def x 1" + "*1" * d + ";",
    "vectors": lambda d: "def x " + nested("[", "]", "1", d) + ";",
    "vector in parens": lambda d: "def x " + nested("([", "])", "1", d) + ";",
    "frames": lambda d: "".join(f"frame n{i} {{ " for i in range(d)) + "}" * d,
    "unclosed frames": lambda d: "".join(f"frame n{i} {{ " for i in range(d)),
    "class chain": lambda d: (
        "class c0 { shape box; dimension [1, 1, 1]; }\n"
        + "".join(f"class c{i} {{ isa c{i - 1}; }}\n" for i in range(1, d))
        + f"frame a {{ geometry {{ isa c{d - 1}; }} }}\n"
    ),
    "class cycle": lambda d: (
        "".join(f"class c{i} {{ isa c{(i + 1) % d}; }}\n" for i in range(d))
        + "frame a { geometry { isa c0; } }\n"
    ),
    "def chain": lambda d: (
        "def d0 1;\n"
        + "".join(f"def d{i} d{i - 1} + 1;\n" for i in range(1, d))
        + f"frame a {{ translation [d{d - 1}, 0, 0]; }}\n"
    ),
    "parent chain": lambda d: (
        "frame p0 {}\n"
        + "".join(f"frame p{i} {{ parent p{i - 1}; type revolute; }}\n" for i in range(1, d))
    ),
    "parent cycle": lambda d: "".join(
        f"frame p{i} {{ parent p{(i + 1) % d}; }}\n" for i in range(d)
    ),
    "comments": lambda d: "/*" * d + "*/" * d + "\nframe a {}\n",
}


@st.composite
def hostile_values(draw: st.DrawFn) -> FuzzCase:
    """Frames and geometry whose numbers are NaN, infinite, huge, tiny or malformed."""
    n = _NUMBER
    attributes = [
        f"translation [{draw(n)}, {draw(n)}, {draw(n)}];",
        f"rpy [{draw(n)}, {draw(n)}, {draw(n)}];",
        f"quaternion [{draw(n)}, {draw(n)}, {draw(n)}, {draw(n)}];",
        "type revolute;",
        f"axis [{draw(n)}, {draw(n)}, {draw(n)}];",
        f"limits [{draw(n)}, {draw(n)}];",
        f"offset {draw(n)};",
    ]
    shapes = [
        f"shape box; dimension [{draw(n)}, {draw(n)}, {draw(n)}];",
        f"shape sphere; radius {draw(n)};",
        f"shape cylinder; height {draw(n)}; radius {draw(n)};",
        f"shape cone; height {draw(n)}; start_radius {draw(n)}; end_radius {draw(n)};",
        f"shape grid; dimension [{draw(n)}, {draw(n)}]; delta [{draw(n)}, {draw(n)}]; "
        f"thickness {draw(n)};",
        f'mesh "missing.stl"; scale {draw(n)};',
        f"color [{draw(n)}, {draw(n)}, {draw(n)}]; alpha {draw(n)}; shape box; "
        "dimension [1, 1, 1];",
    ]
    chosen = draw(st.lists(st.sampled_from(attributes), max_size=7, unique=True))
    shape = draw(st.sampled_from(shapes))
    text = f"def v {draw(n)};\nframe a {{ {' '.join(chosen)} geometry {{ {shape} }} }}\n"
    return _single(text, "hostile numbers")


def cases(workspace: Workspace) -> st.SearchStrategy[FuzzCase]:
    real = corpus(workspace)
    return st.one_of(
        mutated(real, "fuzz.robray"),
        mutated(real, "fuzz.robray"),
        mutated(real, "fuzz.robray"),
        include_graphs(real),
        deep(),
        hostile_values(),
        st.text(max_size=300).map(lambda t: _single(t, "arbitrary text")),
    )


def load(path: object) -> object:
    return load_scene([str(path)], load_meshes=False)


TARGET = Target("scene files", SceneError, cases, load)

test_scene_seed_set = property_test(TARGET, 300, derandomize=True)
test_scene_long_run = pytest.mark.slow(property_test(TARGET, 100_000, derandomize=False))
