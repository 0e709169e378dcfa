"""The control loop, and the trace it records.

``run(robot, controller)`` repeats the ROS idiom (read sensors, compute, command, wait) and
records everything the plots and checks need::

    trace = run(robot, lambda obs: move_to(goal, obs.odometry.pose)[:2], dt_s=0.1)

A controller takes an :class:`Observation` and returns ``(v, w)``, or None when it is
done. It can keep the current scan in the trace (``obs.keep_scan("corner 1")``) and note
events (``obs.note("arrived", goal="A")``).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._validate import positive_float
from .contract import Event, Robot
from .kinematics import unicycle_to_wheels
from .readings import Imu, Odometry, Scan
from .spec import Limits

__all__ = ["Observation", "KeptScan", "Trace", "run"]


@dataclass(frozen=True)
class KeptScan:
    """A scan kept in the trace, with the poses it was taken at."""

    label: str
    scan: Scan
    odometry_pose: np.ndarray
    true_pose: np.ndarray | None


class Trace:
    """What a run recorded, one row per control step.

    Arrays (n rows): ``t_s``, ``command`` (n, 2) as the controller asked, ``sent`` (n, 2)
    after clamping, ``wheels_mps`` (n, 2) left/right wheel speeds sent, ``odometry`` (n, 3),
    ``truth`` (n, 3; NaN where unknown), ``estimate`` (n, 3; NaN without an estimator).
    Also ``scans`` (kept scans) and ``events`` (collisions, arrivals, the end of the run).

    What the run was asked, for the plots and checks: ``limits`` (the robot's, as ``run``
    found them), ``start_W`` (3,) the pose the run started from (ground truth where known,
    else odometry), ``goal_W`` (2,) the goal when the run had one (None otherwise). All are
    saved and loaded with the arrays.
    """

    def __init__(self, world=None, *, limits: Limits | None = None, start_W=None, goal_W=None):
        self.world = world
        self.world_name = getattr(world, "name", None)
        self.limits = limits
        self.start_W = None if start_W is None else np.asarray(start_W, dtype=float)
        self.goal_W = None if goal_W is None else np.asarray(goal_W, dtype=float)
        self._rows: list[tuple] = []
        self.scans: list[KeptScan] = []
        self.events: list[Event] = []

    def record(self, t_s, command, sent, wheels, odometry_pose, true_pose, estimate) -> None:
        poses = _numbers(odometry_pose), _numbers(true_pose), _numbers(estimate)
        self._rows.append((t_s, *command, *sent, *wheels, *poses[0], *poses[1], *poses[2]))
        self.__dict__.pop("_table", None)

    @property
    def _matrix(self) -> np.ndarray:
        if "_table" not in self.__dict__:
            self.__dict__["_table"] = np.array(self._rows, dtype=float).reshape(-1, 16)
        return self.__dict__["_table"]

    def __len__(self) -> int:
        return len(self._rows)

    t_s = property(lambda self: self._matrix[:, 0])
    command = property(lambda self: self._matrix[:, 1:3])
    sent = property(lambda self: self._matrix[:, 3:5])
    wheels_mps = property(lambda self: self._matrix[:, 5:7])
    odometry = property(lambda self: self._matrix[:, 7:10])
    truth = property(lambda self: self._matrix[:, 10:13])
    estimate = property(lambda self: self._matrix[:, 13:16])

    def events_of(self, kind: str) -> list[Event]:
        return [e for e in self.events if e.kind == kind]

    @property
    def collided(self) -> bool:
        return bool(self.events_of("collision"))

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0]) if len(self) else 0.0

    def drift_m(self) -> np.ndarray:
        """(n,) distance between odometry and ground truth at each step [m] (NaN if no truth)."""
        return np.hypot(*(self.odometry[:, :2] - self.truth[:, :2]).T)

    def save(self, path: str | Path) -> None:
        """Save the arrays, the events, the world's name, the limits, start and goal to a .npz file (kept scans are not saved)."""
        meta = {
            "world": self.world_name,
            "events": [{"stamp_s": e.stamp_s, "kind": e.kind, "detail": e.detail} for e in self.events],
            "limits": None if self.limits is None else dataclasses.asdict(self.limits),
            "start_W": self.start_W,
            "goal_W": self.goal_W,
        }
        np.savez_compressed(path, table=self._matrix, meta=np.array(json.dumps(meta, default=_jsonable)))

    @classmethod
    def load(cls, path: str | Path) -> Trace:
        """A trace saved by ``save``; ``world_name`` names its world (pass the World to plots)."""
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            limits = meta.get("limits")
            trace = cls(limits=None if limits is None else Limits(**limits), start_W=meta.get("start_W"), goal_W=meta.get("goal_W"))
            trace._rows = [tuple(row) for row in data["table"]]
        trace.events = [Event(e["stamp_s"], e["kind"], e["detail"]) for e in meta["events"]]
        trace.world_name = meta["world"]
        return trace


def _numbers(pose):
    """A pose's numbers, an array's as floats (unpacking an array makes a numpy scalar of each, at several times the cost)."""
    return pose.tolist() if type(pose) is np.ndarray else pose


def _jsonable(value):
    """numpy values in event details, as plain JSON numbers and lists."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"event detail {value!r} cannot be saved")


class Observation:
    """What a controller sees at one step: time, odometry, the scan and the IMU (read on first use)."""

    def __init__(self, robot: Robot, trace: Trace, t_s: float, odometry: Odometry):
        self._robot = robot
        self._trace = trace
        self.t_s = t_s
        self.odometry = odometry
        self._scan: Scan | None = None
        self._imu: Imu | None = None

    @property
    def pose(self) -> np.ndarray:
        """The odometry pose [x, y, theta]."""
        return self.odometry.pose

    @property
    def true_pose(self) -> np.ndarray | None:
        """Simulator only: the ground-truth pose (3,) in the world frame; None on a real robot."""
        return self._robot.true_pose()

    @property
    def lidar(self):
        """The robot's LiDAR (a ``LidarSpec``), or None when the robot does not say which it is."""
        return self._robot.lidar

    @property
    def scan(self) -> Scan:
        if self._scan is None:
            self._scan = self._robot.scan()
        return self._scan

    @property
    def imu(self) -> Imu:
        """The IMU reading (read on first use)."""
        if self._imu is None:
            self._imu = self._robot.imu()
        return self._imu

    def keep_scan(self, label: str = "") -> Scan:
        """Keep the current scan in the trace, with the poses it was taken at."""
        truth = self._robot.true_pose()
        self._trace.scans.append(KeptScan(label, self.scan, self.odometry.pose, truth))
        return self.scan

    def note(self, kind: str, **detail) -> None:
        """Record an event in the trace at this step."""
        self._trace.events.append(Event(self.t_s, kind, detail))


Controller = Callable[[Observation], "tuple[float, float] | None"]
Estimator = Callable[[Observation, "tuple[float, float]"], np.ndarray]

_NAN3 = (math.nan, math.nan, math.nan)


def run(
    robot: Robot,
    controller: Controller,
    *,
    dt_s: float = 0.1,
    max_time_s: float = 60.0,
    estimator: Estimator | None = None,
    world=None,
    goal_W=None,
    stop_on_collision: bool = False,
) -> Trace:
    """Run ``controller`` on ``robot`` every ``dt_s`` until it returns None or ``max_time_s`` passes.

    The robot is stopped when the run ends, however it ends. ``estimator(obs, sent)``, if
    given, returns a pose estimate (3,) recorded each step; ``goal_W``, if given, is kept in
    the trace for its plots (the controller has its own copy). Ends with an event "done" or
    "timeout"; with ``stop_on_collision``, also at the first collision (the run has failed
    then, so a sweep need not push on to its timeout).
    """
    dt_s = positive_float("dt_s", dt_s)
    max_time_s = positive_float("max_time_s", max_time_s)
    truth = robot.true_pose()
    start_W = truth if truth is not None else robot.odometry().pose
    trace = Trace(world if world is not None else getattr(robot, "world", None), limits=robot.limits, start_W=start_W, goal_W=goal_W)
    half_track = robot.limits.half_track_m
    with robot:
        robot.pop_events()  # what happened before this run is not this run's
        t_end = robot.time() + max_time_s
        while True:
            t = robot.time()
            odometry = robot.odometry()
            obs = Observation(robot, trace, t, odometry)
            if t >= t_end - 1e-9:
                obs.note("timeout", max_time_s=max_time_s)
                break
            command = controller(obs)
            if command is None:
                obs.note("done")
                break
            v, w = command[0], command[1]
            sent = robot.drive(v, w)
            estimate = estimator(obs, sent) if estimator is not None else _NAN3
            truth = robot.true_pose()
            wheels = unicycle_to_wheels(*sent, half_track)
            trace.record(t, (v, w), sent, wheels, odometry.pose, _NAN3 if truth is None else truth, estimate)
            robot.sleep(dt_s)
            events = robot.pop_events()
            trace.events.extend(events)
            if stop_on_collision and any(e.kind == "collision" for e in events):
                break
    truth = robot.true_pose()
    trace.record(robot.time(), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), robot.odometry().pose, _NAN3 if truth is None else truth, _NAN3)
    return trace
