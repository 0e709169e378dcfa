"""The ros backend's clock: the laptop's wall clock, or the simulator's ``/clock`` (ROS's ``use_sim_time``).

A real TurtleBot3 publishes no ``/clock``: time is wall time, :class:`WallClock`. A simulator
that runs faster (or slower) than real time publishes its time on ``/clock``
(rosgraph_msgs/Clock), and a ROS node with ``use_sim_time`` then measures every duration in
it; :class:`SimClock` does the same for the ros backend. Its sleeps, its deadman and its
stale-sensor timeouts all count simulated seconds, so a 0.5 s deadman at ten times real
time fires after 0.05 s of wall time, when the robot has driven 0.5 s without a new command.

A simulator that stops publishing (paused, frozen, gone) would freeze every such timeout,
so the clock is watched like a sensor, in wall time: :meth:`SimClock.silent_s` says how
long it has been quiet, and the safety layer stops the robot when that exceeds its limit.
"""

from __future__ import annotations

import heapq
import itertools
import math
import threading
import time

from ..ros.messages import MessageError, stamp_seconds

__all__ = ["WallClock", "SimClock", "CLOCK_TOPIC"]

CLOCK_TOPIC = "/clock"


class WallClock:
    """This computer's monotonic clock [s]; sleeping paces wall time."""

    follows_sim_time = False

    def now_s(self) -> float:
        return time.monotonic()

    def silent_s(self) -> float:
        """Wall time is never silent."""
        return 0.0

    def sleep(self, dt_s: float, timeout_s: float = math.inf) -> None:
        time.sleep(dt_s)

    def wait(self, stop: threading.Event, dt_s: float) -> None:
        """Wait ``dt_s``, or less if ``stop`` is set."""
        stop.wait(dt_s)


class SimClock:
    """The latest time heard on /clock [s]; sleeping waits until it has advanced far enough.

    ``on_message`` is the /clock subscription's callback. Until the first message, ``now_s()``
    raises; the backend waits for one when connecting.

    A simulator publishes /clock 100 times a simulated second, 400 times a wall second at four
    times real time, and each message arrives on the connection's thread. Only the waiters whose
    time has come are woken (each waits on an event of its own, kept in a heap by the time it
    waits for): waking every waiter at every message made each one take the interpreter's lock
    and go back to sleep, hundreds of times a second, on a machine whose cores the program's own
    computing, the simulator and other work share.
    """

    follows_sim_time = True

    def __init__(self):
        self._lock = threading.Lock()
        self._now_s: float | None = None
        self._heard_at_wall_s = time.monotonic()
        self._waiters: list[tuple[float, int, threading.Event]] = []  # heap of (until [s of /clock], tie, event)
        self._tie = itertools.count()

    def on_message(self, msg: dict) -> None:
        t_s = stamp_seconds(msg.get("clock") if isinstance(msg, dict) else None)
        if not math.isfinite(t_s):
            raise MessageError(f"/clock must be finite, got {t_s}")
        with self._lock:
            # time may step back (a simulator restarted): like ROS, follow it; a sleep then waits longer
            self._now_s = t_s
            self._heard_at_wall_s = time.monotonic()
            while self._waiters and self._waiters[0][0] <= t_s:
                heapq.heappop(self._waiters)[2].set()

    @property
    def started(self) -> bool:
        return self._now_s is not None

    def now_s(self) -> float:
        if self._now_s is None:
            raise RuntimeError("no /clock message yet")
        return self._now_s

    def silent_s(self) -> float:
        """Wall seconds since the last /clock message."""
        return time.monotonic() - self._heard_at_wall_s

    def _wake_at(self, dt_s: float) -> tuple[float, threading.Event]:
        """(the /clock time ``dt_s`` from now, an event set once /clock reads it)."""
        reached = threading.Event()
        with self._lock:
            until_s = self.now_s() + dt_s
            if self._now_s >= until_s:
                reached.set()
            else:
                heapq.heappush(self._waiters, (until_s, next(self._tie), reached))
        return until_s, reached

    def _forget(self, reached: threading.Event) -> None:
        """A waiter that gave up before its time: out of the heap."""
        with self._lock:
            self._waiters = [w for w in self._waiters if w[2] is not reached]
            heapq.heapify(self._waiters)

    def sleep(self, dt_s: float, timeout_s: float = math.inf) -> None:
        """Return once /clock reads ``dt_s`` later than now; TimeoutError if it stays silent ``timeout_s`` of wall time.

        The silence is counted while this sleep waits: a program that computed for longer than
        ``timeout_s`` (or a process the machine did not run for a while) has its /clock messages
        still queued, and they get their ``timeout_s`` to arrive before the clock counts as gone.
        """
        waiting_since_s = time.monotonic()
        _, reached = self._wake_at(dt_s)
        while not reached.wait(min(0.05, max(1e-3, timeout_s - (time.monotonic() - max(self._heard_at_wall_s, waiting_since_s))))):
            silent_s = time.monotonic() - max(self._heard_at_wall_s, waiting_since_s)
            if silent_s > timeout_s:
                self._forget(reached)
                raise TimeoutError(f"/clock has been silent for {silent_s:.2f} s (limit {timeout_s:g} s): is the simulator paused or gone?")

    def wait(self, stop: threading.Event, dt_s: float, wall_cap_s: float | None = None) -> None:
        """Wait ``dt_s`` of simulated time, at most ``wall_cap_s`` (default ``dt_s``) of wall time, or until ``stop`` is set.

        The cap keeps a waiter (the command keeper) alive when the clock freezes: it can then
        notice the silence and stop the robot.
        """
        deadline_wall_s = time.monotonic() + (dt_s if wall_cap_s is None else wall_cap_s)
        _, reached = self._wake_at(dt_s)
        while not stop.is_set():
            left_s = deadline_wall_s - time.monotonic()
            if left_s <= 0:
                break
            if reached.wait(min(left_s, 0.05)):
                return
        self._forget(reached)
