"""``BayParker``: find the bay in the scan, plan a safe approach, drive in on the scan.

Four small parts, each a class a reader can test alone, and a state machine that uses them:

- ``turtlelab.frames.PoseHistory``: the odometry poses of the last steps, read back at a scan's stamp;
- ``PointMap``: the scan returns near the robot, one per 2 cm cell, each cell keeping its
  newest point and forgetting cells not seen again for ``map_memory_s`` (points placed by a
  drifting odometry fade instead of blocking the plan for good);
- ``BayFixes``: the bay fitted in a scan from each new view, once the robot has driven
  ``refit_m`` since the last fit (``turtlelab.bay.locate_bay``, all three walls seen, nothing
  inside), and fused: every fix is weighed by 1 / range^2 (the LiDAR's noise grows with
  range) and a fix that disagrees with the best-supported group of fixes is dropped;
- ``plan_approach``: a path of straight segments to a pose in front of the entrance on a
  clearance grid of the map's points (``turtlelab.gridplan``), keeping the footprint's
  turning circle clear; if that pose lacks room on the map, nearer and farther ones are tried.
  Every ``replan_period_s`` the path is kept if it still keeps that clearance on the grown map
  (``path_clear``), and planned again if not.

The driver steers with ``turtlelab.control.move_to`` everywhere. Two places hold its forward
speed back, and say so: on the approach the robot turns in place while the heading error is
large (the plan's clearance holds for the footprint's turning circle at a vertex, not for an
arc that cuts the corner), and in the bay the speed limit shrinks with the distance still to
go. Docking steers to a point ``dock_lookahead_m`` ahead on the bay's centre line, which is the
heading law theta_ref = -atan(y_B / lookahead) of a line follower.

The parked pose puts the *footprint's* centre at the bay's centre: the Burger's footprint runs
from 105 mm behind the axle to 41 mm ahead, so its centre is 32 mm behind the axle and the
axle parks 32 mm past the bay's centre.

Every way the parker gives up is an event in the trace that says why: "no fix" (the bay was
not found, even in the wide search at the pre-dock pose), "no path" (no safe approach on the
map for ``give_up_s``). It never docks without a fix.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field, fields
from enum import Enum

import numpy as np

from ._validate import instance_of, pose_array, positive_float
from .bay import check_size, locate_bay
from .control import Gains, move_to
from .errors import ConfigError
from .frames import PoseHistory, compose, relative_pose, wrap_angle
from .gridplan import ClearanceGrid, NoPathError, plan_path
from .spec import BURGER, LAB_LIMITS, LidarSpec, Limits, RobotSpec, given_lidar, modelled_lidar

__all__ = ["BayParker", "BayParkerTuning", "Phase", "PointMap", "BayFixes", "plan_approach", "approach_grid", "approach_clearance_m", "path_clear", "footprint_centre_R"]


@dataclass(frozen=True)
class BayParkerTuning:
    """Every number ``BayParker`` runs on, with its unit in its name."""

    # --- the point map and the bay fits
    map_range_m: float = 1.2  # returns nearer than this go into the point map
    map_cell_m: float = 0.02  # one point per cell of this size
    map_memory_s: float = 8.0  # a cell not seen again for this long is forgotten
    map_max_turn_radps: float = 0.5  # no points are added while turning faster (the scan smears)
    map_period_s: float = 0.4  # the map takes a scan this often (every other of the LDS-01's)
    fix_range_m: float = 1.0  # the bay is fitted only from nearer than this
    fix_gate_min_m: float = 0.02  # the fit's inlier gate: 3 sigma of the LiDAR's noise, at least this
    search_window_m: float = 0.18  # until the fixes agree: the bay within +- this of the map's
    search_window_rad: float = 0.20
    wide_window_m: float = 0.30  # the search at the pre-dock pose when no fix came on the way
    wide_window_rad: float = 0.35
    wide_search_scans: int = 5  # scans of the wide search before "no fix"
    track_window_m: float = 0.04  # once the fixes agree: refined from the estimate, points within this of its walls
    track_window_rad: float = 0.05
    fix_agree_m: float = 0.03  # fixes farther apart than this (or the angle) disagree
    fix_agree_rad: float = 0.06
    fixes_kept: int = 12  # the latest fixes fused
    fixes_to_dock: int = 3  # agreeing fixes needed before docking
    refit_m: float = 0.05  # the bay is fitted again once the robot has moved this far (a new view)
    fix_near_range_m: float = 0.3  # fixes nearer than this weigh as if from this range
    # --- planning
    cell_m: float = 0.025  # clearance grid
    margin_m: float = 0.03  # clearance beyond the footprint's turning circle on the approach
    min_margin_m: float = 0.005  # where the robot stands, never plan with less than this
    grid_pad_m: float = 0.3  # the grid reaches this far beyond the map's points
    # robot front to entrance, the first that has room on the map; the far ones are viewpoints:
    # from straight in front, all three walls show and the fixes can correct the map
    predock_gaps_m: tuple[float, ...] = (0.20, 0.15, 0.26, 0.10, 0.40, 0.60)
    replan_period_s: float = 2.0  # the path is checked against the grown map this often
    replan_goal_shift_m: float = 0.02  # replan when the pre-dock pose moved this much
    give_up_s: float = 15.0  # no safe path on the map for this long: "no path"
    # --- driving
    look_revolutions: int = 2  # scans taken standing still at the start and in front of the bay
    cruise_mps: float = 0.14
    approach_gains: Gains = field(default_factory=lambda: Gains(k_x=0.8, k_theta=3.0, tolerance_m=0.03))
    predock_tolerance_m: float = 0.01  # the last vertex is reached within this
    turn_in_place_rad: float = 0.2  # heading errors beyond this are turned in place
    turn_gain_per_s: float = 3.0  # w = k e when turning in place
    heading_tol_rad: float = 0.01  # turns in place end within this
    realign_m: float = 0.02  # in front of the bay, a pre-dock pose moved this much is driven to again
    # --- docking
    dock_mps: float = 0.06
    dock_min_mps: float = 0.015  # never creep slower than this
    dock_speed_gain_per_s: float = 1.0  # v limit = k * remaining
    dock_lookahead_m: float = 0.10  # steer to the centre line this far ahead
    dock_heading_gain_per_s: float = 3.0
    parked_tolerance_m: float = 0.003  # docking ends this close to the parked pose, along the bay

    def __post_init__(self):
        # every number is > 0 (a count an integer >= 1), so a typo fails here and not mid-run
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, Gains):
                continue
            if f.name == "predock_gaps_m":
                if not (isinstance(value, tuple) and value and all(positive_float(f"{f.name}[{i}]", v) for i, v in enumerate(value))):
                    raise ConfigError(f"predock_gaps_m must be a non-empty tuple of gaps > 0 [m], got {value!r}")
            elif isinstance(f.default, int):
                if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
                    raise ConfigError(f"{f.name} must be an integer >= 1, got {value!r}")
            else:
                object.__setattr__(self, f.name, positive_float(f.name, value))


class Phase(Enum):
    """The parker's states, in the order a park goes through them."""

    LOOK = "look"  # stand still for a few scans, then plan
    DRIVE = "drive"  # follow the planned path to the pre-dock pose, replanning when the map closes in on it
    ALIGN = "align"  # face the bay, collect agreeing fixes from close by
    SEARCH = "search"  # no fix yet in front of the bay: look again with a wider window
    DOCK = "dock"  # drive in along the bay's centre line, on the latest fix
    SETTLE = "settle"  # a last turn in place to the bay's heading
    DONE = "done"
    FAILED = "failed"  # gave up, with an event that says why


def footprint_centre_R(spec: RobotSpec) -> np.ndarray:
    """(2,) centre of the footprint's bounding box in the robot frame [m]: (-0.032, 0) for the Burger."""
    f = spec.footprint
    return 0.5 * (f.min(axis=0) + f.max(axis=0))


class PointMap:
    """Scan returns in the odometry frame, one per ``cell_m`` cell; a cell keeps its newest point
    and is forgotten when not seen again for ``memory_s``.

    ``add`` only keeps each scan's points; the map is merged when ``points`` is read (the
    planner reads it every few seconds, the scans come five times a second): the scans of
    the last ``memory_s``, newest first, one point per cell, the first of each cell's.
    """

    def __init__(self, cell_m: float = 0.02, memory_s: float = 8.0):
        self.cell_m, self.memory_s = cell_m, memory_s
        self._scans: deque[tuple[float, np.ndarray]] = deque()  # (t_s, points (n, 2)), oldest first
        self._merged: np.ndarray | None = np.zeros((0, 2))

    def add(self, points_W, t_s: float) -> None:
        self._scans.append((t_s, np.asarray(points_W, dtype=float).reshape(-1, 2)))
        while self._scans[0][0] < t_s - self.memory_s:
            self._scans.popleft()
        self._merged = None

    @property
    def points(self) -> np.ndarray:
        """(n, 2) the newest point of each cell seen in the last ``memory_s``, in the order of their cells."""
        if self._merged is None:
            points = np.concatenate([p for _, p in reversed(self._scans)])
            cells = np.floor(points / self.cell_m).astype(np.int64)
            # np.unique keeps each cell's first point: the newest
            _, first = np.unique((cells[:, 0] << 32) + cells[:, 1], return_index=True)
            self._merged = points[first]
        return self._merged


class BayFixes:
    """The bay's pose fused from fits in successive scans.

    guess_W: where the map says the bay is. ``estimate`` is the weighted mean of the largest
    group among the latest ``fixes_kept`` fixes that agree with each other (within
    ``fix_agree_m`` / ``fix_agree_rad``); a fix outside that group is dropped. A fix from range r weighs 1 / max(r, near)^2. One fix
    alone does not move the estimate from the map's bay: it takes two that agree.
    """

    def __init__(self, guess_W, size_m, tuning: BayParkerTuning, lidar: LidarSpec):
        self.guess = pose_array("bay_guess_W", guess_W)
        self.bay_size_m = size_m
        self.tuning, self.lidar = tuning, lidar
        self.estimate = self.guess.copy()
        self._recent, self._recent_weights = np.zeros((0, 3)), np.zeros(0)  # the latest fixes and their weights
        self.poses = np.zeros((0, 3))  # those of them that agree: the estimate's (k, 3)
        self.weights = np.zeros(0)
        self.dropped = 0  # fixes left out of the estimate when they came: they disagreed with the others
        self.history: list[tuple[float, np.ndarray]] = []  # (t_s, pose) of every fix taken

    @property
    def agreeing(self) -> int:
        """How many kept fixes support the estimate."""
        return len(self.poses)

    def fit(self, points_W, range_m: float, *, wide: bool = False):
        """Fit the bay in one scan's points (n, 2) seen from ``range_m``; the fix or None."""
        tu = self.tuning
        gate = max(tu.fix_gate_min_m, 3.0 * float(self.lidar.range_sigma_m(range_m)))
        fix = None
        if self.agreeing >= 2 and not wide:  # track: refine the estimate
            fix = locate_bay(points_W, self.estimate, self.bay_size_m, window_m=tu.track_window_m, window_rad=tu.track_window_rad, gate_m=gate, coarse=False, both_sides=True)
        window_m, window_rad = (tu.wide_window_m, tu.wide_window_rad) if wide else (tu.search_window_m, tu.search_window_rad)
        if fix is None:  # search around the map's bay
            fix = locate_bay(points_W, self.guess, self.bay_size_m, window_m=window_m, window_rad=window_rad, gate_m=gate, both_sides=True)
        if fix is not None:  # the refinement may wander off: a fit outside the window is no fix
            off = relative_pose(self.guess, fix.pose)
            if np.hypot(off[0], off[1]) > math.sqrt(2.0) * window_m + gate or abs(off[2]) > window_rad + 0.05:
                return None
        return fix

    def forget(self) -> None:
        """Drop every fix: the estimate goes back to the map's bay."""
        self._recent, self._recent_weights = np.zeros((0, 3)), np.zeros(0)
        self.poses, self.weights = np.zeros((0, 3)), np.zeros(0)
        self.estimate = self.guess.copy()

    def add(self, t_s: float, pose, range_m: float) -> None:
        """Add a fix taken from ``range_m`` and fuse the latest ``fixes_kept``."""
        tu = self.tuning
        self.history.append((t_s, pose.copy()))
        # the latest fixes, agreeing or not: a group that formed early can be outvoted by a later one
        poses = self._recent = np.vstack([self._recent, pose])[-tu.fixes_kept :]
        weights = self._recent_weights = np.append(self._recent_weights, 1.0 / max(range_m, tu.fix_near_range_m) ** 2)[-tu.fixes_kept :]
        # agree[i, j]: fixes i and j within the agreement bounds of each other
        d_xy = np.hypot(*(poses[:, None, :2] - poses[None, :, :2]).transpose(2, 0, 1))
        d_theta = np.abs(wrap_angle(poses[:, None, 2] - poses[None, :, 2]))
        agree = (d_xy <= tu.fix_agree_m) & (d_theta <= tu.fix_agree_rad)
        support = agree.astype(float) @ weights
        group = agree[int(np.argmax(support))]
        self.dropped += int(not group[-1])
        self.poses, self.weights = poses[group], weights[group]
        if len(self.poses) < 2:
            return
        w = self.weights / self.weights.sum()
        # the weighted mean; the heading as the mean of its offsets from one member (no wrap-around)
        theta = self.poses[0, 2] + float(w @ wrap_angle(self.poses[:, 2] - self.poses[0, 2]))
        self.estimate = np.array([*(w @ self.poses[:, :2]), wrap_angle(theta)])


def approach_grid(points_W, pose_WR, goal_WR, spec: RobotSpec, tuning: BayParkerTuning) -> tuple[ClearanceGrid, float]:
    """(the clearance grid of the points and the robot's and goal's surroundings, the clearance an
    approach keeps [m]: ``approach_clearance_m``). The grid reaches ``grid_pad_m`` beyond them all."""
    extent = np.concatenate([points_W, [pose_WR[:2], goal_WR[:2]]])
    lo, hi = extent.min(axis=0) - tuning.grid_pad_m, extent.max(axis=0) + tuning.grid_pad_m
    grid = ClearanceGrid.from_points(points_W, (*lo, *hi), tuning.cell_m)
    return grid, approach_clearance_m(grid, pose_WR, spec, tuning)


def approach_clearance_m(grid: ClearanceGrid, pose_WR, spec: RobotSpec, tuning: BayParkerTuning) -> float:
    """The clearance an approach from ``pose_WR`` keeps [m]: the footprint's turning circle plus
    ``margin_m``; where the robot stands after a stop close to something it may lack that, so it
    takes what the robot has there, never less than the turning circle plus ``min_margin_m``."""
    floor = spec.bounding_radius_m + tuning.min_margin_m
    here = float(grid.clearance_at(pose_WR[:2])[0]) - 1e-6
    return max(floor, min(spec.bounding_radius_m + tuning.margin_m, here))


def plan_approach(points_W, pose_WR, goal_WR, spec: RobotSpec, tuning: BayParkerTuning) -> np.ndarray:
    """(k, 2) a path of straight segments from ``pose_WR`` to ``goal_WR`` keeping the clearance of
    ``approach_grid`` on the points' grid. Raises NoPathError."""
    grid, required_m = approach_grid(points_W, pose_WR, goal_WR, spec, tuning)
    return plan_path(grid, pose_WR[:2], goal_WR[:2], required_m)


def path_clear(points_W, pose_WR, path_W, spec: RobotSpec, tuning: BayParkerTuning) -> bool:
    """True when the path (k, 2) from ``pose_WR`` on to its end keeps the clearance a new plan would
    (``approach_clearance_m``): the map has not closed in on it.

    Only points within that clearance of the path can block it, so the grid covers the path's
    bounding box and the full clearance beyond (plus two cells), not the whole map.
    """
    ahead = np.vstack([pose_WR[:2], path_W])  # the segments still to drive
    reach_m = spec.bounding_radius_m + tuning.margin_m + 2.0 * tuning.cell_m
    lo, hi = ahead.min(axis=0) - reach_m, ahead.max(axis=0) + reach_m
    grid = ClearanceGrid.from_points(points_W, (*lo, *hi), tuning.cell_m)
    required_m = approach_clearance_m(grid, pose_WR, spec, tuning)
    return bool(np.all(grid.segments_clear(ahead[:-1], ahead[1:], required_m)))


_NEXT = object()  # a phase handed over to the next one within the same step


class BayParker:
    """Our parking method, as a controller for ``turtlelab.run``.

    bay_guess_W: (3,) where the map says the bay is, in the odometry frame (it may be off; the
        scan decides: the first fits search +-``search_window_m`` of it, a last search in front
        of the bay +-``wide_window_m``)
    bay_size_m: (depth, width) of the bay's clear area [m]
    lidar: the LiDAR whose noise model gates the bay fits and whose revolutions it waits for;
        None (the default): the robot's (``obs.lidar`` at the first step), the LDS-01 if the
        robot does not say which it carries
    tuning: the numbers it runs on (``BayParkerTuning``)

    ``phases`` records (t_s, name) of each phase entered (``Phase``); ``fixes`` the bay fits
    and their fusion; ``path`` the last plan; ``bay`` the bay's estimated pose.
    """

    def __init__(
        self,
        bay_guess_W,
        bay_size_m,
        *,
        spec: RobotSpec = BURGER,
        lidar: LidarSpec | None = None,
        limits: Limits = LAB_LIMITS,
        tuning: BayParkerTuning = BayParkerTuning(),
    ):
        self.bay_guess = pose_array("bay_guess_W", bay_guess_W)
        self.bay_size_m = check_size(bay_size_m)
        self.spec = instance_of("spec", spec, RobotSpec, "turtlelab.RobotSpec")
        self._lidar_given = given_lidar(lidar)
        self.lidar = modelled_lidar(self._lidar_given)
        self.limits = instance_of("limits", limits, Limits, "turtlelab.Limits")
        self.tuning = instance_of("tuning", tuning, BayParkerTuning, "turtlelab.parking.BayParkerTuning")
        tu = self.tuning
        self.odometry_history = PoseHistory(maxlen=64)  # to place each scan at its stamp
        self.map = PointMap(tu.map_cell_m, tu.map_memory_s)
        self.fixes = BayFixes(self.bay_guess, self.bay_size_m, tu, self.lidar)
        self.path: np.ndarray | None = None
        self.plan_error = ""  # why the last plan failed, if it did
        self.phases: list[tuple[float, str]] = []
        self._cruise = Limits(min(tu.cruise_mps, limits.max_linear_mps), limits.max_angular_radps, limits.half_track_m)
        # the axle's parked pose in the bay frame: the footprint's centre on the bay's centre
        self._parked_B = np.array([-footprint_centre_R(self.spec)[0], 0.0, 0.0])
        self._front_m = float(self.spec.footprint[:, 0].max())
        self._last_stamp = -math.inf
        self._mapped_s = -math.inf  # when the map last took a scan
        self._fitted_at_W: np.ndarray | None = None  # (2,) where the robot stood at the last fit
        self._vertex = 1
        self._goal_gap_m = tu.predock_gaps_m[0]
        self._planned_for: np.ndarray | None = None
        self._planned_at = -math.inf
        self._blocked_since: float | None = None
        self._phase_t = 0.0
        self._searched = 0
        self._viewed = False
        self._phase = Phase.LOOK
        self._enter(Phase.LOOK, 0.0)
        self._handlers = {
            Phase.LOOK: self._look,
            Phase.DRIVE: self._drive,
            Phase.ALIGN: self._align,
            Phase.SEARCH: self._search,
            Phase.DOCK: self._dock,
            Phase.SETTLE: self._settle,
        }

    # ----- where to go -----------------------------------------------------------------------
    @property
    def bay(self) -> np.ndarray:
        """(3,) the bay's pose as estimated so far (the map's until a fix)."""
        return self.fixes.estimate

    def parked_pose(self) -> np.ndarray:
        """(3,) the axle's pose when the footprint's centre stands on the bay's centre."""
        return compose(self.bay, self._parked_B)

    def predock_pose(self, gap_m: float | None = None) -> np.ndarray:
        """(3,) facing the bay with the robot's front ``gap_m`` before the entrance."""
        gap_m = self._goal_gap_m if gap_m is None else gap_m
        return compose(self.bay, [-(0.5 * self.bay_size_m[0] + gap_m + self._front_m), 0.0, 0.0])

    @property
    def required_clearance_m(self) -> float:
        """Clearance kept on the approach: the footprint's bounding radius plus the margin [m]."""
        return self.spec.bounding_radius_m + self.tuning.margin_m

    # ----- perception ------------------------------------------------------------------------
    def _perceive(self, obs, *, wide: bool = False) -> bool:
        """Use a new scan, if there is one: add its points to the map, fit the bay. True if new.

        A scan is read only when something uses it: the map, which plans the approach (every
        ``map_period_s``; not in the bay, and not while turning fast: the scan smears), or a fit
        that is due.
        """
        tu = self.tuning
        mapping = (
            self._phase is not Phase.DOCK
            and abs(obs.odometry.w_radps) < tu.map_max_turn_radps
            and obs.t_s - self._mapped_s >= tu.map_period_s - 1e-9
        )
        # a fit can change something only from a new view (the robot moved refit_m since the
        # last one: odometry drifts with the distance driven), or standing in front of the bay
        # while fewer fixes agree than docking needs (each scan's noise is new there)
        short = self._phase in (Phase.ALIGN, Phase.SEARCH) and self.fixes.agreeing < tu.fixes_to_dock
        if not (mapping or short or self._moved_since_fit_m(obs.pose) >= tu.refit_m):
            return False
        scan = obs.scan
        if scan.stamp_s <= self._last_stamp:
            return False
        self._last_stamp = scan.stamp_s
        pose = self.odometry_history.at(scan.stamp_s)
        points = scan.points_world(pose)
        if not len(points):
            return True
        near = np.hypot(points[:, 0] - pose[0], points[:, 1] - pose[1]) < tu.map_range_m
        if mapping and near.any():
            self.map.add(points[near], obs.t_s)
            self._mapped_s = obs.t_s
        range_m = float(np.hypot(*(self.bay[:2] - pose[:2])))
        if (range_m < tu.fix_range_m or wide) and (self._moved_since_fit_m(pose) >= tu.refit_m or short):
            self._fitted_at_W = pose[:2].copy()
            fix = self.fixes.fit(points, range_m, wide=wide)
            if fix is not None:
                self.fixes.add(obs.t_s, fix.pose, range_m)
        return True

    def _moved_since_fit_m(self, pose_WR) -> float:
        """How far [m] ``pose_WR`` is from where the robot stood at the last fit (inf before the first)."""
        return math.inf if self._fitted_at_W is None else float(np.hypot(*(pose_WR[:2] - self._fitted_at_W)))

    # ----- planning --------------------------------------------------------------------------
    def _plan(self, pose, t_s: float) -> bool:
        """Plan to the first pre-dock pose that has room on the map; False (no path) if none."""
        self._planned_at, self._vertex = t_s, 1
        self.path = None
        for gap_m in self.tuning.predock_gaps_m:
            goal = self.predock_pose(gap_m)
            try:
                self.path = plan_approach(self.map.points, pose, goal, self.spec, self.tuning)
            except NoPathError as error:
                self.plan_error = str(error)
                continue
            self._goal_gap_m, self._planned_for = gap_m, goal
            self._blocked_since = None
            return True
        if self.fixes.agreeing and "the goal" in self.plan_error:
            # no pre-dock pose of this bay has room: the fixes found something else; start again from the map
            self.fixes.forget()
            self.fixes.dropped += 1
        self._blocked_since = t_s if self._blocked_since is None else self._blocked_since
        return False

    # ----- driving ---------------------------------------------------------------------------
    def _enter(self, phase: Phase, t_s: float) -> None:
        self._phase, self._phase_t = phase, t_s
        self.phases.append((t_s, phase.value))

    def _fail(self, obs, kind: str, **detail):
        obs.note(kind, **detail)
        self._enter(Phase.FAILED, obs.t_s)
        return None

    def _turn_to(self, heading_rad: float, pose) -> tuple[float, float]:
        """Turn in place toward ``heading_rad``: w = k wrap(heading - theta), clamped."""
        error = wrap_angle(heading_rad - pose[2])
        return self.limits.clamp(0.0, self.tuning.turn_gain_per_s * error)

    def _look(self, obs, fresh):
        if obs.t_s - self._phase_t < self.tuning.look_revolutions * self.lidar.longest_period_s - 1e-9:
            return 0.0, 0.0
        obs.keep_scan("look")
        self._enter(Phase.DRIVE, obs.t_s)
        self._plan(obs.pose, obs.t_s)
        return _NEXT

    def _drive(self, obs, fresh):
        tu, pose = self.tuning, obs.pose
        if fresh:
            goal = self.predock_pose()
            moved = self._planned_for is None or np.hypot(*(goal[:2] - self._planned_for[:2])) > tu.replan_goal_shift_m
            if self.path is None or moved:
                self._plan(pose, obs.t_s)
            elif obs.t_s - self._planned_at > tu.replan_period_s:
                # the map grew: keep the path while it stays clear, unless a nearer pre-dock pose may have room now
                preferred = self._goal_gap_m == tu.predock_gaps_m[0]
                if preferred and path_clear(self.map.points, pose, self.path[self._vertex :], self.spec, tu):
                    self._planned_at = obs.t_s
                else:
                    self._plan(pose, obs.t_s)
        if self.path is None:  # no safe path on the map so far: stand, look, try again on the next scan
            if obs.t_s - self._blocked_since > tu.give_up_s:
                return self._fail(obs, "no path", waited_s=tu.give_up_s, reason=self.plan_error)
            return 0.0, 0.0
        last = self._vertex == len(self.path) - 1
        gains = tu.approach_gains
        if last:
            gains = Gains(gains.k_x, gains.k_theta, tu.predock_tolerance_m)
        step = move_to(self.path[self._vertex], pose, gains, self._cruise)
        if step.arrived:
            if last:
                self._enter(Phase.ALIGN, obs.t_s)
                return 0.0, 0.0
            self._vertex += 1
            return 0.0, 0.0
        if abs(step.heading_error_rad) > tu.turn_in_place_rad:
            return 0.0, step.w_radps  # turn in place first: the footprint stays inside its circle
        # the last centimetres no slower than docking creeps: v = k_x x_R falls below the 0.01 m/s a
        # ROS 2 TurtleBot3 resolves (its node truncates to that step), and the robot would stand short
        v_mps = max(step.v_mps, tu.dock_min_mps) if last else step.v_mps
        return v_mps, step.w_radps

    def _align(self, obs, fresh):
        tu, pose = self.tuning, obs.pose
        if np.hypot(*(self.predock_pose()[:2] - pose[:2])) > tu.realign_m + tu.predock_tolerance_m:
            self._enter(Phase.DRIVE, obs.t_s)  # the fixes moved the bay: drive to its pre-dock pose
            self._plan(pose, obs.t_s)
            return _NEXT
        if abs(wrap_angle(self.bay[2] - pose[2])) > tu.heading_tol_rad:
            self._phase_t = obs.t_s
            return self._turn_to(self.bay[2], pose)
        if obs.t_s - self._phase_t < tu.look_revolutions * self.lidar.longest_period_s - 1e-9:
            return 0.0, 0.0
        if self._goal_gap_m > max(tu.predock_gaps_m[:4]) and self.fixes.agreeing >= tu.fixes_to_dock and not self._viewed:
            self._viewed = True  # seen from a viewpoint: now plan to the nearer pre-dock pose
            self._enter(Phase.DRIVE, obs.t_s)
            self._plan(pose, obs.t_s)
            return _NEXT
        if self.fixes.agreeing < tu.fixes_to_dock:
            self._enter(Phase.SEARCH, obs.t_s)
            self._searched = 0
            return 0.0, 0.0
        obs.keep_scan("predock")
        self._enter(Phase.DOCK, obs.t_s)
        return _NEXT

    def _search(self, obs, fresh):
        tu = self.tuning
        if self.fixes.agreeing >= tu.fixes_to_dock:
            self._enter(Phase.ALIGN, obs.t_s)  # found: face it, and drive to its pre-dock pose if it moved
            return _NEXT
        if fresh:
            self._searched += 1
            if self._searched > tu.wide_search_scans:
                return self._fail(
                    obs,
                    "no fix",
                    reason=f"no bay of {self.bay_size_m[0]:.2f} m x {self.bay_size_m[1]:.2f} m within {tu.wide_window_m:.2f} m and "
                    f"{tu.wide_window_rad:.2f} rad of the map's, {self.fixes.agreeing} agreeing fixes of {tu.fixes_to_dock} needed",
                    fixes=len(self.fixes.history),
                )
        return 0.0, 0.0

    def _dock(self, obs, fresh):
        tu = self.tuning
        parked = self.parked_pose()
        # the robot in the frame of its parked pose: x_P < 0 before it, y_P off the centre line
        x_P, y_P, _ = relative_pose(parked, obs.pose)
        remaining_m = -x_P
        if remaining_m < tu.parked_tolerance_m:
            self._enter(Phase.SETTLE, obs.t_s)
            return _NEXT
        # steer to the centre line, lookahead ahead: theta_ref = -atan(y_P / lookahead)
        carrot = compose(parked, [x_P + tu.dock_lookahead_m, 0.0, 0.0])[:2]
        v_max = float(np.clip(tu.dock_speed_gain_per_s * remaining_m, tu.dock_min_mps, tu.dock_mps))
        gains = Gains(k_x=v_max / tu.dock_lookahead_m, k_theta=tu.dock_heading_gain_per_s, tolerance_m=1e-3)
        step = move_to(carrot, obs.pose, gains, Limits(v_max, self.limits.max_angular_radps, self.limits.half_track_m))
        return step.v_mps, step.w_radps

    def _settle(self, obs, fresh):
        pose = obs.pose
        if abs(wrap_angle(self.bay[2] - pose[2])) > self.tuning.heading_tol_rad:
            return self._turn_to(self.bay[2], pose)
        obs.keep_scan("parked")
        self._enter(Phase.DONE, obs.t_s)
        return None

    def __call__(self, obs):
        self.lidar = self.fixes.lidar = modelled_lidar(self._lidar_given, obs)  # the robot says which LiDAR it carries
        self.odometry_history.append(obs.t_s, obs.pose)
        fresh = self._perceive(obs, wide=self._phase is Phase.SEARCH)
        while self._phase in self._handlers:
            command = self._handlers[self._phase](obs, fresh)
            if command is not _NEXT:
                return command
        return None
