"""RosRobot: the robot contract over rosbridge, with a safety layer around every command.

What the layer does, each in one place below:

* **clamp and reject** - done once by :class:`turtlelab.Robot` (each wheel too; NaN/inf stop).
* **keep alive, then expire (deadman)** - a keeper thread re-publishes the active command
  every ``republish_period_s`` (10 Hz). A command lives ``deadman_s`` after the last
  ``drive()`` or the end of the last ``sleep()`` (a ``sleep()`` holds it, since the program
  is still in charge); then the keeper sends zero. A cell that ends with the robot driving,
  or a loop stuck somewhere else, stops the robot half a second later.
* **stale sensors** - no /odom for ``odom_timeout_s`` or no /scan for ``scan_timeout_s``
  stops the robot; ``drive()`` then raises :class:`SafetyStopError` and reading the stale
  sensor raises :class:`SensorTimeoutError` until fresh messages arrive.
* **disconnect** - the active command is dropped at once (rosbridge will not stop the robot
  for us); ``drive()`` raises until the link is back; after a reconnect zero goes out first
  and nothing queued before it is ever sent (see :mod:`turtlelab.robot.link`).
* **exit paths** - ``stop()``, leaving ``with`` (normally, by an exception or Ctrl-C),
  ``close()``, interpreter exit (atexit), SIGTERM and SIGHUP (:mod:`turtlelab.robot.exit_stops`,
  which then chains to the handler found before) all send zero.

What it cannot do: stop a robot whose process got SIGKILL, or whose laptop lost power or
Wi-Fi for good - a ROS 2 TurtleBot3 keeps its last command. Run the robot-side watchdog of
docs/real_robot.md.

Clock: ``time()`` is the robot's time since connect [s]: wall time on this computer
(``time.monotonic``), or, when the robot publishes ``/clock`` (a simulator: ROS's
``use_sim_time``), simulated time (:mod:`turtlelab.robot.clock`). Every duration above -
sleeps, the deadman, the keep-alive period, stale sensors - is counted in that time; a
``/clock`` silent for ``clock_timeout_s`` of wall time stops the robot like a stale sensor.
Readings are stamped with their arrival in that clock, since the robot's clock need not
agree with the laptop's.

Simulator only, asked for with ``ground_truth=True``: a robot that offers ``/sim/ground_truth``
reports its true pose (``true_pose()``) when the lab gave the map of the room (``world``), so
the labs' guarded judgements (``sim_world(robot)``) run over ROS too; its ``/sim/events`` (collisions) become
events, and a ``start`` is taken there on ``/sim/place`` as a student carries the robot to its mark.
"""

from __future__ import annotations

import atexit
import collections
import json
import logging
import math
import threading
import time
import weakref
from collections.abc import Callable

import numpy as np

from ..contract import Robot
from .clock import CLOCK_TOPIC, SimClock, WallClock
from ..errors import TurtlelabError
from ..frames import compose, inverse, wrap_angle
from ..readings import Imu, Odometry
from ..readings import Scan
from ..spec import LAB_LIMITS, LidarSpec, Limits
from . import exit_stops
from .link import RobotConnectionError
from ..ros.messages import MessageError, stamp_seconds, cmd_vel_message, imu_from_message, odometry_from_message, scan_from_message, yaw_quaternion
from ..ros.profiles import Profile, profile_from_types

__all__ = ["RosRobot", "SafetyStopError", "SensorTimeoutError", "TOPICS"]

LOGGER = logging.getLogger("turtlelab.robot")

# the Burger's topic names, the same on every profile
TOPICS = {"cmd_vel": "/cmd_vel", "odom": "/odom", "scan": "/scan", "imu": "/imu"}
# what only a simulator offers
SIM_TOPICS = {"truth": "/sim/ground_truth", "events": "/sim/events", "place": "/sim/place"}
# the IMU at most this often [ms of wall time]: only its latest yaw is read, and Noetic's 200 Hz is much JSON
IMU_THROTTLE_MS = 20


class SafetyStopError(TurtlelabError, RuntimeError):
    """The safety layer stopped the robot and refused a command (stale sensors, lost connection)."""


class SensorTimeoutError(TurtlelabError, TimeoutError):
    """A sensor reading was asked for, but its topic has been silent for too long."""


def _wait_for(condition: Callable[[], bool], timeout_s: float) -> bool:
    """Poll ``condition`` until it holds (True) or ``timeout_s`` of wall time pass (False)."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.005)
    return True


def _header_stamp_s(msg: dict) -> float | None:
    """The header stamp of a message [s of ROS time], or None if it has none readable."""
    try:
        return stamp_seconds(msg["header"]["stamp"])
    except (KeyError, TypeError, MessageError):
        return None


def _same_pose(a: np.ndarray, b: np.ndarray, tol_m: float = 1e-3, tol_rad: float = 1e-3) -> bool:
    return bool(np.hypot(a[0] - b[0], a[1] - b[1]) < tol_m and abs(wrap_angle(a[2] - b[2])) < tol_rad)


def _stop_at_exit(robot_ref: "weakref.ref[RosRobot]") -> None:
    robot = robot_ref()
    if robot is not None and not robot.closed:
        robot.close()


class RosRobot(Robot):
    """A TurtleBot3 behind rosbridge. Build it with ``turtlelab.connect("ros", ...)``.

    link: an opened-on-construction connection (``turtlelab.robot.link.RosbridgeLink``)
    profile: a :class:`Profile`, or None to detect it through rosapi
    start: pose [x, y, theta] the robot stands at in the lab's frame, or None to report raw /odom.
        With a start, odometry is  pose_W = start (+) (odom_0^-1 (+) odom),  odom_0 the
        first /odom after connecting, and IMU yaw is offset the same way.
    world: the map of the room (a :class:`turtlelab.World`), or None
    use_sim_time: None follows /clock when the robot advertises it (a simulator), True requires
        it, False keeps wall time whatever is offered
    clock_timeout_s: stop the robot when /clock (followed) is silent this long [s, wall time]
    ground_truth: follow a simulator's /sim/ground_truth and /sim/events (with ``world``; see above)
    lidar: the robot's LiDAR (a ``LidarSpec``) as the user says, or None (``robot.lidar``)
    """

    def __init__(
        self,
        link,
        *,
        profile: Profile | None = None,
        limits: Limits = LAB_LIMITS,
        start: np.ndarray | None = None,
        connect_timeout_s: float = 5.0,
        deadman_s: float = 0.5,
        republish_period_s: float = 0.1,
        odom_timeout_s: float = 0.5,
        scan_timeout_s: float = 1.0,
        world=None,
        use_sim_time: bool | None = None,
        clock_timeout_s: float = 0.5,
        ground_truth: bool = False,
        lidar: LidarSpec | None = None,
    ):
        super().__init__(limits)
        self.lidar = lidar
        self._link = link
        self._time: WallClock | SimClock = WallClock()
        self._clock = self._time.now_s
        self._clock_timeout_s = clock_timeout_s
        self.world = world
        self._deadman_s = deadman_s
        self._republish_period_s = republish_period_s
        self._timeouts_s = {"odom": odom_timeout_s, "scan": scan_timeout_s, "imu": max(odom_timeout_s, scan_timeout_s)}
        self._start = None if start is None else np.asarray(start, dtype=float)
        self._lock = threading.RLock()
        self._latest: dict[str, tuple[float, object]] = {}  # topic key -> (arrival clock, reading)
        self._bad_messages = {"odom": 0, "scan": 0, "imu": 0}
        self._anchor: tuple[np.ndarray, float] | None = None  # (pose_W_odom, imu yaw offset)
        self._active = (0.0, 0.0)
        self._renewed_at = 0.0
        self._sleeping = False
        self._ready = False
        self._stop_keeper = threading.Event()
        self._truth: np.ndarray | None = None  # the simulator's ground truth, when followed
        self._truths: collections.deque = collections.deque(maxlen=64)  # (ROS stamp [s], true pose), newest last
        self._odometry_read_stamp: float | None = None  # ROS stamp of the /odom last returned by odometry()
        self._follow_truth = False
        self._want_truth = ground_truth

        self._t0 = self._clock()
        link.on_connection = self._on_connection
        link.open(connect_timeout_s)
        try:
            self.profile = profile if profile is not None else profile_from_types(link.topic_type(TOPICS["cmd_vel"], connect_timeout_s))
            self._follow_clock(use_sim_time, connect_timeout_s)
            self._t0 = self._clock()
            self._subscribe()
            self._follow_simulator(connect_timeout_s)
            link.advertise(TOPICS["cmd_vel"], self.profile.cmd_vel_type)
            self._wait_for_sensors(connect_timeout_s)
        except BaseException:
            link.close()
            raise
        self._ready = True
        self._publish(0.0, 0.0)  # zero first: whatever was driving the robot before us stops
        self._keeper = threading.Thread(target=self._keep, name="turtlelab-cmd-keeper", daemon=True)
        self._keeper.start()
        self._atexit = lambda ref=weakref.ref(self): _stop_at_exit(ref)
        atexit.register(self._atexit)
        exit_stops.watch(self)  # SIGTERM and SIGHUP stop it too

    # ----- the contract ------------------------------------------------------------------------
    @property
    def url(self) -> str:
        return self._link.url

    def time(self) -> float:
        return self._clock() - self._t0

    @property
    def follows_sim_time(self) -> bool:
        """True when time is the robot's /clock (a simulator), False for wall time (a real robot)."""
        return self._time.follows_sim_time

    def true_pose(self) -> np.ndarray | None:
        """Simulator only: the ground-truth pose [x, y, theta] from /sim/ground_truth; None on a real robot.

        The truth of the instant of the odometry last read (the simulator stamps both alike), as
        on the simulator backend, where nothing moves between the two calls; else the latest.
        """
        if not self._follow_truth or self._truth is None:
            return None
        for stamp_s, pose in reversed(self._truths):
            if self._odometry_read_stamp is not None and abs(stamp_s - self._odometry_read_stamp) < 1e-6:
                return pose.copy()
        return self._truth.copy()

    def odometry(self) -> Odometry:
        odom = self._reading("odom")
        entry = self._latest["odom"]
        self._odometry_read_stamp = entry[2] if entry[1] is odom else None
        if self._start is None:
            return odom
        pose_W_odom, _ = self._anchor
        # pose_WR = pose_W_odom (+) pose_odom_R
        return Odometry(odom.stamp_s, compose(pose_W_odom, odom.pose), odom.v_mps, odom.w_radps)

    def imu(self) -> Imu:
        imu = self._reading("imu")
        if self._start is None:
            return imu
        _, yaw_offset = self._anchor
        return Imu(imu.stamp_s, wrap_angle(imu.yaw_rad + yaw_offset), imu.yaw_rate_radps)

    def scan(self) -> Scan:
        return self._reading("scan")

    def _send_command(self, v_mps: float, w_radps: float) -> None:
        moving = (v_mps, w_radps) != (0.0, 0.0)
        with self._lock:
            problem = self._safety_problem() if moving else None
            if problem is None:
                self._active = (v_mps, w_radps)
                self._renewed_at = self._clock()
        if problem is not None:
            self._halt(problem)
            raise SafetyStopError(f"robot stopped, command ({v_mps:.3f}, {w_radps:.3f}) refused: {problem}")
        self._publish(v_mps, w_radps)

    def _advance(self, dt_s: float) -> None:
        """Let ``dt_s`` of the robot's time pass; the active command is held (kept alive) while we sleep."""
        with self._lock:
            self._sleeping = True
        try:
            self._time.sleep(dt_s, timeout_s=self._clock_timeout_s)
        except TimeoutError as error:
            self._halt(str(error))
            raise SensorTimeoutError(f"sleep({dt_s:g}) on {self._link.url}: {error}") from None
        finally:
            with self._lock:
                self._sleeping = False
                self._renewed_at = self._clock()

    def _release(self) -> None:
        self._ready = False  # our own close is no lost connection
        self._stop_keeper.set()
        atexit.unregister(self._atexit)
        exit_stops.unwatch(self)
        if self._keeper.is_alive() and self._keeper is not threading.current_thread():
            self._keeper.join(timeout=1.0)
        self._link.close()

    # ----- diagnostics ---------------------------------------------------------------------------
    @property
    def bad_messages(self) -> dict[str, int]:
        """How many messages per topic were dropped because they were malformed."""
        return dict(self._bad_messages)

    def sensor_age_s(self, key: str) -> float:
        """Seconds since the last message on 'odom', 'scan' or 'imu' (inf if none yet)."""
        latest = self._latest.get(key)
        return math.inf if latest is None else self._clock() - latest[0]

    # ----- the clock and the simulator ------------------------------------------------------------
    def _offered(self, topic: str, timeout_s: float) -> bool:
        return bool(self._link.topic_type(topic, timeout_s))

    def _follow_clock(self, use_sim_time: bool | None, timeout_s: float) -> None:
        """Sim time when /clock is offered (use_sim_time None) or required (True); wall time otherwise."""
        if use_sim_time is False:
            return
        if not self._offered(CLOCK_TOPIC, timeout_s):
            if use_sim_time:
                raise RobotConnectionError(f"use_sim_time=True, but {self._link.url} publishes no {CLOCK_TOPIC} (a real robot never does)")
            return
        clock = SimClock()

        def on_clock(msg: dict) -> None:
            try:
                clock.on_message(msg)
            except (MessageError, TypeError, ValueError) as error:
                LOGGER.debug("dropped a malformed %s message: %s", CLOCK_TOPIC, error)

        self._link.subscribe(CLOCK_TOPIC, self.profile.type_name("rosgraph_msgs/Clock"), on_clock)
        deadline = time.monotonic() + timeout_s
        while not clock.started and time.monotonic() < deadline:
            time.sleep(0.005)
        if not clock.started:
            raise RobotConnectionError(f"{self._link.url} advertises {CLOCK_TOPIC}, but no valid message arrived within {timeout_s:g} s")
        self._time = clock
        self._clock = clock.now_s

    def _follow_simulator(self, timeout_s: float) -> None:
        """With a map (``world``) and a simulator offering its ground truth: follow it, its events, and take the start."""
        if not self._want_truth or self.world is None or not self._offered(SIM_TOPICS["truth"], timeout_s):
            return
        self._follow_truth = True

        def on_truth(msg: dict) -> None:
            try:
                pose = odometry_from_message(msg, 0.0).pose
                self._truths.append((_header_stamp_s(msg), pose))
                self._truth = pose
            except (MessageError, TurtlelabError, TypeError, ValueError) as error:
                LOGGER.debug("dropped a malformed %s message: %s", SIM_TOPICS["truth"], error)

        def on_event(msg: dict) -> None:
            try:
                record = json.loads(msg["data"])
                detail = {k: v for k, v in record.items() if k not in ("kind", "stamp_s")}
                self._record_event(str(record["kind"]), **detail)
            except (KeyError, TypeError, ValueError) as error:
                LOGGER.debug("dropped a malformed %s message: %s", SIM_TOPICS["events"], error)

        self._link.subscribe(SIM_TOPICS["truth"], self.profile.odom_type, on_truth)
        self._link.subscribe(SIM_TOPICS["events"], self.profile.type_name("std_msgs/String"), on_event)
        if self._start is None or not self._offered(SIM_TOPICS["place"], timeout_s):
            if not _wait_for(lambda: self._truth is not None, timeout_s):
                raise RobotConnectionError(f"{self._link.url} advertises {SIM_TOPICS['truth']}, but no valid message arrived within {timeout_s:g} s")
            return
        # the simulated robot is carried to the lab's start, as a student carries the real one to its mark
        x, y, theta = self._start
        self._link.advertise(SIM_TOPICS["place"], self.profile.type_name("geometry_msgs/Pose"))
        place = {"position": {"x": float(x), "y": float(y), "z": 0.0}, "orientation": yaw_quaternion(float(theta))}
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self._link.publish(SIM_TOPICS["place"], place, self._link.generation)
            if _wait_for(lambda: self._truth is not None and _same_pose(self._truth, self._start), min(0.2, timeout_s)):
                break
        else:
            raise RobotConnectionError(f"the simulator at {self._link.url} did not take the start {self._start.tolist()} within {timeout_s:g} s")
        self._latest.pop("odom", None)  # anchor odometry on an /odom sent after the robot stood there
        self._latest.pop("imu", None)

    # ----- sensors (roslibpy's loop thread) --------------------------------------------------------
    def _subscribe(self) -> None:
        converters = {
            "odom": (self.profile.odom_type, odometry_from_message),
            "imu": (self.profile.imu_type, imu_from_message),
            "scan": (self.profile.scan_type, scan_from_message),
        }
        for key, (type_name, convert) in converters.items():
            throttle = {"throttle_rate_ms": IMU_THROTTLE_MS} if key == "imu" else {}
            self._link.subscribe(TOPICS[key], type_name, self._make_callback(key, convert), **throttle)

    def _make_callback(self, key: str, convert) -> Callable[[dict], None]:
        def on_message(msg: dict) -> None:
            arrival = self._clock()
            try:
                reading = convert(msg, arrival - self._t0)
            except (MessageError, TurtlelabError, TypeError, ValueError) as error:
                self._bad_messages[key] += 1
                LOGGER.debug("dropped a malformed %s message: %s", TOPICS[key], error)
                return
            self._latest[key] = (arrival, reading, _header_stamp_s(msg))

        return on_message

    def _wait_for_sensors(self, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and len(self._latest) < 3:
            time.sleep(0.01)
        missing = [TOPICS[k] for k in ("odom", "scan", "imu") if k not in self._latest]
        if missing:
            raise RobotConnectionError(
                f"connected to {self._link.url}, but no valid message arrived on {', '.join(missing)} within "
                f"{timeout_s:g} s (dropped as malformed: {self._bad_messages}); is the robot's bringup running?"
            )
        if self._start is not None:
            odom0 = self._latest["odom"][1]
            imu0 = self._latest["imu"][1]
            # the robot stands at start now:  start = pose_W_odom (+) odom_0
            self._anchor = (compose(self._start, inverse(odom0.pose)), wrap_angle(self._start[2] - imu0.yaw_rad))

    def _reading(self, key: str):
        self._check_open()
        latest = self._latest.get(key)
        age = self.sensor_age_s(key)
        if latest is None or age > self._timeouts_s[key]:
            raise SensorTimeoutError(
                f"no {TOPICS[key]} message from {self._link.url} for {age:.2f} s (limit {self._timeouts_s[key]:g} s); "
                "is the robot's bringup still running and the Wi-Fi up?"
            )
        return latest[1]

    # ----- safety -----------------------------------------------------------------------------
    def _safety_problem(self) -> str | None:
        """Why the robot must not move now, or None."""
        if not self._link.connected:
            return f"the connection to {self._link.url} is lost"
        silent_s = self._time.silent_s()
        if silent_s > self._clock_timeout_s:
            return f"no {CLOCK_TOPIC} for {silent_s:.2f} s of wall time (limit {self._clock_timeout_s:g} s): the simulator is paused or gone"
        for key in ("odom", "scan"):
            age = self.sensor_age_s(key)
            if age > self._timeouts_s[key]:
                return f"no {TOPICS[key]} for {age:.2f} s (limit {self._timeouts_s[key]:g} s)"
        return None

    def _halt(self, reason: str, kind: str = "safety_stop") -> None:
        """Drop the active command, send zero, and record why."""
        with self._lock:
            self._active = (0.0, 0.0)
            self._last_command = (0.0, 0.0)
        self._publish(0.0, 0.0)
        self._record_event(kind, reason=reason)
        LOGGER.warning("turtlelab stopped the robot: %s", reason)

    def _keep(self) -> None:
        """The keeper thread: re-publish the active command at ~10 Hz, or stop it."""
        while True:
            self._time.wait(self._stop_keeper, self._republish_period_s)  # in the robot's time
            if self._stop_keeper.is_set():
                return
            try:
                self._tick()
            except Exception:  # the keeper must outlive any one bad tick
                LOGGER.exception("command keeper tick failed")

    def _tick(self) -> None:
        with self._lock:
            command = self._active
            if command == (0.0, 0.0):
                return
            problem = self._safety_problem()
            expired = not self._sleeping and self._clock() - self._renewed_at > self._deadman_s
        if problem is not None:
            self._halt(problem)
        elif expired:
            self._halt(f"no new command for {self._deadman_s:g} s (deadman)", kind="deadman")
        else:
            self._publish(*command)

    def _publish(self, v_mps: float, w_radps: float) -> bool:
        msg = cmd_vel_message(v_mps, w_radps, self.profile, stamp_s=time.time())
        return self._link.publish(TOPICS["cmd_vel"], msg, self._link.generation)

    def _on_connection(self, connected: bool) -> None:
        """roslibpy's loop thread: the link came up (again) or went down."""
        if not self._ready:
            return
        if connected:
            # zero first; the old command died with the old connection
            self._publish(0.0, 0.0)
            self._record_event("reconnected", url=self._link.url)
            return
        with self._lock:
            was = self._active
            self._active = (0.0, 0.0)
            self._last_command = (0.0, 0.0)
        self._record_event("disconnected", url=self._link.url, command=list(was))
        LOGGER.warning("lost the connection to %s; the command %s is dropped", self._link.url, was)
