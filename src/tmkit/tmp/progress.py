"""Progress of a running plan: what the loop is doing, for terminals and action feedback.

The loop calls a :data:`ProgressSink` with a :class:`Progress` value whenever its phase
changes, a task plan arrives, or an operator's refinement starts or ends. The sink runs
in the planning thread and must be quick (the node stores the latest value and its
timer publishes it; the CLI prints a line).
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass


class Phase(enum.IntEnum):
    """The phases (values as in ``tmkit_interfaces/action/Plan`` feedback)."""

    SETUP = 0
    TASK = 1
    MOTION = 2
    VERIFY = 3

    @property
    def label(self) -> str:
        return self.name.lower()


@dataclass(frozen=True)
class Progress:
    """``phase``; the task ``horizon``; ``task_plans`` so far; operator refinements
    ``refined`` (attempted) and ``failed``; ``cache_hits``; ``action``: the operator being
    refined (empty outside the motion phase); ``elapsed``: since the run began, s;
    ``note``: a short human-readable remark (e.g. why an operator failed)."""

    phase: Phase
    horizon: int = 0
    task_plans: int = 0
    refined: int = 0
    failed: int = 0
    cache_hits: int = 0
    action: str = ""
    elapsed: float = 0.0
    note: str = ""

    def line(self) -> str:
        """One line for a terminal."""
        text = (
            f"[{self.elapsed:7.2f} s] {self.phase.label:<6} horizon {self.horizon:2d}, "
            f"{self.task_plans} plan(s), {self.refined} refined, {self.failed} failed"
        )
        if self.action:
            text += f": {self.action}"
        if self.note:
            text += f" ({self.note})"
        return text


ProgressSink = Callable[[Progress], None]


def ignore(progress: Progress) -> None:
    """A sink that drops every report."""
