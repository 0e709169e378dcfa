"""The live view: the scan, the path, the command and the safety events while the robot moves.

``turtlelab.live.view(robot)`` shows, in a Jupyter front end, and keeps showing while a cell
runs ``run(robot, ...)`` or a hand-written loop, or while the robot stands:

- the scan in the robot frame (range rings every 0.5 m, the footprint, forward to the right),
  out to 3.5 m (the LDS-01's range) and further, in steps of 0.5 m, as soon as a return lies
  beyond (an LDS-02 sees up to 8 m);
- the world: its shapes where a map is known, the odometry path and pose with the scan
  drawn from it, and on the simulator the ground truth (path and footprint) beside it;
- the command last sent, as bars against the robot's limits (v, w and each wheel);
- the safety events (collision, deadman, safety stop, disconnected) as they happen.

How it keeps out of the loop's way: the robot tells the view after each command, sleep and
event (``Robot.watch``); on a sleep the view notes the pose (the path) and, at most
``max_fps`` times a second of wall time, reads a frame with ``peek_scan()`` (which changes
nothing in the run). A thread of its own turns frames into binary messages and sends them
while the loop sleeps; the page draws the points on a canvas itself (``view.js``), so the
kernel's part of a frame is a few hundred microseconds. Nothing is read or sent before a
page shows the view (a headless run pays one call per step). On a real robot, whose clock
runs by itself, the thread also reads frames while no loop runs, so the LiDAR shows while
the robot stands.

On the simulator, ``real_time_factor`` paces simulated time against the wall clock (1.0:
real time, to watch a run as it would happen; 4.0: four times faster); None runs as fast
as the simulator does and shows the newest state at up to ``max_fps``.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections import deque
from pathlib import Path

import numpy as np

from .._validate import positive_float
from ..contract import Event, Robot
from ..errors import ConfigError, TurtlelabError
from ..spec import BURGER
from .frame import Frame, event_text, read_frame, world_shapes

LOGGER = logging.getLogger("turtlelab.live")

__all__ = ["LiveView", "view", "clock_runs_by_itself"]

_CLOCK_PROBE_S = 0.02
_FALL_BEHIND_S = 0.5  # pacing: further behind the wall clock than this, start pacing afresh
_RING_M = 0.5  # the range rings of the robot-frame panel (view.js draws them as often) [m]


def _anywidget():
    try:
        import anywidget
        import traitlets
    except ImportError as error:  # pragma: no cover - a dependency of the package
        from ..errors import MissingExtraError

        raise MissingExtraError('the live view needs anywidget: pip install "anywidget>=0.9"') from error
    return anywidget, traitlets


def clock_runs_by_itself(robot: Robot, probe_s: float = _CLOCK_PROBE_S) -> bool:
    """True when ``robot.time()`` advances without ``sleep()`` (a real robot), False on a simulator."""
    t0 = robot.time()
    time.sleep(probe_s)
    return robot.time() > t0


anywidget, traitlets = _anywidget()


class LiveView(anywidget.AnyWidget):
    """The live view of ``robot`` (see the module docstring); show it as a cell's value.

    world: the map to draw (default: the robot's own world on the simulator, none on a real
    robot; pass ``turtlelab.load_world(name)`` for the room's map). max_fps: frames a second
    of wall time at most. real_time_factor: the simulator's pace (None: as fast as it runs).
    """

    _esm = Path(__file__).with_name("view.js")
    world = traitlets.Dict().tag(sync=True)
    limits = traitlets.Dict().tag(sync=True)
    footprint = traitlets.List().tag(sync=True)
    range_max_m = traitlets.Float(3.5).tag(sync=True)
    title = traitlets.Unicode("").tag(sync=True)

    def __init__(self, robot: Robot, *, world=None, max_fps: float = 20.0, real_time_factor: float | None = None, **kwargs):
        if not isinstance(robot, Robot):
            raise ConfigError(f"robot must be a turtlelab robot (from turtlelab.connect()), got {type(robot).__name__}")
        frame_period_s = 1.0 / positive_float("max_fps", max_fps)
        if real_time_factor is not None:
            real_time_factor = positive_float("real_time_factor", real_time_factor)
        own_clock = clock_runs_by_itself(robot)
        if real_time_factor is not None and own_clock:
            raise ConfigError(
                f"real_time_factor paces a simulator's time; {type(robot).__name__}'s clock runs in real time, "
                f"so it cannot be {real_time_factor!r}: leave it None"
            )
        limits = robot.limits
        world = world if world is not None else getattr(robot, "world", None)
        super().__init__(
            world=world_shapes(world),
            limits={"v_mps": limits.max_linear_mps, "w_radps": limits.max_angular_radps, "wheel_mps": limits.max_wheel_mps, "half_track_m": limits.half_track_m},
            footprint=np.asarray(BURGER.footprint, dtype=float).round(4).tolist(),
            title=type(robot).__name__,
            **kwargs,
        )
        self.robot = robot
        self.frame_period_s = frame_period_s
        self.own_clock = own_clock
        self.real_time_factor = real_time_factor
        self.frames_sent = 0
        self.last_message: tuple[dict, list[bytes]] | None = None
        self._lock = threading.Lock()
        self._path: list[list[float]] = []  # [t, x, y, theta, (x, y, theta) true or NaN] since the last frame
        self._events: list[Event] = []
        self._frame: Frame | None = None  # read on the loop's thread, sent by ours
        self._frame_read_at = -math.inf  # wall clock
        self._changed = threading.Event()
        self._closing = threading.Event()
        self._attached = False
        self._sender: threading.Thread | None = None
        self._pace_anchor: tuple[float, float] | None = None  # (wall, robot time)
        self._recent: deque = deque(maxlen=64)  # (t, odometry pose) lately: the pose at a scan's time
        self.on_msg(self._on_front_end_message)
        self._unwatch = robot.watch(self._on_robot)

    # ----- the robot's side (the thread that drives it) ----------------------------------------
    def _on_robot(self, kind: str, value) -> None:
        if kind == "event":
            with self._lock:
                self._events.append(value)
            self._changed.set()
            return
        if kind == "command":
            self._changed.set()
            return
        # a step: the robot slept
        if self.real_time_factor is not None:
            self._pace()
        if not self._attached:
            return
        truth = self.robot.true_pose()
        try:
            odom = self.robot.odometry().pose
        except TurtlelabError:  # a silent /odom: the frame below says so
            odom = np.full(3, math.nan)
        t_s = self.robot.time()
        row = [t_s, *odom, *(truth if truth is not None else (math.nan,) * 3)]
        if np.all(np.isfinite(odom)):
            self._recent.append((t_s, odom))
        now = time.perf_counter()
        due = now - self._frame_read_at >= self.frame_period_s
        # a simulator is read here, between its steps; a real robot's readings are thread-safe,
        # so our thread reads them, while the loop sleeps
        frame = self._read() if due and not self.own_clock else None
        with self._lock:
            self._path.append(row)
            if frame is not None:
                self._frame, self._frame_read_at = frame, now
        if due:
            self._changed.set()

    def _pace(self) -> None:
        """Hold the simulator back until simulated time has kept pace with the wall clock."""
        now, t = time.perf_counter(), self.robot.time()
        if self._pace_anchor is None:
            self._pace_anchor = (now, t)
        wall0, t0 = self._pace_anchor
        due = wall0 + (t - t0) / self.real_time_factor
        if now - due > _FALL_BEHIND_S:  # the kernel was idle, or a step took long: start afresh
            self._pace_anchor = (now, t)
        elif due > now:
            time.sleep(due - now)

    def _note_pose(self) -> None:
        try:
            odom = self.robot.odometry()
        except TurtlelabError:
            return
        self._recent.append((odom.stamp_s, odom.pose))

    def _read(self) -> Frame:
        """A frame now, its scan drawn from the odometry pose at the scan's time."""
        recent = list(self._recent)
        if not recent:
            return read_frame(self.robot)
        times, poses = np.array([t for t, _ in recent]), np.array([p for _, p in recent])
        order = np.argsort(times, kind="stable")  # the loop's thread and ours both note poses
        return read_frame(self.robot, recent=(times[order], poses[order]))

    # ----- the page's side -----------------------------------------------------------------------
    def _on_front_end_message(self, widget, content, buffers) -> None:
        if isinstance(content, dict) and content.get("kind") == "attach":
            self.attach()

    def attach(self) -> None:
        """Start sending frames (a page showed the view); sends the robot's state now."""
        frame = self._read()
        with self._lock:
            self._frame, self._frame_read_at = frame, time.perf_counter()
            self._attached = True
        self._send_pending(clear=True)
        if self._sender is None:
            self._sender = threading.Thread(target=self._send_loop, name="turtlelab-live-view", daemon=True)
            self._sender.start()

    def _send_loop(self) -> None:
        while not self._closing.is_set():
            try:
                if self._send_when_due():
                    return
            except Exception:  # the view must outlive one bad frame
                LOGGER.exception("the live view could not send a frame")
                time.sleep(self.frame_period_s)

    def _send_when_due(self) -> bool:
        """Wait for a change (or a frame period), then send; True when the view should end."""
        changed = self._changed.wait(self.frame_period_s)
        if self._closing.is_set() or self.robot.closed:
            return True
        if self.own_clock:
            # a real robot, driven by a loop or standing: we read it (its readings are thread-safe)
            with self._lock:
                stale = time.perf_counter() - self._frame_read_at >= self.frame_period_s
            if stale:
                if not changed:  # no loop notes its poses: note them here
                    self._note_pose()
                frame = self._read()
                with self._lock:
                    self._frame, self._frame_read_at = frame, time.perf_counter()
                changed = True
        if changed:
            self._changed.clear()
            self._send_pending()
            time.sleep(self.frame_period_s / 2)  # leave the loop the rest: at most max_fps * 2 messages
        return False

    def _send_pending(self, clear: bool = False) -> None:
        with self._lock:
            frame, path, events = self._frame, self._path, self._events
            self._path, self._events = [], []
        if frame is not None and len(frame.scan_R):
            self.range_max_m = scan_view_range_m(self.range_max_m, float(np.max(np.hypot(*frame.scan_R.T))))
        content, buffers = encode(frame, path, events, self.robot.last_command, clear=clear)
        self.last_message = (content, buffers)
        self.frames_sent += 1
        self.send(content, buffers)

    def close(self) -> None:
        """Stop watching the robot and close the widget."""
        if "_unwatch" not in self.__dict__:  # a constructor that failed: nothing started
            return super().close()
        self._closing.set()
        self._changed.set()
        self._unwatch()
        super().close()

    def _repr_mimebundle_(self, **kwargs):
        bundle = super()._repr_mimebundle_(**kwargs)
        if isinstance(bundle, tuple):
            bundle = bundle[0]
        bundle = dict(bundle)
        bundle["text/plain"] = f"live view of {self.title} (shows in JupyterLab, Notebook 7 or VS Code)"
        return bundle


def scan_view_range_m(shown_m: float, farthest_m: float) -> float:
    """The robot-frame panel's reach [m]: what it shows, grown to the next 0.5 m ring past the
    farthest return; it never shrinks, so the rings stay put once the room has been seen."""
    return max(shown_m, math.ceil(farthest_m / _RING_M) * _RING_M)


def encode(frame: Frame | None, path: list[list[float]], events: list[Event], command, *, clear: bool = False) -> tuple[dict, list[bytes]]:
    """A frame as one message: numbers in JSON, the scan and the path as float32 buffers.

    buffers: [scan_R (k, 2), scan_W (k, 2), path (n, 7) rows t, x, y, theta, true x, y, theta].
    """
    if frame is None:
        frame = Frame(math.nan, np.full(3, math.nan), None, tuple(command))
    path_rows = np.asarray(path, dtype=np.float32).reshape(-1, 7)
    content = {
        "kind": "frame",
        "clear": clear,
        "t_s": _number(frame.t_s),
        "odometry": [_number(x) for x in frame.odometry_WR],
        "truth": None if frame.true_WR is None else [_number(x) for x in frame.true_WR],
        "command": [float(c) for c in command],
        "scan_stamp_s": _number(frame.scan_stamp_s),
        "scan_pose": None if frame.scan_pose_WR is None else [_number(x) for x in frame.scan_pose_WR],
        "points": int(frame.scan_R.shape[0]),
        "path_rows": int(path_rows.shape[0]),
        "events": [{"t_s": _number(e.stamp_s), "text": event_text(e)} for e in events],
        "problem": frame.problem,
    }
    buffers = [
        np.ascontiguousarray(frame.scan_R, dtype=np.float32).tobytes(),
        np.ascontiguousarray(frame.scan_W, dtype=np.float32).tobytes(),
        path_rows.tobytes(),
    ]
    return content, buffers


def _number(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def view(robot: Robot, **options) -> LiveView:
    """The live view of ``robot``: leave it as a cell's value (options: see :class:`LiveView`)."""
    return LiveView(robot, **options)
