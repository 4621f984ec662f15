"""Isolation and processes for tests that start real ROS 2 nodes.

Every test that talks DDS takes its own ``ROS_DOMAIN_ID``, held by an exclusive lock
file for the test's duration, so tests never hear each other, another test session on
the same machine, or anything else on it. Discovery is kept on this host.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import signal
import subprocess
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

REPO_ROOT = Path(__file__).resolve().parents[2]
INSTALL = REPO_ROOT / "install"
LOCK_DIR = Path(tempfile.gettempdir()) / "tmkit-test-domains"
# Fast DDS supports domain ids 0..232; 0 is the default that other software uses.
DOMAIN_RANGE = range(101, 233)


@contextlib.contextmanager
def exclusive_domain() -> Iterator[int]:
    """Hold a ROS domain id no other test (in any process) holds until the block ends."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    start = os.getpid() % len(DOMAIN_RANGE)
    ids = list(DOMAIN_RANGE[start:]) + list(DOMAIN_RANGE[:start])
    for domain in ids:
        handle = (LOCK_DIR / f"{domain}.lock").open("w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            continue
        try:
            yield domain
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)
            handle.close()
        return
    raise RuntimeError(f"every ROS domain id in {DOMAIN_RANGE} is taken")


def ros_env(domain: int, extra: Mapping[str, str] | None = None) -> dict[str, str]:
    """The environment of a node process on ``domain``, local discovery only."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_STATIC_PEERS", None)
    env["PYTHONUNBUFFERED"] = "1"
    env["RCUTILS_LOGGING_BUFFERED_STREAM"] = "0"
    if extra:
        env.update(extra)
    return env


def executable(package: str, name: str) -> Path:
    """Where ``ros2 run PACKAGE NAME`` would find the executable in this workspace."""
    path = INSTALL / package / "lib" / package / name
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist: run 'make setup'")
    return path


@dataclass
class NodeProcess:
    """A node started as a real process, its output going to a log file."""

    name: str
    popen: subprocess.Popen[bytes]
    log_path: Path
    _log: IO[bytes] = field(repr=False)

    def log(self) -> str:
        self._log.flush()
        return self.log_path.read_text(errors="replace")

    def alive(self) -> bool:
        return self.popen.poll() is None

    def stop(self, sig: int = signal.SIGINT, timeout: float = 10.0) -> int:
        """Stop with ``sig``, escalating to SIGTERM then SIGKILL; the exit status."""
        if self.popen.poll() is None:
            for s in (sig, signal.SIGTERM, signal.SIGKILL):
                with contextlib.suppress(ProcessLookupError):
                    self.popen.send_signal(s)
                try:
                    self.popen.wait(timeout=timeout)
                    break
                except subprocess.TimeoutExpired:
                    continue
        self._log.close()
        return self.popen.returncode


def start_process(
    name: str,
    argv: Sequence[str | os.PathLike[str]],
    env: Mapping[str, str],
    log_dir: Path,
    cwd: Path | None = None,
) -> NodeProcess:
    log_path = log_dir / f"{name}.log"
    log = log_path.open("wb")
    popen = subprocess.Popen(
        [str(a) for a in argv],
        env=dict(env),
        stdout=log,
        stderr=subprocess.STDOUT,
        cwd=cwd or REPO_ROOT,
    )
    return NodeProcess(name=name, popen=popen, log_path=log_path, _log=log)


def start_node(
    package: str,
    exe: str,
    env: Mapping[str, str],
    log_dir: Path,
    ros_args: Sequence[str] = (),
    args: Sequence[str] = (),
    name: str | None = None,
) -> NodeProcess:
    argv: list[str | os.PathLike[str]] = [executable(package, exe), *args]
    if ros_args:
        argv += ["--ros-args", *ros_args]
    return start_process(name or exe, argv, env, log_dir)


def wait_until(
    predicate: Callable[[], Any], timeout: float, what: str, period: float = 0.05
) -> Any:
    """Poll ``predicate`` until it returns a true value; fail naming ``what``."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise TimeoutError(f"timed out after {timeout:.1f} s waiting for {what}")
        time.sleep(period)
