"""Autonomous parking in a tight three-sided box: the report's method, and a better one.

Both are controllers for ``turtlelab.run``: called with an Observation, they return
(v, w) or None when parked. Neither knows which backend it drives.

``ReportParker`` (the report's sections 3.2-4.2): a predefined path of waypoints along the
wall and into the box. At each step the scan offset (``turtlelab.offsets.scan_offset``) shifts
the point the robot steers to sideways, away from an obstacle in the search box; near the
goal, parking mode makes the shift smaller. The robot stops and scans at each waypoint.

``BayParker`` (ours, in ``turtlelab.bayparker``): finds the bay in the scan
(``turtlelab.bay.locate_bay``), plans a path of straight segments to a pose in front of its
entrance on a clearance grid built from the scans (``turtlelab.gridplan``), keeping the
footprint's turning circle clear of every return, then drives in along the bay's centre line,
steering on the bay pose measured in every new scan, so odometry drift does not reach the
final pose.
"""

from __future__ import annotations

import math

import numpy as np

from ._validate import instance_of, nonnegative_float, positive_float
from .bayparker import BayParker, BayParkerTuning
from .control import Gains, move_to
from .errors import ConfigError, unknown_name_error
from .geometry import polyline_distance_m
from .offsets import OFFSET_RULES, SearchBox, closest_point, offset_for
from .spec import LAB_LIMITS, Limits

__all__ = ["ReportParker", "BayParker", "BayParkerTuning", "report_path", "path_divergence_m"]


def report_path(start_W, bay_pose_W, *, approach_m: float = 0.45, turn_m: float = 0.45) -> np.ndarray:
    """The report's predefined path, (4, 2): along the wall, up to the box, straight in.

    start -> the point level with the start, ``turn_m`` before the approach point ->
    the approach point ``approach_m`` in front of the bay centre -> the bay centre.
    """
    start = np.asarray(start_W, dtype=float)[:2]
    bx, by, heading = np.asarray(bay_pose_W, dtype=float)
    approach = np.array([bx, by]) - approach_m * np.array([np.cos(heading), np.sin(heading)])
    turn = np.array([approach[0] - turn_m, start[1]])
    return np.array([start, turn, approach, [bx, by]])


def path_divergence_m(path_W, points_W) -> np.ndarray:
    """(n,) distance [m] from each point (n, 2) to the polyline ``path_W`` (k, 2): how far a
    driven path strayed from the planned one (``turtlelab.geometry.polyline_distance_m``)."""
    return polyline_distance_m(np.asarray(points_W, dtype=float).reshape(-1, 2), path_W)


def _left(theta: float) -> np.ndarray:
    """The robot's y axis in the world: R_z(theta) (0, 1)."""
    return np.array([-math.sin(theta), math.cos(theta)])


class ReportParker:
    """The report's parking method, as a controller for ``turtlelab.run``.

    path_W: (k, 2) waypoints in the odometry frame, the last one the parking goal
    box: the search box (th.x, th.y); rule: "constant" or "proportional" offsets
    parking_radius_m: parking mode within this distance of the goal
    lookahead_m: the robot steers to the point this far ahead of it on the path, shifted
        sideways by the scan offset; within ``lookahead_m`` of the goal it steers to the
        goal itself (the parking spot does not move)
    scan_stop_s: the stop at each waypoint, where the scan is kept in the trace
    shift_target: None (the offset of ``rule``), or your own shift, called at every step as
        ``shift_target(target_W, pose_WR, closest_R, parking_mode, box)`` -> (2,) the point to
        steer to, with the point ahead on the path, the pose, the closest return of the
        scan's 180 deg view in the robot frame (or None) and the search box (lab 06's
        exercise 6.1); ``rule`` is then not used

    ``offsets`` records (t_s, offset_m, parking_mode) at every step.
    """

    def __init__(
        self,
        path_W,
        *,
        box: SearchBox = SearchBox(),
        rule: str = "constant",
        parking_radius_m: float = 0.6,
        lookahead_m: float = 0.25,
        gains: Gains = Gains(k_x=0.8, k_theta=2.5, tolerance_m=0.02),
        scan_stop_s: float = 0.4,
        limits: Limits = LAB_LIMITS,
        shift_target=None,
    ):
        path = np.asarray(path_W, dtype=float)
        if path.ndim != 2 or path.shape[1] != 2 or len(path) < 2 or not np.all(np.isfinite(path)):
            raise ConfigError(f"path_W must be (k, 2) finite waypoints with k >= 2, got shape {path.shape}")
        if rule not in OFFSET_RULES:  # fail now, not in the middle of a run
            raise unknown_name_error("offset rule", rule, OFFSET_RULES)
        self.path = path
        self.box = instance_of("box", box, SearchBox, "turtlelab.SearchBox")
        self.rule = rule
        self.parking_radius_m = nonnegative_float("parking_radius_m", parking_radius_m)
        self.lookahead_m = positive_float("lookahead_m", lookahead_m)
        self.gains = instance_of("gains", gains, Gains, "turtlelab.Gains")
        self.scan_stop_s = nonnegative_float("scan_stop_s", scan_stop_s)
        self.limits = instance_of("limits", limits, Limits, "turtlelab.Limits")
        if shift_target is not None and not callable(shift_target):
            raise ConfigError(f"shift_target must be None or a function (target_W, pose_WR, closest_R, parking_mode, box) -> (2,), got {shift_target!r}")
        self.shift_target = shift_target
        self.segment = 0
        self.offsets: list[tuple[float, float, bool]] = []
        self._stop_until: float | None = None
        self._scan_seen = self._closest = None  # the last scan and its closest point in front (closest_point)

    @property
    def goal(self) -> np.ndarray:
        return self.path[-1]

    def __call__(self, obs):
        pose = obs.pose
        if self._stop_until is not None:  # stop and scan at a waypoint
            if obs.t_s < self._stop_until - 1e-9:
                return 0.0, 0.0
            self._stop_until = None
            obs.keep_scan(f"waypoint {self.segment}")
            self.segment += 1

        a, b = self.path[self.segment], self.path[self.segment + 1]
        last = self.segment == len(self.path) - 2
        e = b - a
        length = float(np.hypot(*e))
        # progress along the segment: s = (p - a).e / |e|
        s = float(np.dot(pose[:2] - a, e) / length)
        if not last and (s >= length - self.gains.tolerance_m or np.hypot(*(pose[:2] - b)) < 2 * self.gains.tolerance_m):
            self._stop_until = obs.t_s + self.scan_stop_s
            obs.note("waypoint", index=self.segment + 1)
            return 0.0, 0.0

        parking_mode = bool(np.hypot(*(pose[:2] - self.goal)) < self.parking_radius_m)
        scan = obs.scan
        if scan is not self._scan_seen:  # a new scan: a control period is often shorter than a revolution
            self._scan_seen, self._closest = scan, closest_point(scan)
        offset = offset_for(self._closest, self.box, parking_mode=parking_mode, rule=self.rule)  # scan_offset's answer
        carrot_s = max(s, 0.0) + self.lookahead_m
        ahead = a + e * min(carrot_s, length) / length  # the point ahead on the path
        if self.shift_target is None:
            offset_m = offset.offset_m
            shifted = ahead + offset_m * _left(pose[2])  # moved along the robot's y axis by the offset
        else:
            closest = None if offset.closest is None else offset.closest.point
            shifted = np.asarray(self.shift_target(ahead, pose, closest, parking_mode, self.box), dtype=float)
            offset_m = float(np.dot(shifted - ahead, _left(pose[2])))
        self.offsets.append((obs.t_s, offset_m, parking_mode))
        # within lookahead_m of the goal: the goal itself, the parking spot is not shifted
        target = b if last and carrot_s >= length else shifted
        step = move_to(target, pose, self.gains, self.limits)
        if last and step.arrived:
            return None
        return step.v_mps, step.w_radps
