"""The process supervisor: starts a resolved graph's nodes in order, waits until each is
up, passes their output on line by line, restarts them by policy, and stops them all.

One thread does everything (a ``selectors`` loop over the children's pipes), so child
processes are always started from the same thread and no lock is needed. Readiness is
asked of a :class:`ReadinessProbe` (the ROS one lives in the CLI, the only place that
may use rclpy); output and reports go to a :class:`Reporter`.

A node's life: WAITING (for the nodes it starts after) -> STARTING (running, not yet
up) -> UP; when it exits without being asked to, its restart policy sends it to
BACKOFF (then STARTING again) or it ends as FINISHED (clean exit) or FAILED. A
required node that ends stops the graph. Stopping sends SIGINT to each process group,
then SIGTERM, then SIGKILL, each after a bounded wait.
"""

from __future__ import annotations

import contextlib
import enum
import os
import selectors
import shlex
import signal
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from tmkit.launch.events import EventKind, LaunchEvent, LaunchOutcome, ReadinessProbe, Reporter
from tmkit.launch.output import LogFiles, Stream
from tmkit.launch.pipes import ChildPipes
from tmkit.launch.process import signal_group, spawn, spawn_error_text
from tmkit.launch.resolve import ResolvedGraph, ResolvedNode
from tmkit.launch.restart import ExitStatus, decide_restart

#: How often readiness is asked and children are polled for exit (s).
POLL_INTERVAL = 0.05
#: How long to wait for a process to vanish after SIGKILL before reporting it stuck (s).
SIGKILL_WAIT = 5.0
_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGKILL)


class State(enum.Enum):
    WAITING = "waiting"
    STARTING = "starting"
    UP = "up"
    BACKOFF = "backoff"
    STOPPING = "stopping"
    FINISHED = "finished"
    FAILED = "failed"
    SKIPPED = "skipped"
    STOPPED = "stopped"


_ENDED = frozenset({State.FINISHED, State.FAILED, State.SKIPPED, State.STOPPED})


@dataclass
class _Run:
    """The launcher's bookkeeping for one node (mutable; private to the supervisor)."""

    node: ResolvedNode
    state: State = State.WAITING
    popen: subprocess.Popen[bytes] | None = None
    restarts: int = 0
    started_at: float = 0.0
    next_probe: float = 0.0
    missing: tuple[str, ...] = ()
    restart_at: float = 0.0
    stop_stage: int = -1
    stage_deadline: float = 0.0
    not_ready: bool = False
    pipes: ChildPipes | None = None

    @property
    def name(self) -> str:
        return self.node.name


class Supervisor:
    """Runs one launch of ``graph``: :meth:`run` returns when the graph has stopped."""

    def __init__(
        self,
        graph: ResolvedGraph,
        probe: ReadinessProbe,
        reporter: Reporter,
        log_files: LogFiles | None = None,
        cwd: Path | None = None,
    ) -> None:
        self._graph = graph
        self._probe = probe
        self._reporter = reporter
        self._logs = log_files
        self._cwd = cwd
        self._runs = [_Run(node) for node in graph.nodes]
        self._by_name = {run.name: run for run in self._runs}
        self._stop_requests: list[str] = []
        self._handled_requests = 0
        self._stopping = False
        self._outcome: LaunchOutcome | None = None
        self._wake_read, self._wake_write = os.pipe()
        os.set_blocking(self._wake_read, False)
        os.set_blocking(self._wake_write, False)
        self._selector = selectors.DefaultSelector()
        #: Names this launch to its nodes (TMKIT_LAUNCH_ID): unique per launch, kept
        #: across restarts.
        self.launch_id = f"{os.getpid()}-{time.time_ns()}"

    # -- control, safe to call from a signal handler -------------------------------
    def request_stop(self, reason: str) -> None:
        """Stop the graph (a second request hurries to SIGTERM, a third to SIGKILL)."""
        self._stop_requests.append(reason)
        with contextlib.suppress(OSError):  # a full wake pipe already wakes the loop
            os.write(self._wake_write, b"x")

    def pids(self) -> dict[str, int]:
        """The pid of each node that has a running process."""
        return {r.name: r.popen.pid for r in self._runs if r.popen is not None}

    # -- the loop --------------------------------------------------------------------
    def run(self) -> LaunchOutcome:
        self._selector.register(self._wake_read, selectors.EVENT_READ, None)
        try:
            while True:
                now = time.monotonic()
                self._take_stop_requests(now)
                self._reap(now)
                self._check_readiness(now)
                if not self._stopping:
                    self._start_due(now)
                self._escalate(now)
                if self._done():
                    break
                for key, _ in self._selector.select(self._timeout(now)):
                    self._read(key.fd, key.data)
        finally:
            self._kill_all()
        return self._outcome or self._final_outcome()

    def _timeout(self, now: float) -> float:
        deadlines = [now + POLL_INTERVAL]
        deadlines += [r.restart_at for r in self._runs if r.state is State.BACKOFF]
        return max(0.0, min(deadlines) - now)

    def _done(self) -> bool:
        if self._stopping:
            return all(r.popen is None for r in self._runs)
        return all(r.state in _ENDED for r in self._runs)

    # -- starting --------------------------------------------------------------------
    def _start_due(self, now: float) -> None:
        for run in self._runs:
            if run.state is State.WAITING:
                deps = [self._by_name[d] for d in run.node.spec.after]
                dead = [d.name for d in deps if d.state in (State.FAILED, State.SKIPPED)]
                if dead:
                    run.state = State.SKIPPED
                    self._event(EventKind.SKIPPED, run, f"not started: {dead[0]} has failed")
                elif all(d.state in (State.UP, State.FINISHED) for d in deps):
                    self._start(run, now)
            elif run.state is State.BACKOFF and now >= run.restart_at:
                self._start(run, now)

    def _start(self, run: _Run, now: float) -> None:
        try:
            popen = spawn(run.node, self._cwd, self.launch_id)
        except OSError as error:
            why = spawn_error_text(run.node, error)
            self._event(EventKind.FAILED_TO_START, run, f"cannot start: {why}")
            self._give_up(run, failed=True, why=f"it could not be started ({why})")
            return
        run.popen, run.started_at, run.next_probe = popen, now, now
        run.state, run.not_ready, run.missing, run.stop_stage = State.STARTING, False, (), -1
        run.pipes = ChildPipes(self._selector, popen, lambda s, line: self._line(run, s, line))
        again = f", restart {run.restarts} of {run.node.spec.restart.max_restarts}"
        command = shlex.join(run.node.argv)
        message = f"started (pid {popen.pid}{again if run.restarts else ''}): {command}"
        self._event(EventKind.STARTED, run, message, pid=popen.pid)
        self._probe.started(run.node)

    def _check_readiness(self, now: float) -> None:
        for run in self._runs:
            if run.state is not State.STARTING or now < run.next_probe:
                continue
            run.next_probe = now + POLL_INTERVAL
            ready = run.node.spec.ready
            run.missing = self._probe.missing(run.node) if ready.checks_anything else ()
            if not run.missing:
                run.state = State.UP
                self._event(EventKind.UP, run, f"up after {now - run.started_at:.2f} s")
            elif now - run.started_at > ready.timeout:
                run.not_ready = True
                self._event(
                    EventKind.NOT_READY,
                    run,
                    f"not up within {ready.timeout:g} s: still missing {', '.join(run.missing)}",
                )
                self._begin_stop(run, now)

    # -- output --------------------------------------------------------------------
    def _read(self, fd: int, pipes: ChildPipes | None) -> None:
        if pipes is not None:
            pipes.read(fd)
            return
        with contextlib.suppress(BlockingIOError):  # the wake pipe: empty it
            while os.read(self._wake_read, 512):
                pass

    def _line(self, run: _Run, stream: Stream, line: str) -> None:
        self._reporter.output(run.name, stream, line)
        if self._logs is not None:
            self._logs.write(run.name, line)

    # -- exits -----------------------------------------------------------------------
    def _reap(self, now: float) -> None:
        for run in self._runs:
            if run.popen is None or run.popen.poll() is None:
                continue
            status = ExitStatus.from_returncode(run.popen.returncode)
            signal_group(run.popen, signal.SIGKILL)  # helpers the node left behind
            if run.pipes is not None:
                run.pipes.drain()
            run.popen, run.pipes = None, None
            self._probe.stopped(run.node)
            self._exited(run, status, now)

    def _exited(self, run: _Run, status: ExitStatus, now: float) -> None:
        if self._stopping:
            run.state = State.STOPPED
            self._event(EventKind.EXITED, run, f"stopped ({status.describe()})", status=status)
            return
        was_up = run.state is State.UP
        failed = status.failed or not was_up
        if run.not_ready:
            what = f"stopped because it was not up in time ({status.describe()})"
        elif not was_up:
            what = f"exited before it was up ({status.describe()})"
        else:
            what = f"{'died' if failed else 'finished'} ({status.describe()})"
        self._event(EventKind.EXITED, run, what, status=status)
        decision = decide_restart(run.node.spec.restart, failed, run.restarts)
        if decision.delay is None:
            self._give_up(run, failed, decision.reason, status)
            return
        run.restarts += 1
        run.state, run.restart_at = State.BACKOFF, now + decision.delay
        policy = run.node.spec.restart
        self._event(
            EventKind.RESTARTING,
            run,
            f"restarting in {decision.delay:g} s (restart {run.restarts} of "
            f"{policy.max_restarts}, policy '{policy.mode.value}')",
        )

    def _give_up(self, run: _Run, failed: bool, why: str, status: ExitStatus | None = None) -> None:
        run.state = State.FAILED if failed else State.FINISHED
        ended = f"{'failed' if failed else 'finished'}"
        if status is not None:
            ended += f" ({status.describe()})"
        if run.node.spec.required:
            self._outcome = LaunchOutcome(
                status=1 if failed else 0,
                message=f"required node '{run.name}' {ended}; not restarted: {why}",
                node=run.name,
                exit_status=status,
            )
            self._event(
                EventKind.GAVE_UP, run, f"{ended}, not restarted ({why}): stopping the graph"
            )
            self._begin_shutdown(time.monotonic())
        else:
            self._event(EventKind.GAVE_UP, run, f"{ended}, not restarted ({why})")

    # -- stopping --------------------------------------------------------------------
    def _take_stop_requests(self, now: float) -> None:
        while self._handled_requests < len(self._stop_requests):
            reason = self._stop_requests[self._handled_requests]
            self._handled_requests += 1
            if not self._stopping:
                self._reporter.event(LaunchEvent(EventKind.STOPPING, None, f"{reason}: stopping"))
                self._begin_shutdown(now)
            else:  # asked again: hurry to the next signal
                for run in self._runs:
                    if run.state is State.STOPPING:
                        run.stage_deadline = now

    def _begin_shutdown(self, now: float) -> None:
        self._stopping = True
        for run in self._runs:
            if run.popen is not None and run.state is not State.STOPPING:
                self._begin_stop(run, now)
            elif run.popen is None and run.state not in _ENDED:
                run.state = State.STOPPED

    def _begin_stop(self, run: _Run, now: float) -> None:
        run.state = State.STOPPING
        run.stop_stage = 0
        run.stage_deadline = now + self._graph.spec.shutdown.sigint_timeout
        if run.popen is not None:
            signal_group(run.popen, signal.SIGINT)

    def _escalate(self, now: float) -> None:
        shutdown = self._graph.spec.shutdown
        for run in self._runs:
            if run.popen is None or run.state is not State.STOPPING or now < run.stage_deadline:
                continue
            if run.stop_stage + 1 >= len(_STOP_SIGNALS):
                self._event(EventKind.SIGNALLED, run, "still running after SIGKILL (stuck)")
                run.stage_deadline = now + SIGKILL_WAIT
                continue
            waited = _STOP_SIGNALS[run.stop_stage].name
            run.stop_stage += 1
            sig = _STOP_SIGNALS[run.stop_stage]
            waits = (shutdown.sigint_timeout, shutdown.sigterm_timeout, SIGKILL_WAIT)
            self._event(
                EventKind.SIGNALLED, run, f"still running after {waited}: sending {sig.name}"
            )
            run.stage_deadline = now + waits[run.stop_stage]
            signal_group(run.popen, sig)

    def _kill_all(self) -> None:
        """Whatever happened, leave no child behind."""
        for run in self._runs:
            if run.popen is not None:
                signal_group(run.popen, signal.SIGKILL)
                with contextlib.suppress(subprocess.TimeoutExpired):
                    run.popen.wait(timeout=SIGKILL_WAIT)
                if run.pipes is not None:
                    run.pipes.close()
                run.pipes = None
        self._selector.close()
        for fd in (self._wake_read, self._wake_write):
            with contextlib.suppress(OSError):
                os.close(fd)

    def _final_outcome(self) -> LaunchOutcome:
        if self._stop_requests:
            return LaunchOutcome(status=0, message=f"stopped ({self._stop_requests[0]})")
        failed = [r.name for r in self._runs if r.state in (State.FAILED, State.SKIPPED)]
        if failed:
            return LaunchOutcome(
                status=1, message=f"every node has ended; failed: {', '.join(failed)}"
            )
        return LaunchOutcome(status=0, message="every node has finished")

    def _event(
        self,
        kind: EventKind,
        run: _Run,
        message: str,
        status: ExitStatus | None = None,
        pid: int | None = None,
    ) -> None:
        event = LaunchEvent(kind, run.name, message, status=status, pid=pid)
        self._reporter.event(event)
        if self._logs is not None:
            self._logs.write(run.name, f"[launch] {message}")
