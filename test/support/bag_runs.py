"""Running the recorder, the player and the publishing source as real processes, and
reading what they recorded, for the recording and replay tests and the benchmark."""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

from support.ros import NodeProcess, start_node, start_process, wait_until
from tmkit.bag import BagMessage, iter_messages, open_recording

SOURCE = Path(__file__).resolve().parent / "bag_source.py"
CONFIG = Path(__file__).resolve().parents[2] / "config"
#: Topics every node publishes on its own (logs, parameter changes).
NODE_TOPICS = ("/rosout", "/parameter_events")


def _params(values: Mapping[str, object]) -> list[str]:
    args: list[str] = []
    for key, value in values.items():
        if isinstance(value, bool):
            text = "true" if value else "false"
        elif isinstance(value, list | tuple):
            text = "[" + ", ".join(str(v) for v in value) + "]"
        else:
            text = str(value)
        args += ["-p", f"{key}:={text}"]
    return args


def start_recorder(
    env: Mapping[str, str],
    log_dir: Path,
    output: Path,
    name: str = "recorder",
    params_file: Path | None = None,
    **params: object,
) -> NodeProcess:
    files = ["--params-file", str(params_file)] if params_file else []
    ros_args = ["-r", f"__node:={name}", *files, *_params({"output": output, **params})]
    return start_node("tmkit_bag", "recorder", env, log_dir, ros_args=ros_args, name=name)


def start_player(
    env: Mapping[str, str],
    log_dir: Path,
    recording: Path,
    name: str = "player",
    params_file: Path | None = None,
    **params: object,
) -> NodeProcess:
    files = ["--params-file", str(params_file)] if params_file else []
    ros_args = ["-r", f"__node:={name}", *files, *_params({"input": recording, **params})]
    return start_node("tmkit_bag", "player", env, log_dir, ros_args=ros_args, name=name)


def start_source(
    env: Mapping[str, str],
    log_dir: Path,
    counts: Path,
    duration: float,
    extra: Sequence[str] = (),
    name: str = "bag_source",
) -> NodeProcess:
    argv = [sys.executable, SOURCE, "--duration", str(duration), "--counts", counts, *extra]
    return start_process(name, argv, env, log_dir)


def log_of(process: NodeProcess) -> str:
    """Everything the process has written so far (also after it was stopped)."""
    return process.log_path.read_text(errors="replace")


def wait_for_log(process: NodeProcess, pattern: str, timeout: float) -> re.Match[str]:
    """The first match of ``pattern`` in the process's output; fails early if it ends."""

    def found() -> re.Match[str] | None:
        match = re.search(pattern, log_of(process))
        if match is None and not process.alive():
            raise AssertionError(f"{process.name} exited before {pattern!r}:\n{log_of(process)}")
        return match

    match: re.Match[str] = wait_until(found, timeout, f"{pattern!r} from {process.name}")
    return match


def wait_for_counts(path: Path, source: NodeProcess, timeout: float) -> dict[str, int]:
    """What the source published, once it has written its counts."""

    def ready() -> bool:
        if not path.exists() and not source.alive():
            raise AssertionError(f"the source exited without counts:\n{log_of(source)}")
        return path.exists()

    wait_until(ready, timeout, f"the source's counts in {path}")
    counts: dict[str, int] = json.loads(path.read_text())
    return counts


def wait_for_exit(process: NodeProcess, timeout: float) -> int:
    wait_until(lambda: not process.alive(), timeout, f"{process.name} to exit")
    return int(process.popen.returncode)


def messages_by_topic(path: Path) -> dict[str, list[BagMessage]]:
    """Every readable message of a recording, per topic, in log-time order."""
    topics: dict[str, list[BagMessage]] = {}
    for message in iter_messages(open_recording(path)):
        topics.setdefault(message.channel.topic, []).append(message)
    return topics
