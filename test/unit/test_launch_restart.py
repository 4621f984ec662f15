"""Restart policies: which exits restart, how many times, and after what delay."""

from __future__ import annotations

import itertools
import signal

from hypothesis import given
from hypothesis import strategies as st

from tmkit.launch.graph import RestartMode, RestartPolicy
from tmkit.launch.restart import ExitStatus, backoff_delay, decide_restart


def test_exit_status_from_popen_returncodes() -> None:
    assert ExitStatus.from_returncode(0) == ExitStatus(code=0)
    assert not ExitStatus(code=0).failed and ExitStatus(code=3).failed
    killed = ExitStatus.from_returncode(-signal.SIGKILL)
    assert killed.signal == signal.SIGKILL and killed.failed
    assert killed.describe() == "killed by SIGKILL"
    assert ExitStatus(code=3).describe() == "exit code 3"
    assert ExitStatus(signal=200).describe() == "killed by signal 200"


def test_modes() -> None:
    never = RestartPolicy(RestartMode.NEVER)
    on_failure = RestartPolicy(RestartMode.ON_FAILURE)
    always = RestartPolicy(RestartMode.ALWAYS)
    assert not decide_restart(never, True, 0).restart
    assert decide_restart(on_failure, True, 0).restart
    assert not decide_restart(on_failure, False, 0).restart
    assert decide_restart(always, False, 0).restart
    assert "finished cleanly" in decide_restart(on_failure, False, 0).reason


@given(
    st.sampled_from([RestartMode.ON_FAILURE, RestartMode.ALWAYS]),
    st.integers(0, 20),
    st.floats(0, 10),
    st.floats(0, 100),
)
def test_restarts_stop_after_max_and_backoff_doubles_up_to_its_cap(
    mode: RestartMode, max_restarts: int, backoff: float, extra: float
) -> None:
    policy = RestartPolicy(mode, max_restarts, backoff, backoff + extra)
    decisions = [decide_restart(policy, True, done) for done in range(max_restarts + 3)]
    assert [d.restart for d in decisions] == [True] * max_restarts + [False] * 3
    delays = [d.delay for d in decisions if d.delay is not None]
    assert all(0 <= a <= b <= policy.backoff_max for a, b in itertools.pairwise(delays))
    if delays:
        assert delays[0] == min(backoff, policy.backoff_max)
    for done in range(6):
        expected = min(backoff * 2**done, policy.backoff_max)
        assert abs(backoff_delay(policy, done) - expected) <= 1e-9 * max(1.0, expected)
    assert backoff_delay(policy, 10_000) == (policy.backoff_max if backoff > 0 else 0.0)
