"""Waypoints, and a follower that visits them in turn with stop-and-scan (the report's section 3.2).

"Once it arrives at the goal position, it will stop and conduct a scan of the area for a
small moment. [...] When that's done, the robot will update the goal position for the
moveTo function and start driving again."  In code::

    from turtlelab.trajectory import WaypointFollower, square_waypoints

    follower = WaypointFollower(square_waypoints(1.0, robot.odometry().pose), labels="ABCD")
    trace = run(robot, follower, max_time_s=follower.max_time_s)
    follower.results          # per waypoint: reached?, arrival error, time taken
    trace.scans               # one kept scan per reached waypoint, labelled like it

The follower is a plain controller for :func:`turtlelab.run`: it never knows the backend.
Each waypoint is a leg: drive with ``move_to`` until within the tolerance, stop for
``pause_s`` (so that a whole LiDAR revolution is taken standing still), keep the scan,
go on. A leg that takes longer than ``timeout_s`` is given up with a "waypoint_timeout"
event, so a blocked robot never spins forever.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ._validate import nonnegative_float, points_array, pose_array, positive_float
from .control import Gains, move_to
from .errors import ConfigError, unknown_name_error
from .frames import robot_to_world
from .spec import LAB_LIMITS, Limits

__all__ = [
    "square_waypoints",
    "polyline_waypoints",
    "WaypointResult",
    "WaypointFollower",
    "follow",
    "format_results",
]


# ----- waypoint lists ---------------------------------------------------------------------------
def square_waypoints(side_m: float, start_pose_WR=(0.0, 0.0, 0.0), *, turn: str = "left") -> np.ndarray:
    """(4, 2) corners of a square of side ``side_m`` driven from ``start_pose_WR``, ending at the start.

    The first edge runs straight ahead of the start pose; ``turn`` ("left", counter-clockwise,
    as in the report's Figure 4, or "right") is the side the square lies on. In the start's
    robot frame the corners are (s, 0), (s, +-s), (0, +-s), (0, 0); they are mapped into the
    world with  p_W = R_z(theta) p_R + t_W.
    """
    side = positive_float("side_m", side_m)
    start = pose_array("start_pose_WR", start_pose_WR)
    if turn not in ("left", "right"):
        raise unknown_name_error("turn", turn, ("left", "right"))
    sign = 1.0 if turn == "left" else -1.0
    corners_R = np.array([[side, 0.0], [side, sign * side], [0.0, sign * side], [0.0, 0.0]])
    return robot_to_world(corners_R, start)


def polyline_waypoints(points_W, *, spacing_m: float | None = None) -> np.ndarray:
    """(n, 2) waypoints along a polyline through ``points_W`` (k, 2) in the world frame [m].

    Without ``spacing_m`` the waypoints are the vertices themselves. With it, each segment is
    cut into the fewest equal pieces no longer than ``spacing_m``, vertices kept: a dense path
    that ``move_to`` tracks closely instead of cutting corners between far-apart vertices.
    """
    points = points_array("points_W", points_W, min_points=1)
    if spacing_m is None:
        return points
    spacing = positive_float("spacing_m", spacing_m)
    dense = [points[:1]]
    for a, b in zip(points[:-1], points[1:]):
        pieces = max(1, math.ceil(float(np.hypot(*(b - a))) / spacing - 1e-9))
        fractions = np.arange(1, pieces + 1)[:, None] / pieces
        dense.append(a + fractions * (b - a))  # p = a + f (b - a), f = 1/n .. 1
    return np.concatenate(dense)


# ----- the follower -----------------------------------------------------------------------------
@dataclass(frozen=True)
class WaypointResult:
    """How one waypoint went.

    reached: arrived within the tolerance (False: given up after the timeout)
    started_s, ended_s: when the leg began and when it arrived or was given up [s]
    error_m: distance from the pose the controller used (odometry by default) to the goal
        at that moment [m]; below the tolerance when reached
    true_error_m: the same from the ground truth, NaN where none is known (a real robot)
    pose_WR, true_pose_WR: those poses (3,); true_pose_WR is None on a real robot
    """

    index: int
    label: str
    goal_W: np.ndarray
    reached: bool
    started_s: float
    ended_s: float
    error_m: float
    true_error_m: float
    pose_WR: np.ndarray
    true_pose_WR: np.ndarray | None

    @property
    def duration_s(self) -> float:
        """Time the leg took, from its start to arrival (or giving up) [s]."""
        return self.ended_s - self.started_s


_ON_TIMEOUT = ("next", "stop")


class WaypointFollower:
    """A controller for ``turtlelab.run`` that drives to each waypoint in turn, stopping and scanning.

    waypoints_W: (n, 2) goals in the world frame [m] (see square_waypoints, polyline_waypoints)
    gains, limits: passed to ``move_to`` (gains.tolerance_m is the arrival radius)
    labels: one name per waypoint (a sequence, or a string of one-letter names such as
        "ABCD"); default "1", "2", ...
    timeout_s: give a leg up after this long [s], with a "waypoint_timeout" event
    on_timeout: "next" (go on to the next waypoint) or "stop" (end the run)
    pause_s: stand still this long at each waypoint before keeping the scan [s]; the
        default 0.4 s holds two revolutions of the 5 Hz LDS-01, so the kept scan is taken
        standing still
    keep_scans: keep a scan at each reached waypoint (``obs.keep_scan(label)``)
    pose_of: the pose the controller steers by, ``pose_of(obs) -> (3,)``; default the
        odometry. It is called exactly once per control step, standing or driving, so an
        estimator that reads each new scan can be the pose source itself: a
        ``ScanMatchingSlam`` (``pose_of=slam``) or any filter's "pose now" function.

    Events noted in the trace: "waypoint_reached" and "waypoint_timeout", each with the
    index, label, goal and error. After the run, ``results`` has one WaypointResult per
    waypoint visited. A follower runs once; make a new one for another run.
    """

    def __init__(
        self,
        waypoints_W,
        gains: Gains = Gains(),
        limits: Limits = LAB_LIMITS,
        *,
        labels: Sequence[str] | None = None,
        timeout_s: float = 30.0,
        on_timeout: str = "next",
        pause_s: float = 0.4,
        keep_scans: bool = True,
        pose_of: Callable | None = None,
    ):
        self.waypoints_W = polyline_waypoints(waypoints_W)
        n = len(self.waypoints_W)
        move_to(self.waypoints_W[0], (0.0, 0.0, 0.0), gains, limits)  # checks gains and limits now
        self.gains = gains
        self.limits = limits
        self.labels = [str(i + 1) for i in range(n)] if labels is None else [str(label) for label in labels]
        if len(self.labels) != n:
            raise ConfigError(f"labels must name each of the {n} waypoints, got {len(self.labels)}: {self.labels!r}")
        self.timeout_s = positive_float("timeout_s", timeout_s)
        if on_timeout not in _ON_TIMEOUT:
            raise unknown_name_error("on_timeout", on_timeout, _ON_TIMEOUT)
        self.on_timeout = on_timeout
        self.pause_s = nonnegative_float("pause_s", pause_s)
        self.keep_scans = bool(keep_scans)
        if pose_of is not None and not callable(pose_of):
            raise ConfigError(f"pose_of must be a function of the observation, got {pose_of!r}")
        self.pose_of = pose_of if pose_of is not None else (lambda obs: obs.pose)

        self.results: list[WaypointResult] = []
        self.index = 0  # the waypoint being driven to
        self._leg_start_s: float | None = None
        self._pause_until_s: float | None = None  # set while standing at a reached waypoint

    # ----- what a run needs ----------------------------------------------------------------------
    @property
    def done(self) -> bool:
        """True once every waypoint has been reached or given up (or the run was stopped)."""
        return self.index >= len(self.waypoints_W)

    @property
    def all_reached(self) -> bool:
        return self.done and len(self.results) == len(self.waypoints_W) and all(r.reached for r in self.results)

    @property
    def max_time_s(self) -> float:
        """An upper bound on the whole run, for ``run(..., max_time_s=...)`` [s]."""
        return len(self.waypoints_W) * (self.timeout_s + self.pause_s) + 1.0

    def __call__(self, obs):
        """(v, w) for this step, or None when every waypoint is done."""
        if self.done:
            return None
        if self._leg_start_s is None:
            self._leg_start_s = obs.t_s
        pose = pose_array("pose_of(obs)", self.pose_of(obs))  # once per step, also while standing
        if self._pause_until_s is not None:
            if obs.t_s < self._pause_until_s - 1e-9:
                return 0.0, 0.0  # standing still while the LiDAR turns
            self._finish_pause(obs)
            if self.done:
                return None
        return self._drive(obs, pose)

    # ----- the legs ------------------------------------------------------------------------------
    def _drive(self, obs, pose):
        goal = self.waypoints_W[self.index]
        step = move_to(goal, pose, self.gains, self.limits)
        if step.arrived:
            self._record(obs, pose, step.distance_m, reached=True)
            self._pause_until_s = obs.t_s + self.pause_s
            if self.pause_s == 0.0:
                self._finish_pause(obs)
                return self._drive(obs, pose) if not self.done else None
            return 0.0, 0.0
        if obs.t_s - self._leg_start_s >= self.timeout_s - 1e-9:
            self._record(obs, pose, step.distance_m, reached=False)
            if self.on_timeout == "stop":
                self.index = len(self.waypoints_W)
                return None
            self._next_leg(obs)
            return self._drive(obs, pose) if not self.done else None
        return step.v_mps, step.w_radps

    def _record(self, obs, pose, error_m: float, *, reached: bool) -> None:
        goal = self.waypoints_W[self.index]
        label = self.labels[self.index]
        truth = obs.true_pose
        true_error = math.nan if truth is None else float(np.hypot(*(truth[:2] - goal)))
        self.results.append(
            WaypointResult(self.index, label, goal.copy(), reached, self._leg_start_s, obs.t_s, error_m, true_error, pose.copy(), truth)
        )
        if reached:
            obs.note("waypoint_reached", index=self.index, label=label, goal=goal.tolist(), error_m=error_m)
        else:
            obs.note(
                "waypoint_timeout",
                index=self.index,
                label=label,
                goal=goal.tolist(),
                error_m=error_m,
                timeout_s=self.timeout_s,
                message=f"gave up on waypoint {label} at {goal.tolist()} after {self.timeout_s:g} s, {error_m:.3f} m away",
            )

    def _finish_pause(self, obs) -> None:
        if self.keep_scans:
            obs.keep_scan(self.labels[self.index])
        self._next_leg(obs)

    def _next_leg(self, obs) -> None:
        self._pause_until_s = None
        self.index += 1
        self._leg_start_s = obs.t_s


def follow(robot, waypoints_W, *, dt_s: float = 0.1, **options):
    """Drive ``robot`` through ``waypoints_W`` with a WaypointFollower: returns (trace, results).

    ``options`` go to WaypointFollower (gains, limits, labels, timeout_s, pause_s, ...).
    """
    from .run import run

    follower = WaypointFollower(waypoints_W, **options)
    trace = run(robot, follower, dt_s=dt_s, max_time_s=follower.max_time_s)
    return trace, follower.results


def format_results(results: Sequence[WaypointResult]) -> str:
    """The per-waypoint results as a small text table (errors in mm, times in s)."""
    lines = [f"{'wp':>3} {'goal [m]':>14} {'reached':>8} {'time [s]':>9} {'error [mm]':>11} {'true error [mm]':>16}"]
    for r in results:
        goal = f"({r.goal_W[0]:.2f}, {r.goal_W[1]:.2f})"
        lines.append(
            f"{r.label:>3} {goal:>14} {str(r.reached):>8} {r.duration_s:9.1f} {1000 * r.error_m:11.1f} {1000 * r.true_error_m:16.1f}"
        )
    return "\n".join(lines)
