"""The planning thread: runs planning jobs one after the other, off the executor.

One long-lived thread owns one :class:`~tmkit.motion.MotionPlanner` (not thread-safe),
so its model cache (Pinocchio models, coal geometry with mesh trees) carries over from
goal to goal. A :class:`Job` holds a run's inputs, its cancel token, the latest
progress (read by the action server's feedback) and, once done, its result or the
exception it raised. No ROS here: the node submits jobs and waits for them.
"""

from __future__ import annotations

import queue
import threading
import time
from dataclasses import dataclass, field

from tmkit.motion import CancelToken, MotionPlanner
from tmkit.tmp import Progress, TmpOptions, TmpProblem, TmpResult
from tmkit.tmp import plan as plan_run


@dataclass
class Job:
    """One planning run (mutable: the worker fills in ``progress`` and the outcome)."""

    problem: TmpProblem
    options: TmpOptions
    cancel: CancelToken = field(default_factory=CancelToken)
    progress: Progress | None = None
    started: bool = False
    result: TmpResult | None = None
    error: BaseException | None = None
    done: threading.Event = field(default_factory=threading.Event)
    cancelled_at: float | None = None  # monotonic s of the (first) cancel request
    finished_at: float | None = None  # monotonic s when the run ended

    #: The progress at each change of phase, in order (so feedback can show every phase,
    #: however short; appended by the worker, read by the node).
    phase_changes: list[Progress] = field(default_factory=list)

    def report(self, progress: Progress) -> None:
        if self.progress is None or progress.phase != self.progress.phase:
            self.phase_changes.append(progress)
        self.progress = progress

    def request_cancel(self) -> None:
        if self.cancelled_at is None:
            self.cancelled_at = time.monotonic()
        self.cancel.cancel()

    def stop_latency(self) -> float | None:
        """How long the run took to stop after the cancel request, s."""
        if self.cancelled_at is None or self.finished_at is None:
            return None
        return max(0.0, self.finished_at - self.cancelled_at)


class PlanningWorker:
    """Runs :class:`Job` s in submission order on one thread (see the module docstring)."""

    def __init__(self) -> None:
        self._jobs: queue.Queue[Job | None] = queue.Queue()
        self._thread = threading.Thread(target=self._run, name="tmkit-planner", daemon=True)
        self._thread.start()

    def submit(self, job: Job) -> None:
        self._jobs.put(job)

    def stop(self) -> None:
        """Finish the running job's thread after it ends (cancel it first to be quick)."""
        self._jobs.put(None)

    def _run(self) -> None:
        planner = MotionPlanner()
        while True:
            job = self._jobs.get()
            if job is None:
                return
            job.started = True
            if job.cancel.cancelled:  # cancelled while queued: no result, no error
                job.finished_at = time.monotonic()
                job.done.set()
                continue
            try:
                job.result = plan_run(
                    job.problem,
                    job.options,
                    cancel=job.cancel,
                    progress=job.report,
                    motion_planner=planner,
                )
            except BaseException as error:  # handed to the node, which answers the goal
                job.error = error
                planner = MotionPlanner()  # do not reuse a cache an error ran through
            finally:
                job.finished_at = time.monotonic()
                job.done.set()
