"""Starting a node as a child process that cannot outlive the launcher, and signalling it.

Each child runs in its own process group (so a Ctrl-C on the terminal reaches only the
launcher, which then stops the children in order, and a signal to the group also
reaches any helper processes the node started). Each child also asks the kernel to
SIGKILL it when the launcher dies (``PR_SET_PDEATHSIG``), so even a launcher killed
with SIGKILL leaves no orphan node behind.
"""

from __future__ import annotations

import ctypes
import errno
import os
import signal
import subprocess
from collections.abc import Callable
from pathlib import Path

from tmkit.launch.resolve import ResolvedNode

_PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>
#: The signal a child gets when the launcher dies without stopping it.
PARENT_DEATH_SIGNAL = signal.SIGKILL


def _die_with_parent(parent_pid: int) -> Callable[[], None]:
    """The function run in the child between fork and exec (made before the fork, so
    the child only calls into libc)."""
    prctl = ctypes.CDLL(None, use_errno=True).prctl
    prctl.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong]
    prctl.restype = ctypes.c_int

    def in_child() -> None:
        prctl(_PR_SET_PDEATHSIG, int(PARENT_DEATH_SIGNAL), 0, 0)
        if os.getppid() != parent_pid:  # the launcher died before prctl took effect
            os.kill(os.getpid(), PARENT_DEATH_SIGNAL)

    return in_child


#: The environment variable that names the launch a node process belongs to.
LAUNCH_ID_VARIABLE = "TMKIT_LAUNCH_ID"


def spawn(
    node: ResolvedNode, cwd: Path | None = None, launch_id: str = ""
) -> subprocess.Popen[bytes]:
    """Start ``node``: stdout and stderr are non-blocking pipes, stdin is /dev/null.
    ``launch_id`` (when given) is in its environment as ``TMKIT_LAUNCH_ID``: the same for
    every process of one launch, restarts included (the scene node keys its persisted
    state on it)."""
    env = dict(node.env)
    if launch_id:
        env[LAUNCH_ID_VARIABLE] = launch_id
    popen = subprocess.Popen(
        list(node.argv),
        env=env,
        cwd=cwd,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        process_group=0,
        preexec_fn=_die_with_parent(os.getpid()),  # noqa: PLW1509 (libc only, see above)
    )
    for pipe in (popen.stdout, popen.stderr):
        if pipe is not None:
            os.set_blocking(pipe.fileno(), False)
    return popen


def spawn_error_text(node: ResolvedNode, error: OSError) -> str:
    """Why ``node`` could not be started, saying so when the kernel's "no such file"
    means the interpreter named on the script's ``#!`` line."""
    if error.errno == errno.ENOENT and node.executable.is_file():
        try:
            with node.executable.open("rb") as script:
                first = script.readline(256).decode("utf-8", errors="replace").strip()
        except OSError:
            first = ""
        if first.startswith("#!"):
            return f"its interpreter does not exist ({first}) in {node.executable}"
    return error.strerror or str(error)


def signal_group(popen: subprocess.Popen[bytes], sig: int) -> bool:
    """Send ``sig`` to the child's process group; False if the group is gone.

    The group id is the child's pid, which stays reserved while any member of the
    group lives, so this never reaches an unrelated process.
    """
    try:
        os.killpg(popen.pid, sig)
    except ProcessLookupError:
        return False
    except PermissionError:  # a member changed its credentials: signal the child only
        try:
            popen.send_signal(sig)
        except ProcessLookupError:
            return False
    return True
