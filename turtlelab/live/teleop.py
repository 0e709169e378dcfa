"""The teleop panel: drive the robot by hand from the notebook, on either backend.

``turtlelab.live.teleop(robot)`` shows arrow buttons, a slider pair for the speeds the
keys drive at (v and w), the command actually sent, and the live view beside them. Click
the panel, then hold the arrow keys (up/down: forward/back at v, left/right: turn at w,
two keys: an arc); space, or letting go, stops.

Every command goes through ``robot.drive``: validated and clamped to ``robot.limits`` like
any lab's command, and on a real robot under its safety layer (keep-alive, deadman, stale
sensors, exit stops). The page sends the held command every 0.1 s (a heartbeat) and a stop
the moment the keys are released, the panel loses focus or is removed from the page.
What stops the robot:

- releasing the keys or buttons, space, the stop button: the page sends a stop;
- no heartbeat for ``deadman_s`` (the page closed, the kernel busy, the network gone): the
  panel stops the robot, and a real robot's own deadman stops it too;
- a heartbeat that arrives later than ``deadman_s`` after it left the page (it waited
  while the kernel ran a cell) is never obeyed: the panel stops instead;
- ``panel.close()``; interrupting the kernel (also while it is idle); restarting or
  shutting it down (a real robot's exit stops: atexit, SIGTERM).

On the simulator, whose time passes only in ``sleep``, each heartbeat first lets the wall
time since the last one pass in the simulation, so the robot moves in real time.
"""

from __future__ import annotations

import math
import signal
import threading
import time
from pathlib import Path

from .._validate import positive_float
from ..contract import Robot
from ..errors import ConfigError, TurtlelabError
from .view import LiveView, anywidget, clock_runs_by_itself, traitlets

__all__ = ["TeleopPanel", "teleop", "hook_interrupt"]

MAX_CATCH_UP_S = 0.25  # the simulator: at most this much time passes on one heartbeat
_STOPPING_EVENTS = {"deadman", "safety_stop", "disconnected"}


class TeleopPanel(anywidget.AnyWidget):
    """Arrow keys, buttons and a slider pair driving ``robot`` (see the module docstring).

    speed_v_mps, speed_w_radps: what the keys drive at (default: half the limits; the page's
    sliders set them, up to the limits). deadman_s: longest silence of the page before the
    panel stops the robot. view: show the live view beside the controls (``panel.view``).
    """

    _esm = Path(__file__).with_name("teleop.js")
    max_v_mps = traitlets.Float().tag(sync=True)
    max_w_radps = traitlets.Float().tag(sync=True)
    speed_v_mps = traitlets.Float().tag(sync=True)
    speed_w_radps = traitlets.Float().tag(sync=True)
    beat_ms = traitlets.Int(100).tag(sync=True)
    sent = traitlets.List([0.0, 0.0]).tag(sync=True)
    status = traitlets.Unicode("stopped").tag(sync=True)

    def __init__(self, robot: Robot, *, deadman_s: float = 0.5, view: bool = True, **view_options):
        if not isinstance(robot, Robot):
            raise ConfigError(f"robot must be a turtlelab robot (from turtlelab.connect()), got {type(robot).__name__}")
        deadman_s = positive_float("deadman_s", deadman_s)
        shown = LiveView(robot, **view_options) if view else None
        limits = robot.limits
        super().__init__(
            max_v_mps=limits.max_linear_mps,
            max_w_radps=limits.max_angular_radps,
            speed_v_mps=round(limits.max_linear_mps / 2, 3),
            speed_w_radps=round(limits.max_angular_radps / 2, 3),
        )
        self.robot = robot
        self.deadman_s = deadman_s
        self.view = shown
        self.own_clock = self.view.own_clock if self.view is not None else clock_runs_by_itself(robot)
        self.closed = False
        self._lock = threading.RLock()
        self._moving = False
        self._beat_at = -math.inf  # wall clock of the last heartbeat obeyed
        self._catch_up_from: tuple[float, float] | None = None  # (wall, robot time) the simulator has caught up to
        self._min_delay_ms = math.inf  # smallest (kernel clock - page clock) seen: the page's clock offset
        self._watchdog: threading.Thread | None = None
        self.on_msg(self._on_front_end_message)
        self._unwatch = robot.watch(self._on_robot)
        self._unhook = hook_interrupt(lambda: self.stop("kernel interrupted"))

    # ----- what the page sends ---------------------------------------------------------------------
    def _on_front_end_message(self, widget, content, buffers) -> None:
        if not isinstance(content, dict):
            return
        if content.get("kind") == "drive":
            self.drive(content.get("v_mps"), content.get("w_radps"), sent_at_ms=content.get("t_ms"))
        elif content.get("kind") == "stop":
            self.stop(str(content.get("why", "released")))

    def drive(self, v_mps, w_radps, *, sent_at_ms: float | None = None) -> tuple[float, float]:
        """Drive at (v, w) through ``robot.drive`` (clamped); what the page's heartbeat calls.

        sent_at_ms: the page's clock when it sent this [ms]; a heartbeat later than
        ``deadman_s`` is not obeyed (the robot is stopped instead). Returns the (v, w) sent.
        """
        with self._lock:
            if self.closed or self.robot.closed:
                return (0.0, 0.0)
            if sent_at_ms is not None and self._late(sent_at_ms):
                self.stop("a key signal arrived late")
                return (0.0, 0.0)
            self._catch_up()
            try:
                sent = self.robot.drive(v_mps, w_radps)
            except TurtlelabError as error:  # drive() has stopped the robot already
                self._moving = False
                self.sent, self.status = [0.0, 0.0], f"stopped: {error}"
                return (0.0, 0.0)
            self._moving = sent != (0.0, 0.0)
            self._beat_at = time.perf_counter()
            self.sent = [float(sent[0]), float(sent[1])]
            self.status = "driving" if self._moving else "stopped"
        if self._moving:
            self._start_watchdog()
        return sent

    def stop(self, why: str = "released") -> None:
        """Stop the robot now; ``why`` is shown in the panel."""
        with self._lock:
            if not self.robot.closed:
                self._catch_up()
                self.robot.stop()
            self._moving = False
            self._catch_up_from = None
            self.sent, self.status = [0.0, 0.0], f"stopped ({why})"

    def close(self) -> None:
        """Stop the robot and close the panel (and its live view)."""
        if "_unhook" not in self.__dict__:  # a constructor that failed: nothing started
            return super().close()
        if self.closed:
            return
        self.stop("panel closed")
        self.closed = True
        self._unwatch()
        self._unhook()
        if self.view is not None:
            self.view.close()
        super().close()

    # ----- internals -----------------------------------------------------------------------------
    def _late(self, sent_at_ms: float) -> bool:
        """True when a heartbeat took longer than deadman_s from the page to here (beyond the fastest seen)."""
        try:
            delay_ms = time.time() * 1000.0 - float(sent_at_ms)
        except (TypeError, ValueError):
            return True
        if not math.isfinite(delay_ms):
            return True
        self._min_delay_ms = min(self._min_delay_ms, delay_ms)
        return delay_ms - self._min_delay_ms > 1000.0 * self.deadman_s

    def _catch_up(self) -> None:
        """On the simulator: let the wall time since the last heartbeat pass, with the command held so far."""
        if self.own_clock or self.robot.closed:
            return
        now, t = time.perf_counter(), self.robot.time()
        if self._catch_up_from is not None:
            wall0, t0 = self._catch_up_from
            lag_s = (now - wall0) - (t - t0)  # wall time that has not passed in the simulation yet
            if lag_s > 1e-3:
                self.robot.sleep(min(lag_s, MAX_CATCH_UP_S))
        self._catch_up_from = (now, self.robot.time())

    def _start_watchdog(self) -> None:
        if self._watchdog is None or not self._watchdog.is_alive():
            self._watchdog = threading.Thread(target=self._watch_heartbeat, name="turtlelab-teleop-deadman", daemon=True)
            self._watchdog.start()

    def _watch_heartbeat(self) -> None:
        while not self.closed:
            time.sleep(self.deadman_s / 5)
            with self._lock:
                if not self._moving:
                    return
                if time.perf_counter() - self._beat_at > self.deadman_s:
                    self.stop(f"no key signal for {self.deadman_s:g} s")
                    return

    def _on_robot(self, kind: str, value) -> None:
        if kind == "event" and value.kind in _STOPPING_EVENTS:
            self._moving = False
            self.sent, self.status = [0.0, 0.0], f"stopped by the robot: {value.kind}"

    def _repr_mimebundle_(self, **kwargs):
        import ipywidgets

        shown = ipywidgets.HBox([self, self.view]) if self.view is not None else ipywidgets.HBox([self])
        bundle = shown._repr_mimebundle_(**kwargs)
        if isinstance(bundle, tuple):
            bundle = bundle[0]
        bundle = dict(bundle)
        bundle["text/plain"] = f"teleop panel for {type(self.robot).__name__} (shows in JupyterLab, Notebook 7 or VS Code)"
        return bundle


def hook_interrupt(on_interrupt, kernel=None):
    """Call ``on_interrupt()`` when the kernel is interrupted while idle too; returns the unhook function.

    ipykernel ignores SIGINT while idle and, around each message it handles, puts back the
    handler it saved (``kernel.saved_sigint_handler``). Ours goes there: an interrupt between
    cells calls ``on_interrupt`` and then the handler found before. During a cell, Python's
    KeyboardInterrupt stops the robot as it always does (``with robot:``, ``drive``).
    Outside a kernel this does nothing.
    """
    if kernel is None:
        try:
            from IPython import get_ipython
        except ImportError:  # pragma: no cover - ipywidgets brings IPython
            return lambda: None
        kernel = getattr(get_ipython(), "kernel", None)
    previous = getattr(kernel, "saved_sigint_handler", None)
    if previous is None:
        return lambda: None

    def handler(signum, frame):
        on_interrupt()
        if callable(previous) and previous is not signal.default_int_handler:
            previous(signum, frame)

    kernel.saved_sigint_handler = handler

    def unhook() -> None:
        if kernel.saved_sigint_handler is handler:
            kernel.saved_sigint_handler = previous

    return unhook


def teleop(robot: Robot, **options) -> TeleopPanel:
    """The teleop panel for ``robot`` with its live view: leave it as a cell's value (see :class:`TeleopPanel`)."""
    return TeleopPanel(robot, **options)
