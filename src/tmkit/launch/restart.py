"""How a child process ended, and whether (and when) its restart policy starts it again."""

from __future__ import annotations

import math
import signal
from dataclasses import dataclass

from tmkit.launch.graph import RestartMode, RestartPolicy


@dataclass(frozen=True)
class ExitStatus:
    """How a process ended: its exit ``code``, or the ``signal`` that killed it."""

    code: int | None = None
    signal: int | None = None

    @classmethod
    def from_returncode(cls, returncode: int) -> ExitStatus:
        """From :attr:`subprocess.Popen.returncode` (negative: killed by that signal)."""
        return cls(signal=-returncode) if returncode < 0 else cls(code=returncode)

    @property
    def failed(self) -> bool:
        """A non-zero exit code, or death by a signal."""
        return self.signal is not None or self.code != 0

    def describe(self) -> str:
        """``"exit code 3"``, or ``"killed by SIGKILL"``."""
        if self.signal is not None:
            try:
                name = signal.Signals(self.signal).name
            except ValueError:
                name = f"signal {self.signal}"
            return f"killed by {name}"
        return f"exit code {self.code}"


@dataclass(frozen=True)
class RestartDecision:
    """``delay`` (s) before the next start, or ``None`` with the ``reason`` it will not."""

    delay: float | None
    reason: str = ""

    @property
    def restart(self) -> bool:
        return self.delay is not None


def backoff_delay(policy: RestartPolicy, restarts_done: int) -> float:
    """The wait before restart number ``restarts_done + 1``: ``backoff`` doubled per
    earlier restart, at most ``backoff_max`` (s)."""
    try:
        delay = math.ldexp(policy.backoff, restarts_done)  # backoff * 2**restarts_done
    except OverflowError:
        delay = math.inf
    return min(delay, policy.backoff_max)


def decide_restart(policy: RestartPolicy, failed: bool, restarts_done: int) -> RestartDecision:
    """Whether a node that ended (not by the launcher's request) is started again, having
    been restarted ``restarts_done`` times already. ``failed``: it died (a non-zero exit
    code, a signal) or ended before it was up, rather than finishing cleanly."""
    if policy.mode is RestartMode.NEVER:
        return RestartDecision(None, "its restart policy is 'never'")
    if policy.mode is RestartMode.ON_FAILURE and not failed:
        return RestartDecision(None, "it finished cleanly and its restart policy is 'on-failure'")
    if restarts_done >= policy.max_restarts:
        if policy.max_restarts == 0:
            return RestartDecision(None, "its restart policy allows no restarts")
        if policy.max_restarts == 1:
            return RestartDecision(None, "its 1 restart is spent")
        return RestartDecision(None, f"its {policy.max_restarts} restarts are spent")
    return RestartDecision(backoff_delay(policy, restarts_done))
