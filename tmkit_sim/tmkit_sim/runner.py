"""The simulation thread: the only thread that touches the simulation (no ROS imports).

Paced mode steps whenever a step falls due on the wall clock (:class:`~tmkit.sim.pacing.
Pacer`), sleeping to absolute deadlines in between; lockstep mode steps only for step
requests. Before every step the latest command (from :class:`CommandMailbox`, filled by
the subscription callback) becomes the servo targets; after it the outputs are
published at their rates of simulated time. Other threads talk to the simulation
through requests (step, reset, snapshot, reparent) that the thread serves between
steps; a request's caller waits on its :class:`Reply`.

Published time never runs backwards: a reset restarts the physics at time 0, and the
stamps (and /clock) go on from where they were (``epoch_ns``).
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from tmkit.errors import TmkitError
from tmkit.sim.commands import CommandDecoder, CommandOutcome
from tmkit.sim.errors import SimError
from tmkit.sim.pacing import Pacer
from tmkit.sim.simulation import Simulation

#: The most steps one request may ask for (1000 s at 1 ms).
MAX_STEPS = 1_000_000
#: Steps between checks for MuJoCo's instability warning.
STABILITY_CHECK_STEPS = 500


class Outputs(Protocol):
    """Where the thread's publications go (the node's publishers). The joint state is
    read straight into ``joint_buffers()`` (positions, velocities, efforts), then
    published with ``joint_states``."""

    def joint_buffers(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...
    def joint_states(self, stamp_ns: int) -> None: ...
    def clock(self, stamp_ns: int) -> None: ...
    def objects(self, stamp_ns: int, poses: np.ndarray) -> None: ...


class Log(Protocol):
    def info(self, message: str) -> None: ...
    def warning(self, message: str) -> None: ...
    def error(self, message: str) -> None: ...


class CommandMailbox:
    """The latest command, handed from the subscription thread to the simulation thread."""

    def __init__(self, decoder: CommandDecoder, start: np.ndarray) -> None:
        self.decoder = decoder
        self.condition = threading.Condition()
        self.targets = np.array(start, dtype=np.float64)
        self.velocities = np.zeros_like(self.targets)
        self.dirty = False
        self.received = 0

    def put(self, names: Any, positions: Any, velocities: Any) -> CommandOutcome:
        """Decode a command into the mailbox (``CommandError`` leaves it as it was)."""
        with self.condition:
            outcome = self.decoder.apply(
                names, positions, velocities, self.targets, self.velocities
            )
            self.dirty = True
            self.received += 1
            self.condition.notify_all()
        return outcome

    def take(self, sim: Simulation) -> None:
        """Hand a new command to ``sim`` (simulation thread)."""
        if self.dirty:
            with self.condition:
                sim.set_targets(self.targets, self.velocities)
                self.dirty = False

    def reset(self, start: np.ndarray) -> None:
        with self.condition:
            self.targets[:] = start
            self.velocities[:] = 0.0
            self.dirty = False

    def wait_newer(self, count: int, timeout: float) -> bool:
        """Wait until a command after the ``count``-th has arrived (or ``timeout`` s)."""
        with self.condition:
            return self.condition.wait_for(lambda: self.received > count, timeout)


@dataclass
class Reply:
    """The answer to a request: ``value`` or ``error`` once ``done`` is set."""

    done: threading.Event = field(default_factory=threading.Event)
    value: Any = None
    error: str | None = None

    def wait(self, timeout: float) -> Any:
        if not self.done.wait(timeout):
            raise SimError(f"the simulation did not answer within {timeout:.1f} s")
        if self.error is not None:
            raise SimError(self.error)
        return self.value


@dataclass(frozen=True)
class Rates:
    """Physics steps between publications (each >= 1)."""

    joint_states: int = 1
    clock: int = 1
    objects: int = 10


class SimRunner:
    """Runs ``sim`` on its own thread (see the module docstring)."""

    def __init__(
        self,
        sim: Simulation,
        outputs: Outputs,
        log: Log,
        rates: Rates,
        lockstep: bool,
        real_time_factor: float = 1.0,
        command_timeout: float = 0.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.sim = sim
        self.outputs = outputs
        self.log = log
        self.rates = rates
        self.lockstep = lockstep
        self.command_timeout = command_timeout
        self.clock = clock
        self.mailbox = CommandMailbox(CommandDecoder(sim.model.graph), sim.model.start.vector)
        self.pacer = Pacer(sim.model.timestep, real_time_factor)
        self.timestep_ns = round(sim.model.timestep * 1e9)
        self.epoch_ns = 0
        self.sync_misses = 0
        self._syncing = False  # paced mode: a controller answers, so steps wait for it
        self._heard = 0  # commands received when the last sync wait was missed
        self._requests: queue.SimpleQueue[tuple[str, Any, Reply]] = queue.SimpleQueue()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="simulation", daemon=True)
        self._joint_buffers = outputs.joint_buffers()
        self._poses = np.zeros((len(sim.object_names), 7))
        self._published_count = 0
        self._unstable_seen = 0
        self._started = False

    # ------------------------------------------------------------ other threads
    @property
    def stamp_ns(self) -> int:
        """Published time now: ns since the simulation started (never decreases)."""
        return self.epoch_ns + self.sim.steps * self.timestep_ns

    def start(self) -> None:
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        self._requests.put(("stop", None, Reply()))
        if self._thread.is_alive():
            self._thread.join(timeout)

    def request(self, kind: str, argument: Any = None) -> Reply:
        """Queue a request: ``step`` (a step count), ``reset``, ``snapshot``, ``reparent``
        (frame, new parent) or ``parents`` (object → scene parent)."""
        reply = Reply()
        self._requests.put((kind, argument, reply))
        return reply

    # ------------------------------------------------------------ the thread
    def _run(self) -> None:
        last_error, backoff = "", 0.01
        while not self._stop.is_set():
            try:
                if not self._started:
                    self._publish(force=True)
                    self._started = True
                if self.lockstep:
                    self._serve(block=True)
                else:
                    self._serve(block=False)
                    self._paced_steps()
                last_error, backoff = "", 0.01
            except Exception as error:  # never let the thread die: report and go on
                text = f"simulation thread: {type(error).__name__}: {error}"
                if text != last_error:  # once per distinct error, not at 1 kHz
                    self.log.error(text)
                    last_error = text
                self._stop.wait(backoff)
                backoff = min(1.0, backoff * 2)

    def _paced_steps(self) -> None:
        now = self.clock()
        for _ in range(self.pacer.due(now, self.sim.steps)):
            self._await_command()
            self._one_step()
        delay = self.pacer.next_time(self.sim.steps) - self.clock()
        if delay > 0:
            self._stop.wait(min(delay, 0.01))

    def _await_command(self) -> None:
        """Paced with a command timeout: wait for the command answering the last state
        while a controller answers; a missed wait stops waiting until the next command."""
        if self.command_timeout <= 0:
            return
        mailbox = self.mailbox
        if not self._syncing:
            self._syncing = mailbox.received > self._heard
            if not self._syncing:
                return
        if not mailbox.wait_newer(self._published_count, self.command_timeout):
            self.sync_misses += 1
            self._syncing, self._heard = False, mailbox.received

    def _one_step(self) -> None:
        self.mailbox.take(self.sim)
        self.sim.step(1)
        self._publish()
        if self.sim.steps % STABILITY_CHECK_STEPS == 0:
            self._check_stability()

    def _publish(self, force: bool = False) -> None:
        steps, rates = self.sim.steps, self.rates
        stamp = self.epoch_ns + steps * self.timestep_ns
        if force or steps % rates.joint_states == 0:
            self.sim.read_joints(*self._joint_buffers)
            self._published_count = self.mailbox.received
            self.outputs.joint_states(stamp)
        if force or steps % rates.clock == 0:
            self.outputs.clock(stamp)
        if self._poses.size and (force or steps % rates.objects == 0):
            self.sim.read_objects(self._poses)
            self.outputs.objects(stamp, self._poses)

    def _serve(self, block: bool) -> None:
        while True:
            try:
                kind, argument, reply = self._requests.get(block=block, timeout=0.1)
            except queue.Empty:
                return
            block = False
            try:
                reply.value = self._handle(kind, argument)
            except TmkitError as error:
                reply.error = error.message
                if kind in ("reparent", "parents"):
                    self.log.warning(f"{kind}: {error.message}")
            except Exception as error:
                reply.error = f"{type(error).__name__}: {error}"
                self.log.error(f"{kind} request failed: {reply.error}")
            reply.done.set()

    def _handle(self, kind: str, argument: Any) -> Any:
        if kind == "step":
            return self._lockstep(int(argument))
        if kind == "reset":
            self.epoch_ns = self.stamp_ns
            self.sim.reset()
            self.mailbox.reset(self.sim.model.start.vector)
            self.pacer.start(self.clock(), 0)
            self._publish(force=True)
            return self.stamp_ns
        if kind == "snapshot":
            return np.array(self.sim.data.qpos)
        if kind == "reparent":
            frame, parent = argument
            return self._follow(frame, parent)
        if kind == "parents":
            return [self._follow(f, p) for f, p in dict(argument).items()]
        if kind == "stop":
            return None
        raise SimError(f"unknown request '{kind}'")

    def _follow(self, frame: str, parent: str) -> str | None:
        change = self.sim.follow_parent(frame, parent)
        if change is not None:
            self.log.info(change)
        return change

    def _lockstep(self, steps: int) -> int:
        if not self.lockstep:
            raise SimError(
                "the simulation is paced to the wall clock (mode paced): /sim/step works "
                "in lockstep mode only"
            )
        if not 0 <= steps <= MAX_STEPS:
            raise SimError(f"cannot take {steps} steps in one request (at most {MAX_STEPS})")
        for _ in range(steps):
            if self.command_timeout > 0 and not self.mailbox.wait_newer(
                self._published_count, self.command_timeout
            ):
                self.sync_misses += 1
            self._one_step()
        return self.stamp_ns

    def _check_stability(self) -> None:
        import mujoco

        count = int(self.sim.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number)
        if count > self._unstable_seen:
            self._unstable_seen = count
            self.log.error(
                "the physics became unstable (bad accelerations) and MuJoCo reset the state"
            )


def parents_of(frames: Mapping[str, str], objects: tuple[str, ...]) -> dict[str, str]:
    """The scene parents of the simulation's objects among ``frames`` (frame → parent)."""
    return {name: frames[name] for name in objects if name in frames}
