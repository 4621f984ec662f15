"""Waiting for an action goal's result without hanging when its server dies.

An rclpy action client waits for a result forever if the server's process is killed:
DDS notices the dead participant only when its lease ends (20 s with Fast DDS's
defaults), and a server started again in its place knows nothing of the goal, so no
result ever comes. The servers of this graph send feedback while a goal is active
(the planner at ``feedback_rate``, queued goals included; the controller at 20 Hz), so
silence is the first sign. :class:`WatchedGoal` sends a goal and waits for its result;
when no feedback (nor the acceptance) has come for ``silence`` seconds it asks:

- the server is gone from the graph (``server_is_ready()`` false): lost;
- else a cancel request for the goal: no answer within ``answer_timeout`` s (a dead or
  wedged server), or an answer that it does not know the goal (a restarted server):
  lost; a server that accepts the cancel is alive, and its (canceled) result is
  waited for ``answer_timeout`` s more.

A lost goal ends with :class:`GoalOutcome` ``lost`` saying why, in about
``silence + answer_timeout`` s (4 s by default: on a loaded machine a planner
busy in a long solver call that holds Python's GIL can be silent for over a second)
instead of never. The cancel makes sure a server that was only stuck does not carry on
with a goal nobody waits for.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

#: action_msgs/GoalStatus values.
STATUS_UNKNOWN = 0
#: action_msgs/CancelGoal.Response return codes.
CANCEL_UNKNOWN_GOAL = 2
CANCEL_TERMINATED = 3
SPIN_PERIOD = 0.02  # s


@dataclass(frozen=True)
class GoalOutcome:
    """How a watched goal ended: its ``result`` message and ``status`` (GoalStatus), or
    ``lost`` (why the server is taken for dead; ``result`` is then None); ``waited``
    s from sending the goal, ``detected`` s from the last sign of life to the verdict."""

    result: Any | None
    status: int
    lost: str | None = None
    waited: float = 0.0
    detected: float = 0.0

    @property
    def ok(self) -> bool:
        return self.lost is None


class WatchedGoal:
    """One goal sent on ``client`` (an rclpy ActionClient spun by ``executor``)."""

    def __init__(
        self,
        executor: Any,
        client: Any,
        goal: Any,
        *,
        name: str = "the action server",
        silence: float = 2.0,
        answer_timeout: float = 2.0,
        on_feedback: Callable[[Any], None] | None = None,
    ) -> None:
        self._executor = executor
        self._client = client
        self._name = name
        self._silence = silence
        self._answer_timeout = answer_timeout
        self._on_feedback = on_feedback
        self.sent = time.monotonic()
        self.last_sign = self.sent
        self.feedback_count = 0
        self.handle: Any = None
        self._result: Any = None
        self._cancel_sent = False
        self._future = client.send_goal_async(goal, feedback_callback=self._feedback)

    def _feedback(self, message: Any) -> None:
        self.last_sign = time.monotonic()
        self.feedback_count += 1
        if self._on_feedback is not None:
            self._on_feedback(message)

    def _spin(self) -> None:
        self._executor.spin_once(timeout_sec=SPIN_PERIOD)

    def wait_accepted(self, timeout: float) -> bool | None:
        """Whether the goal was accepted; None when no answer came within ``timeout`` s."""
        deadline = time.monotonic() + timeout
        while not self._future.done():
            if time.monotonic() > deadline:
                return None
            self._spin()
        self.handle = self._future.result()
        self.last_sign = time.monotonic()
        if self.handle.accepted:
            self._result = self.handle.get_result_async()
        return bool(self.handle.accepted)

    def wait(self, timeout: float) -> GoalOutcome:
        """The result, or the goal lost (see the module docstring); ``timeout`` s at most
        in all (then lost too: "no result within ...")."""
        deadline = self.sent + timeout
        if self.handle is None:
            accepted = self.wait_accepted(max(0.0, deadline - time.monotonic()))
            if accepted is None:
                return self._lost(f"{self._name} did not answer the goal within {timeout:g} s")
            if not accepted:
                return GoalOutcome(None, STATUS_UNKNOWN, f"{self._name} rejected the goal")
        while True:
            if self._result.done():
                return self._done()
            now = time.monotonic()
            if now > deadline:
                return self._lost(f"no result from {self._name} within {timeout:g} s")
            if now - self.last_sign > self._silence:
                verdict = self._ask()
                if verdict is not None:
                    return verdict
            self._spin()

    def _done(self) -> GoalOutcome:
        answer = self._result.result()
        return GoalOutcome(answer.result, int(answer.status), waited=time.monotonic() - self.sent)

    def _lost(self, why: str) -> GoalOutcome:
        now = time.monotonic()
        return GoalOutcome(
            None, STATUS_UNKNOWN, why, waited=now - self.sent, detected=now - self.last_sign
        )

    def _ask(self) -> GoalOutcome | None:
        """After a silence: a verdict, or None when the server proved to be alive."""
        quiet = time.monotonic() - self.last_sign
        if not self._client.server_is_ready():
            return self._lost(f"{self._name} has vanished (no feedback for {quiet:.2f} s)")
        if self._cancel_sent:
            return self._lost(
                f"{self._name} accepted the cancel of a silent goal but sent no result "
                f"within {quiet:.2f} s"
            )
        self._cancel_sent = True
        cancel = self.handle.cancel_goal_async()
        asked = time.monotonic()
        while not cancel.done() and not self._result.done():
            if time.monotonic() - asked > self._answer_timeout:
                return self._lost(
                    f"{self._name} does not answer: no feedback for {quiet:.2f} s and no "
                    f"answer to a cancel within {self._answer_timeout:g} s (it has died or hangs)"
                )
            self._spin()
        if self._result.done():
            return self._done()
        response = cancel.result()
        if response.return_code == CANCEL_UNKNOWN_GOAL or (
            response.return_code != CANCEL_TERMINATED and not response.goals_canceling
        ):
            return self._lost(
                f"{self._name} no longer knows the goal (it was restarted after "
                f"{quiet:.2f} s without feedback)"
            )
        self.last_sign = time.monotonic()  # alive: its canceled result should follow
        self._silence = self._answer_timeout
        return None
