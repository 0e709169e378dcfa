"""The robot contract every backend meets, and the public check that proves it.

A lab loop reads like the ROS idiom (read sensors, compute, command, wait)::

    with turtlelab.connect() as robot:    # leaving the block, by error or Ctrl-C too, stops the robot
        pose = robot.odometry().pose
        v, w = move_to(goal, pose, gains)
        robot.drive(v, w)                 # clamped to robot.limits, always
        robot.sleep(0.1)

Element by element:

``odometry() -> Odometry``
    The robot's own pose estimate in its odometry frame and the measured body velocities.
``scan() -> Scan``
    The latest complete LiDAR revolution; invalid beams are marked by ``Scan.valid``.
``imu() -> Imu``
    IMU yaw and yaw rate.
``drive(v_mps, w_radps) -> (v, w)``
    Command body velocities: real numbers (int, float, numpy scalars and 0-d arrays). A
    finite command is clamped to ``limits`` (including each wheel, keeping the curvature) and
    the command actually sent is returned and kept as ``last_command``. Anything else (NaN,
    inf, ``10**400``, text such as ``"0.1"``, ``True``) stops the robot and raises
    ConfigError; a command the backend fails to send stops the robot and re-raises.
``stop()``
    Command zero velocity now.
``sleep(dt_s)``
    Let ``dt_s`` > 0 seconds pass: the simulator advances simulated time, a real robot paces wall time.
``time() -> float``
    The backend's clock [s]; sensor stamps use it.
``true_pose() -> ndarray | None``
    Ground truth (3,) in the world frame where the backend knows it (the simulator), else None.
``pop_events() -> list[Event]``
    Events since the last call (a collision, a safety stop), oldest first.
``peek_scan() -> Scan``
    The scan ``scan()`` would return now, read so that nothing changes: a view may look
    without changing the run it watches (the simulator draws no noise for it).
``watch(watcher) -> unwatch``
    ``watcher(kind, value)`` is called after each command (``"command"``, the (v, w) sent),
    each sleep (``"step"``, None) and each event (``"event"``, the Event), on the thread
    that caused it; a watcher's error is logged, never raised into the loop. For views and
    loggers: a watcher reads, it never commands.
context manager, ``close()``
    Leaving ``with robot:`` stops the robot whatever the reason and keeps the connection;
    ``close()`` stops it and releases the backend. Commands after ``close()`` raise.

Backends subclass :class:`Robot` and implement the underscored hooks; validation and
limits live here, once, around every backend.
"""

from __future__ import annotations

import abc
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._validate import finite_float, instance_of, positive_float
from .errors import ConfigError, TurtlelabError
from .readings import Imu, Odometry, Scan
from .spec import LAB_LIMITS, LidarSpec, Limits

__all__ = ["Robot", "Event", "RobotClosedError", "ContractError", "check_robot", "check_seed_determinism"]

LOGGER = logging.getLogger("turtlelab")


class RobotClosedError(TurtlelabError, RuntimeError):
    """A command or reading was asked of a robot after ``close()``."""


class ContractError(TurtlelabError, AssertionError):
    """A backend broke the robot contract (raised by :func:`check_robot`)."""


@dataclass(frozen=True)
class Event:
    """Something that happened during a run: ``kind`` (e.g. "collision"), when, and details."""

    stamp_s: float
    kind: str
    detail: dict[str, Any] = field(default_factory=dict)


class Robot(abc.ABC):
    """Base of every backend: validation, limits and stop-on-exit, around the hooks below.

    ``lidar``: the robot's LiDAR (a ``LidarSpec``), whose noise model the scan consumers take
    (``BayParker``, ``Docker``, ``ScanMatchingSlam``); None when the backend does not know it.
    """

    lidar: LidarSpec | None = None

    def __init__(self, limits: Limits = LAB_LIMITS):
        self._limits = instance_of("limits", limits, Limits, "turtlelab.Limits")
        self._last_command = (0.0, 0.0)
        self._closed = False
        self._events: list[Event] = []
        self._watchers: list[Callable[[str, Any], None]] = []

    # ----- what a backend implements -------------------------------------------------------
    @abc.abstractmethod
    def odometry(self) -> Odometry: ...

    @abc.abstractmethod
    def scan(self) -> Scan: ...

    @abc.abstractmethod
    def imu(self) -> Imu: ...

    @abc.abstractmethod
    def time(self) -> float: ...

    @abc.abstractmethod
    def _send_command(self, v_mps: float, w_radps: float) -> None:
        """Send an already validated and clamped command."""

    @abc.abstractmethod
    def _advance(self, dt_s: float) -> None:
        """Let dt_s > 0 seconds pass."""

    def _release(self) -> None:
        """Free the backend's resources (connections, threads); called once by close()."""

    # ----- the contract, implemented once ----------------------------------------------------
    @property
    def limits(self) -> Limits:
        """The velocity envelope every command is clamped to."""
        return self._limits

    @property
    def last_command(self) -> tuple[float, float]:
        """The last (v [m/s], w [rad/s]) actually sent, after clamping."""
        return self._last_command

    @property
    def closed(self) -> bool:
        return self._closed

    def drive(self, v_mps: float, w_radps: float) -> tuple[float, float]:
        """Command body velocities; returns the (v, w) actually sent after clamping."""
        self._check_open()
        try:
            v = finite_float("v_mps", v_mps)
            w = finite_float("w_radps", w_radps)
            v, w = self._limits.clamp(v, w)
            self._send_command(v, w)
        except BaseException:  # a bad number, a refusing backend, Ctrl-C: no command survives its failure
            self._stop_after_failure()
            raise
        self._last_command = (v, w)
        self._tell("command", (v, w))
        return v, w

    def stop(self) -> None:
        """Command zero velocity."""
        if self._closed:
            return
        self._send_command(0.0, 0.0)
        self._last_command = (0.0, 0.0)
        self._tell("command", (0.0, 0.0))

    def _stop_after_failure(self) -> None:
        """Stop after a failed drive(); a stop that fails too must not hide the first error."""
        try:
            self.stop()
        except Exception:  # last_command keeps saying what was last sent
            pass

    def sleep(self, dt_s: float) -> None:
        """Let dt_s > 0 seconds pass (simulated time on the simulator, wall time on a robot)."""
        self._check_open()
        self._advance(positive_float("dt_s", dt_s))
        self._tell("step", None)

    def peek_scan(self) -> Scan:
        """The scan ``scan()`` returns now, read without changing anything (for views)."""
        return self.scan()

    def watch(self, watcher: Callable[[str, Any], None]) -> Callable[[], None]:
        """Call ``watcher(kind, value)`` after each command, sleep and event; returns the function that stops it."""
        if not callable(watcher):
            raise ConfigError(f"watcher must be callable as watcher(kind, value), got {watcher!r}")
        self._watchers = [*self._watchers, watcher]  # copied: a watcher may leave while the others are told

        def unwatch() -> None:
            self._watchers = [w for w in self._watchers if w is not watcher]

        return unwatch

    def _tell(self, kind: str, value: Any) -> None:
        for watcher in self._watchers:
            try:
                watcher(kind, value)
            except Exception:  # a view's bug must not stop (or keep driving) the robot
                LOGGER.exception("a robot watcher failed on %r", kind)

    def true_pose(self) -> np.ndarray | None:
        """Ground-truth pose (3,) in the world frame where known; None on a real robot."""
        return None

    def pop_events(self) -> list[Event]:
        """Events recorded since the last call, oldest first."""
        events, self._events = self._events, []
        return events

    def _record_event(self, kind: str, **detail: Any) -> None:
        event = Event(self.time(), kind, detail)
        self._events.append(event)
        self._tell("event", event)

    def close(self) -> None:
        """Stop the robot and release the backend. Idempotent."""
        if self._closed:
            return
        try:
            self.stop()
        finally:
            self._closed = True
            self._release()

    def _check_open(self) -> None:
        if self._closed:
            raise RobotClosedError(f"{type(self).__name__} is closed; connect again with turtlelab.connect()")

    def __enter__(self):
        self._check_open()
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is None:
            self.stop()
        else:
            try:
                self.stop()
            except Exception:  # never hide the error that ended the block
                pass
        return False


# ----- the conformance check ------------------------------------------------------------------
def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ContractError(message)


def _check_odometry(odom: object) -> None:
    _require(isinstance(odom, Odometry), f"odometry() must return an Odometry, got {type(odom).__name__}")
    _require(odom.pose.shape == (3,), f"odometry().pose must have shape (3,), got {odom.pose.shape}")
    _require(bool(np.all(np.isfinite(odom.pose))), f"odometry().pose must be finite, got {odom.pose}")
    _require(-math.pi < odom.theta <= math.pi, f"odometry() heading must be wrapped to (-pi, pi], got {odom.theta}")
    _require(math.isfinite(odom.stamp_s), f"odometry().stamp_s must be finite, got {odom.stamp_s}")


def _check_scan(scan: object) -> None:
    _require(isinstance(scan, Scan), f"scan() must return a Scan, got {type(scan).__name__}")
    _require(len(scan) > 0, "scan() must hold at least one beam")
    _require(scan.valid.shape == scan.ranges_m.shape, "Scan.valid must mark every beam")
    _require(0 < scan.range_min_m < scan.range_max_m, f"scan range window is not ordered: {scan.range_min_m}..{scan.range_max_m}")
    _require(bool(np.all(np.isfinite(scan.angles_rad))), "scan beam angles must be finite")
    points = scan.points_sensor()
    _require(points.shape == (int(scan.valid.sum()), 2), "Scan.points_sensor() must give one point per valid beam")


def _check_imu(imu: object) -> None:
    _require(isinstance(imu, Imu), f"imu() must return an Imu, got {type(imu).__name__}")
    _require(math.isfinite(imu.yaw_rad) and math.isfinite(imu.yaw_rate_radps), f"imu() must be finite, got {imu}")


def _check_true_pose(robot: Robot) -> None:
    pose = robot.true_pose()
    if pose is None:
        return
    _require(isinstance(pose, np.ndarray) and pose.shape == (3,), f"true_pose() must be None or a (3,) array, got {pose!r}")
    _require(bool(np.all(np.isfinite(pose))), f"true_pose() must be finite, got {pose}")
    _require(-math.pi < pose[2] <= math.pi, f"true_pose() heading must be wrapped to (-pi, pi], got {pose[2]}")


def _check_events(robot: Robot) -> None:
    events = robot.pop_events()
    _require(isinstance(events, list), f"pop_events() must return a list, got {type(events).__name__}")
    for event in events:
        _require(isinstance(event, Event), f"pop_events() must hold turtlelab.Event items, got {type(event).__name__}")
    _require(robot.pop_events() == [], "pop_events() must empty the queue: a second call returned events again")


def _check_closing(robot: Robot) -> None:
    robot.close()
    _require(robot.closed, "close() must leave robot.closed True")
    robot.close()  # idempotent
    try:
        robot.drive(0.05, 0.0)
    except RobotClosedError:
        pass
    else:
        raise ContractError("drive() after close() must raise RobotClosedError")


def check_robot(robot: Robot, *, dt_s: float = 0.1, drive_test: bool = True, close_test: bool = False) -> None:
    """Check that ``robot`` meets the contract; raise ContractError at the first breach.

    With ``drive_test`` the check moves the robot: about 1.5 cm forward at 0.05 m/s and a
    command beyond the limits that is stopped at once. On a real robot, give it 0.3 m of
    free floor ahead. The robot is stopped when the check ends, pass or fail. With
    ``close_test`` it ends by closing the robot and checks that a command then raises.
    Reproducibility under a seed is :func:`check_seed_determinism`'s part.
    """
    _require(isinstance(robot, Robot), f"a robot must subclass turtlelab.Robot, got {type(robot).__name__}")
    try:
        t0 = robot.time()
        _require(isinstance(t0, float) and math.isfinite(t0), f"time() must be a finite float, got {t0!r}")
        _check_odometry(robot.odometry())
        _check_scan(robot.scan())
        _check_imu(robot.imu())
        _check_true_pose(robot)
        _check_events(robot)

        for bad in (0.0, -dt_s, math.nan):
            try:
                robot.sleep(bad)
            except ConfigError:
                pass
            else:
                raise ContractError(f"sleep({bad}) must raise ConfigError")
        robot.sleep(dt_s)
        _require(robot.time() > t0, f"sleep({dt_s}) must advance time(): {t0} -> {robot.time()}")

        robot.stop()
        _require(robot.last_command == (0.0, 0.0), f"stop() must leave last_command (0, 0), got {robot.last_command}")
        if not drive_test:
            if close_test:
                _check_closing(robot)
            return

        limits = robot.limits
        sent = robot.drive(10.0, -10.0)
        robot.stop()
        _require(limits.allows(*sent), f"drive(10, -10) sent {sent}, outside the limits {limits}")
        _require(robot.last_command == (0.0, 0.0), f"stop() must leave last_command (0, 0), got {robot.last_command}")
        _require(sent[0] > 0 and sent[1] < 0, f"clamping must keep the command's direction, got {sent}")

        for bad in ((math.nan, 0.0), (0.0, math.inf), (10**400, 0.0), ("0.05", 0.0), (0.0, True)):
            robot.drive(0.05, 0.0)
            try:
                robot.drive(*bad)
            except ConfigError:
                pass
            else:
                raise ContractError(f"drive{bad!r} must raise ConfigError")
            _require(robot.last_command == (0.0, 0.0), f"drive{bad!r} must stop the robot, last_command is {robot.last_command}")

        start = robot.odometry().pose
        robot.drive(0.05, 0.0)
        for _ in range(3):
            robot.sleep(dt_s)
        robot.stop()
        moved = robot.odometry().pose[:2] - start[:2]
        heading = np.array([math.cos(start[2]), math.sin(start[2])])
        _require(float(moved @ heading) > 0.0, f"drive(0.05, 0) then sleep must move the robot forward, moved {moved}")

        for interrupt in (RuntimeError("controller failed"), KeyboardInterrupt()):
            try:
                with robot:
                    robot.drive(0.05, 0.0)
                    raise interrupt
            except type(interrupt):
                pass
            _require(
                robot.last_command == (0.0, 0.0),
                f"leaving `with robot:` by {type(interrupt).__name__} must stop the robot, last_command is {robot.last_command}",
            )
        with robot:
            robot.drive(0.05, 0.0)
        _require(robot.last_command == (0.0, 0.0), "leaving `with robot:` normally must stop the robot")
        _check_true_pose(robot)
        _check_events(robot)
        if close_test:
            _check_closing(robot)
    finally:
        if not robot.closed:
            robot.stop()


def check_seed_determinism(make_robot: Callable[[int], Robot], *, seed: int = 0, steps: int = 20, dt_s: float = 0.1) -> None:
    """Two robots made with one seed must give identical readings and motion; raise ContractError if not.

    ``make_robot(seed)`` builds a fresh robot (e.g. ``lambda s: turtlelab.connect(world="square", seed=s)``).
    Both are driven through the same arc, reading odometry, the scan and the IMU at every
    step, and must agree bit for bit: each robot owns its random generator, so neither may
    see the other's draws. A simulator's part of the contract; a real robot has no seed.
    """
    first, second = make_robot(seed), make_robot(seed)
    _require(first is not second, "make_robot(seed) must build a new robot on each call")
    try:
        for step in range(steps):
            readings = []
            for robot in (first, second):
                robot.drive(0.1, 0.5 if step < steps // 2 else -0.5)
                robot.sleep(dt_s)
                odom, scan, imu = robot.odometry(), robot.scan(), robot.imu()
                truth = robot.true_pose()
                readings.append((odom.pose, scan.ranges_m, (imu.yaw_rate_radps, imu.yaw_rad), truth))
            (odom_a, ranges_a, imu_a, truth_a), (odom_b, ranges_b, imu_b, truth_b) = readings
            when = f"after {step + 1} steps of {dt_s} s with seed {seed}"
            _require(np.array_equal(odom_a, odom_b), f"two robots with one seed disagree on odometry {when}: {odom_a} vs {odom_b}")
            _require(np.array_equal(ranges_a, ranges_b, equal_nan=True), f"two robots with one seed disagree on the scan {when}")
            _require(imu_a == imu_b, f"two robots with one seed disagree on the IMU {when}: {imu_a} vs {imu_b}")
            _require((truth_a is None) == (truth_b is None) and (truth_a is None or np.array_equal(truth_a, truth_b)), f"two robots with one seed disagree on the true pose {when}")
    finally:
        first.close()
        second.close()
