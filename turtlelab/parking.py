"""Autonomous parking in a tight three-sided box: the report's method, and a better one.

Both are controllers for ``turtlelab.run``: called with an Observation, they return
(v, w) or None when parked. Neither knows which backend it drives.

``ReportParker`` (the report's sections 3.2-4.2): a predefined path of waypoints along the
wall and into the box. At each step the scan offset (``turtlelab.offsets.scan_offset``) shifts
the point the robot steers to sideways, away from an obstacle in the search box; near the
goal, parking mode makes the shift smaller. The robot stops and scans at each waypoint.

``BayParker`` (ours): finds the bay in the scan (``turtlelab.bay.locate_bay``), plans a path
of straight segments to a pose in front of its entrance on a clearance grid built from the
scans (``turtlelab.gridplan``), keeping the footprint's turning circle clear of every
return, then drives in along the bay's centre line, steering on the bay pose measured in
every new scan, so odometry drift does not reach the final pose.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from ._validate import instance_of, nonnegative_float, pose_array, positive_float
from .bay import check_size, locate_bay
from .control import Gains, move_to
from .errors import ConfigError, unknown_name_error
from .frames import compose, interpolate_pose, relative_pose, wrap_angle
from .geometry import polyline_distance_m
from .gridplan import ClearanceGrid, NoPathError, plan_path
from .offsets import OFFSET_RULES, SearchBox, scan_offset
from .spec import BURGER, LAB_LIMITS, LDS01, LidarSpec, Limits, RobotSpec

__all__ = ["ReportParker", "BayParker", "report_path", "path_divergence_m"]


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
        self.segment = 0
        self.offsets: list[tuple[float, float, bool]] = []
        self._stop_until: float | None = None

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
        offset = scan_offset(obs.scan, self.box, parking_mode=parking_mode, rule=self.rule)
        self.offsets.append((obs.t_s, offset.offset_m, parking_mode))
        carrot_s = max(s, 0.0) + self.lookahead_m
        if last and carrot_s >= length:
            target = b  # the goal itself: the parking spot is not shifted
        else:
            # the point ahead on the path, shifted along the robot's y axis by the offset
            target = a + e * min(carrot_s, length) / length + offset.offset_m * _left(pose[2])
        step = move_to(target, pose, self.gains, self.limits)
        if last and step.arrived:
            return None
        return step.v_mps, step.w_radps


class BayParker:
    """Our parking method: find the bay in the scan, plan a safe approach, drive in on the scan.

    bay_guess_W: (3,) where the map says the bay is, in the odometry frame (it may be off
        by ``window_m`` / ``window_rad``; the scan decides)
    bay_size_m: (depth, width) of the bay's clear area [m]
    predock_gap_m: the gap between the robot's front and the bay entrance at the pose the
        approach path ends in, facing the bay
    margin_m: clearance kept beyond the footprint's turning circle on the approach
    cruise_mps, dock_mps: speeds on the approach and into the bay
    heading_tol_rad: the final turn in place stops within this of the bay heading

    Phases (recorded in ``phases`` as (t_s, name)): look, drive, align, dock, settle.
    """

    def __init__(
        self,
        bay_guess_W,
        bay_size_m,
        *,
        spec: RobotSpec = BURGER,
        lidar: LidarSpec = LDS01,
        limits: Limits = LAB_LIMITS,
        predock_gap_m: float = 0.20,
        margin_m: float = 0.03,
        cruise_mps: float = 0.14,
        dock_mps: float = 0.06,
        heading_tol_rad: float = 0.01,
        window_m: float = 0.10,
        window_rad: float = 0.15,
        cell_m: float = 0.025,
        fix_range_m: float = 1.2,
        map_range_m: float = 1.2,
        give_up_s: float = 10.0,
    ):
        self.bay_guess = pose_array("bay_guess_W", bay_guess_W)
        self.bay_size_m = check_size(bay_size_m)
        self.spec = instance_of("spec", spec, RobotSpec, "turtlelab.RobotSpec")
        self.lidar = instance_of("lidar", lidar, LidarSpec, "turtlelab.LidarSpec")
        self.limits = instance_of("limits", limits, Limits, "turtlelab.Limits")
        self.predock_gap_m = nonnegative_float("predock_gap_m", predock_gap_m)
        self.margin_m = nonnegative_float("margin_m", margin_m)
        self.cruise_mps = positive_float("cruise_mps", cruise_mps)
        self.dock_mps = positive_float("dock_mps", dock_mps)
        self.heading_tol_rad = positive_float("heading_tol_rad", heading_tol_rad)
        self.window_m = positive_float("window_m", window_m)
        self.window_rad = positive_float("window_rad", window_rad)
        self.cell_m = positive_float("cell_m", cell_m)
        self.fix_range_m = positive_float("fix_range_m", fix_range_m)
        self.map_range_m = positive_float("map_range_m", map_range_m)
        self.give_up_s = positive_float("give_up_s", give_up_s)
        self._blocked_since: float | None = None
        self.plan_error = ""  # why the last plan failed, if it did

        self.bay = self.bay_guess.copy()  # current estimate of the bay pose (odometry frame)
        self.fixes: list[tuple[float, np.ndarray]] = []  # (t_s, bay pose) from each scan fix
        self.path: np.ndarray | None = None
        self.phases: list[tuple[float, str]] = []
        self._points = np.zeros((0, 2))
        self._history: deque = deque(maxlen=64)  # (t_s, odometry pose)
        self._last_stamp = -math.inf
        self._vertex = 1
        self._phase = ""
        self._phase_t = 0.0
        self._planned_for: np.ndarray | None = None
        self._enter("look", 0.0)

    # ----- geometry ---------------------------------------------------------------------------
    @property
    def required_clearance_m(self) -> float:
        """Clearance kept on the approach: the footprint's bounding radius plus the margin [m]."""
        return self.spec.bounding_radius_m + self.margin_m

    def predock_pose(self) -> np.ndarray:
        """(3,) the pose in front of the bay entrance where the approach ends, facing the bay."""
        front = float(self.spec.footprint[:, 0].max())
        return compose(self.bay, [-(0.5 * self.bay_size_m[0] + self.predock_gap_m + front), 0.0, 0.0])

    # ----- perception --------------------------------------------------------------------------
    def _pose_at(self, stamp_s: float) -> np.ndarray:
        """Odometry pose at ``stamp_s``, interpolated in the recorded history."""
        return interpolate_pose([t for t, _ in self._history], [p for _, p in self._history], stamp_s)

    def _perceive(self, obs) -> bool:
        """Use a new scan, if there is one: add its points to the map, refine the bay. True if new."""
        scan = obs.scan
        if scan.stamp_s <= self._last_stamp:
            return False
        self._last_stamp = scan.stamp_s
        pose = self._pose_at(scan.stamp_s)
        points = scan.points_world(pose)
        near = np.hypot(*(points - pose[:2]).T) < self.map_range_m
        if abs(obs.odometry.w_radps) < 0.5 and near.any():
            merged = np.concatenate([self._points, points[near]])
            # one point per 2 cm cell keeps the map small
            cells = np.round(merged / 0.02).astype(np.int64)
            _, keep = np.unique(cells[:, 0] * 1_000_003 + cells[:, 1], return_index=True)
            self._points = merged[np.sort(keep)]
        distance = float(np.hypot(*(self.bay[:2] - pose[:2])))
        if distance < self.fix_range_m:
            # gate: a few sigma of the LiDAR's range noise at the bay's distance
            gate = max(0.02, 3.0 * float(self.lidar.range_sigma_m(distance)))
            first = not self.fixes
            fix = locate_bay(
                points,
                self.bay_guess if first else self.bay,
                self.bay_size_m,
                window_m=self.window_m if first else 0.05,
                window_rad=self.window_rad if first else 0.05,
                gate_m=gate,
                coarse=first,
            )
            if fix is not None and self._plausible(fix.pose):
                # blend the new fix in: nearer fixes are sharper, so they weigh more
                weight = 1.0 if first else float(np.clip(0.5 / max(distance, 0.25), 0.25, 1.0))
                delta = fix.pose - self.bay
                delta[2] = wrap_angle(delta[2])
                self.bay = self.bay + weight * delta
                self.bay[2] = wrap_angle(self.bay[2])
                self.fixes.append((obs.t_s, fix.pose.copy()))
        return True

    def _plausible(self, bay_pose) -> bool:
        """A fix is believed only within the search window around the map's bay."""
        d = relative_pose(self.bay_guess, bay_pose)
        return bool(np.hypot(d[0], d[1]) <= self.window_m + 0.02 and abs(d[2]) <= self.window_rad + 0.02)

    # ----- planning ----------------------------------------------------------------------------
    def _plan(self, pose) -> bool:
        """Plan from ``pose`` to the pre-dock pose on the map so far; False (and no path) if none."""
        goal = self.predock_pose()
        self._planned_for = goal
        self._vertex = 1
        corners = np.array([pose[:2], goal[:2]])
        lo = np.min(np.concatenate([self._points, corners]), axis=0) - 0.3
        hi = np.max(np.concatenate([self._points, corners]), axis=0) + 0.3
        grid = ClearanceGrid.from_points(self._points, (*lo, *hi), self.cell_m)
        # after a stop close to something the robot's own cell may lack the full clearance:
        # plan with what it has there, but never less than its turning circle plus 5 mm
        floor = self.spec.bounding_radius_m + 0.005
        required = max(floor, min(self.required_clearance_m, float(grid.clearance_at(pose[:2])[0]) - 1e-6))
        try:
            self.path = plan_path(grid, pose[:2], goal[:2], required)
        except NoPathError as error:
            self.path, self.plan_error = None, str(error)
        return self.path is not None

    # ----- control -----------------------------------------------------------------------------
    def _enter(self, phase: str, t_s: float) -> None:
        self._phase, self._phase_t = phase, t_s
        self.phases.append((t_s, phase))

    def _turn_to(self, heading_error_rad: float) -> tuple[float, float]:
        return 0.0, float(np.clip(3.0 * heading_error_rad, -self.limits.max_angular_radps, self.limits.max_angular_radps))

    def __call__(self, obs):
        pose = obs.pose
        self._history.append((obs.t_s, pose.copy()))
        fresh = self._perceive(obs)
        phase, elapsed = self._phase, obs.t_s - self._phase_t

        if phase == "look":  # stand still for two revolutions, then plan
            if elapsed < 2.0 * self.lidar.period_s + 1e-9:
                return 0.0, 0.0
            obs.keep_scan("look")
            self._enter("drive", obs.t_s)
            if not self._plan(pose):
                self._blocked_since = obs.t_s
            phase = "drive"

        if phase == "drive":
            goal = self.predock_pose()
            # replan on each new scan when the path is missing, every 2 s, or when the goal moved
            if fresh and (self.path is None or elapsed > 2.0 or np.hypot(*(goal[:2] - self._planned_for[:2])) > 0.03):
                self._phase_t = obs.t_s
                if not self._plan(pose):
                    self._blocked_since = obs.t_s if self._blocked_since is None else self._blocked_since
                else:
                    self._blocked_since = None
            if self.path is None:  # no safe path on the map so far: wait for the next scan
                if self._blocked_since is not None and obs.t_s - self._blocked_since > self.give_up_s:
                    obs.note("no path", waited_s=self.give_up_s, reason=self.plan_error)
                    return None
                return 0.0, 0.0
            target = self.path[self._vertex]
            last = self._vertex == len(self.path) - 1
            d = target - pose[:2]
            distance = float(np.hypot(*d))
            if distance < (0.01 if last else 0.03):
                if last:
                    self._enter("align", obs.t_s)
                    return 0.0, 0.0
                self._vertex += 1
                return 0.0, 0.0
            error = wrap_angle(math.atan2(d[1], d[0]) - pose[2])
            if abs(error) > 0.2:  # turn in place first: the footprint stays inside its circle
                return self._turn_to(error)
            v = min(self.cruise_mps, 0.8 * distance) * math.cos(error)
            return v, 3.0 * error

        if phase == "align":  # face the bay, then wait for a fresh fix from close by
            error = wrap_angle(self.bay[2] - pose[2])
            if abs(error) > self.heading_tol_rad:
                self._phase_t = obs.t_s
                return self._turn_to(error)
            if elapsed < 2.0 * self.lidar.period_s + 1e-9:
                return 0.0, 0.0
            obs.keep_scan("predock")
            self._enter("dock", obs.t_s)
            phase = "dock"

        if phase == "dock":
            # the robot in the bay frame B: x along the bay (0 at the parked pose), y sideways
            x_B, y_B, theta_B = relative_pose(self.bay, pose)
            remaining = -x_B
            if remaining < 0.003:
                self._enter("settle", obs.t_s)
                phase = "settle"
            else:
                # steer to the centre line: heading reference theta_ref = -atan(k_y y_B)
                theta_ref = -math.atan(10.0 * y_B)
                theta_ref = float(np.clip(theta_ref, -0.3, 0.3))
                v = float(np.clip(1.0 * remaining, 0.015, self.dock_mps))
                return v, 3.0 * wrap_angle(theta_ref - theta_B)

        if phase == "settle":  # final turn in place to the bay heading
            error = wrap_angle(self.bay[2] - pose[2])
            if abs(error) > self.heading_tol_rad:
                return self._turn_to(error)
            obs.keep_scan("parked")
            self._enter("done", obs.t_s)
            return None
        return None
