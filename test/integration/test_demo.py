"""`tmkit demo` runs as a user runs it: a real graph comes up, the stages talk to it over
DDS, the graph stops, and the recording is complete."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from tmkit.bag.reader import open_recording

REPO = Path(__file__).resolve().parents[2]


def test_scene_demo_runs_end_to_end(tmp_path: Path, node_env: dict[str, str]) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "tmkit.cli.main", "demo", "scene", "--out", str(tmp_path)],
        cwd=REPO,
        check=False,
        env=node_env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "stage scene" in result.stdout
    assert "6 movable objects" in result.stdout
    assert (tmp_path / "scene.txt").read_text().startswith("scene revision 1")
    recordings = list(tmp_path.glob("recording*.mcap"))
    assert len(recordings) == 1
    recording = open_recording(recordings[0])
    assert recording.truncation is None  # closed cleanly, with its summary
    topics = {c.topic for c in recording.channels.values()}
    assert {"/robot_description", "/scene/graph", "/tf_static", "/tf"} <= topics
    assert (tmp_path / "logs" / "scene.log").exists()


def test_an_unknown_demo_is_one_clear_error(tmp_path: Path, node_env: dict[str, str]) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "tmkit.cli.main", "demo", "nope", "--out", str(tmp_path)],
        cwd=REPO,
        check=False,
        env=node_env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 1
    assert "there is no demo named 'nope'" in result.stderr
    assert "Traceback" not in result.stderr
