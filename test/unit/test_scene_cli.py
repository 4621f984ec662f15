"""``tmkit scene check|compile|info`` as a user runs them: real processes, summaries,
and clear errors (never a traceback) for bad input."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tmkit.scene import compiled_format as fmt
from tmkit.scene.compiled import load_compiled
from tmkit.scene.compose import load_scene
from tmkit.scene.summary import format_summary, summarize

SCENES = Path(__file__).resolve().parents[2] / "config" / "scenes" / "baxter"


def tmkit(*args: str | Path, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "tmkit.cli.main", *map(str, args)],
        check=False,
        capture_output=True,
        text=True,
        timeout=120,
        cwd=cwd,
    )


def test_check_prints_a_summary() -> None:
    result = tmkit("scene", "check", "--no-meshes", SCENES / "baxter-blocks.robray")
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert "frames:      127 under root 'world' (108 fixed, 15 revolute, 4 prismatic)" in out
    assert "variables:   17: head_pan, right_s0" in out
    assert "allowed:     397 allowed collision pairs" in out
    assert "moveable (6)" in out and "surface (1)" in out


def test_compile_then_info(tmp_path: Path) -> None:
    out = tmp_path / "scene.tmks"
    result = tmkit("scene", "compile", SCENES / "baxter-blocks.robray", "-o", out)
    assert result.returncode == 0, result.stderr
    assert f"wrote {out}:" in result.stdout and "127 frames" in result.stdout
    info = tmkit("scene", "info", out)
    assert info.returncode == 0, info.stderr
    assert f"format version {fmt.VERSION}" in info.stdout and "verified" in info.stdout
    assert "meshes:      17 loaded" in info.stdout
    assert (
        load_compiled(out).names()
        == load_scene([SCENES / "baxter-blocks.robray"], load_meshes=False).names()
    )


def test_compile_an_environment_against_a_compiled_robot(tmp_path: Path) -> None:
    robot, env = tmp_path / "robot.tmks", tmp_path / "env.tmks"
    assert tmkit("scene", "compile", SCENES / "baxter.robray", "-o", robot).returncode == 0
    result = tmkit(
        "scene", "compile", SCENES / "table.robray", SCENES / "blocks.robray",
        "--base", SCENES / "baxter.robray", "-o", env,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "12 frames" in result.stdout  # table_base, front_table, 4 legs, 6 blocks
    info = tmkit("scene", "info", env)
    assert info.returncode == 0 and "frames:      12 " in info.stdout
    composed = load_compiled([robot, env])
    assert composed.parent("block_a") == "front_table" and "right_gripper" in composed


@pytest.mark.parametrize(
    ("files", "message"),
    [
        (["missing.robray"], "scene source not found: 'missing.robray'"),
        (["bad.robray"], "bad.robray:2:18: unknown parent frame 'tabel'"),
        (["bad.urdf"], "bad.urdf:1:"),
    ],
)
def test_bad_input_is_one_clear_message(tmp_path: Path, files: list[str], message: str) -> None:
    (tmp_path / "bad.robray").write_text("frame table { }\nframe a { parent tabel; }\n")
    (tmp_path / "bad.urdf").write_text("<robot name='r'><link></robot>")
    for action in (["check"], ["compile", "-o", str(tmp_path / "out.tmks")]):
        result = tmkit("scene", *action, *files, cwd=tmp_path)
        assert result.returncode == 1
        assert "Traceback" not in result.stderr
        assert result.stderr.startswith("tmkit scene: error: ")
        assert message in result.stderr
        assert "expected" in result.stderr
    assert not (tmp_path / "out.tmks").exists()


def test_info_of_a_damaged_or_foreign_file(tmp_path: Path) -> None:
    junk = tmp_path / "junk.tmks"
    junk.write_bytes(b"x" * 500)
    result = tmkit("scene", "info", junk)
    assert result.returncode == 1 and "Traceback" not in result.stderr
    assert "is not a compiled TMKit scene" in result.stderr
    result = tmkit("scene", "compile", SCENES / "table.robray", "-o", tmp_path / "no" / "x.tmks")
    assert result.returncode == 1 and "cannot write" in result.stderr


def test_summary_text_of_a_small_scene(tmp_path: Path) -> None:
    path = tmp_path / "s.robray"
    path.write_text(
        "frame a { type revolute; limits [0, 1];\n"
        "  geometry { shape box; dimension [1, 1, 1]; isa surface; } }\n"
        "frame b { parent a; type prismatic; variable a; geometry { shape sphere; radius 1;"
        " visual 0; } }\n"
    )
    text = format_summary(summarize(load_scene([path])))
    assert "frames:      2 under root 'world' (0 fixed, 1 revolute, 1 prismatic)" in text
    assert "joints:      2 (1 sharing a variable, 1 with position limits)" in text
    assert "variables:   1: a" in text
    assert "geometry:    1 box, 1 sphere (1 visual, 2 collision)" in text
    assert "types:       surface (1)" in text and "robot:       none" in text
