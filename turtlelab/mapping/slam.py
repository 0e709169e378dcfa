"""SLAM without a known map: scan-to-map matching with odometry as the prior.

For each new scan k, taken while odometry read o_k:

1. Predict with odometry: the motion since the last scan, measured in the odometry frame,
   applied to the last corrected pose,
       x_k^- = x_{k-1} (+) (o_{k-1}^-1 (+) o_k)
2. Correct by matching the scan against the map built so far (point-to-line ICP from
   x_k^-); keep the match only if enough points paired up and it moved the pose by no
   more than a plausible correction, else keep x_k^- (dead reckoning for that scan).
3. Insert the scan into the occupancy grid at x_k.

The map's first scan fixes the map frame at the first odometry pose. The target of the
match is the map itself: in each occupied cell, the mean of the returns that fell into
it (sub-cell accurate, unlike the cell centres), with normals from neighbouring cells.

This is the front end of every 2D LiDAR SLAM (Hector SLAM, Cartographer's local SLAM);
without loop closure the error still grows, only far slower than odometry's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import instance_of, integer_at_least, nonnegative_float, pose_array, positive_float
from ..frames import PoseHistory, compose, relative_pose, wrap_angle
from ..readings import Scan
from ..spec import LidarSpec, given_lidar, modelled_lidar
from .grid import OccupancyGrid
from .icp import IcpResult, LineTarget, icp

__all__ = ["ScanMatchingSlam", "SlamStep"]


@dataclass(frozen=True)
class SlamStep:
    """What one scan did: the poses before and after matching, and the match."""

    stamp_s: float
    odometry_pose: np.ndarray  # o_k, odometry at the scan's time
    prior_pose: np.ndarray  # x_k^-, odometry's prediction
    pose: np.ndarray  # x_k, the pose the scan was inserted at
    scan: Scan
    match: IcpResult | None  # None for the first scan or when the map was too sparse
    accepted: bool  # the match corrected the pose
    inserted: bool  # the scan went into the map


class ScanMatchingSlam:
    """Build ``grid`` from scans while correcting the odometry pose by scan-to-map ICP.

    grid: the (empty) OccupancyGrid to build
    max_distance_m: pairing distance of the ICP
    min_matches: fewest paired points for a match to count
    max_correction_m, max_correction_rad: the largest correction of the odometry prior
        accepted per scan; larger ones are taken as false matches and dropped
    lidar: the LiDAR's noise model; each point of a scan is weighted by 1 / sigma^2 with
        sigma^2 = sigma_range(r)^2 + map_sigma_m^2 (far returns are noisier: +-5 % beyond 0.5 m).
        None (the default): the robot's, as an ``estimator`` of ``turtlelab.run`` (``obs.lidar``
        at the first step); the LDS-01 if the robot does not say, or for ``update`` alone
    max_match_range_m: returns further away than this are not matched (but still mapped)
    normal_neighbours: points per neighbourhood for the map's normals
    odometry_sigma_m, odometry_sigma_rad, odometry_drift: how far odometry is trusted
        between two scans that are d metres and dtheta radians apart:
            sigma_xy = odometry_sigma_m + odometry_drift d,
            sigma_theta = odometry_sigma_rad + odometry_drift |dtheta|
        the prior's information is diag(1/sigma_xy^2, 1/sigma_xy^2, 1/sigma_theta^2)
    insert_distance_m, insert_angle_rad: a scan is inserted into the map only once the
        robot has moved this far, or turned this much, since the last inserted scan
        (every scan is matched). Inserting a standing robot's every scan would let the
        map follow the small errors of each match, a random walk.
    match: False builds the map from the odometry poses alone (the baseline)

    Use ``update(scan, odometry_pose)`` directly, or pass the object as the ``estimator`` of
    ``turtlelab.run``: it then reads each new scan and the odometry and records its pose.
    """

    def __init__(
        self,
        grid: OccupancyGrid,
        *,
        max_distance_m: float = 0.15,
        min_matches: int = 40,
        max_correction_m: float = 0.15,
        max_correction_rad: float = 0.2,
        lidar: LidarSpec | None = None,
        map_sigma_m: float = 0.01,
        max_match_range_m: float = 3.5,
        normal_neighbours: int = 10,
        odometry_sigma_m: float = 0.01,
        odometry_sigma_rad: float = 0.005,
        odometry_drift: float = 0.1,
        insert_distance_m: float = 0.1,
        insert_angle_rad: float = 0.2,
        match: bool = True,
    ):
        self.grid = instance_of("grid", grid, OccupancyGrid, "turtlelab.mapping.OccupancyGrid")
        self.max_distance_m = positive_float("max_distance_m", max_distance_m)
        self.min_matches = integer_at_least("min_matches", min_matches, 3)
        self.max_correction_m = nonnegative_float("max_correction_m", max_correction_m)
        self.max_correction_rad = nonnegative_float("max_correction_rad", max_correction_rad)
        self._lidar_given = given_lidar(lidar)
        self.lidar = modelled_lidar(self._lidar_given)
        self.map_sigma_m = positive_float("map_sigma_m", map_sigma_m)
        self.max_match_range_m = positive_float("max_match_range_m", max_match_range_m)
        self.normal_neighbours = integer_at_least("normal_neighbours", normal_neighbours, 3)
        self.odometry_sigma_m = positive_float("odometry_sigma_m", odometry_sigma_m)
        self.odometry_sigma_rad = positive_float("odometry_sigma_rad", odometry_sigma_rad)
        self.odometry_drift = nonnegative_float("odometry_drift", odometry_drift)
        self.insert_distance_m = nonnegative_float("insert_distance_m", insert_distance_m)
        self.insert_angle_rad = nonnegative_float("insert_angle_rad", insert_angle_rad)
        self._last_insert: np.ndarray | None = None
        self._target_cache: LineTarget | None = None  # rebuilt only when the map changes
        self.match = bool(match)
        self.steps: list[SlamStep] = []
        ny, nx = grid.shape
        self._hit_sum = np.zeros((ny * nx, 2))  # sum of the returns that fell in each cell
        self._hit_count = np.zeros(ny * nx)
        self.odometry_history = PoseHistory(maxlen=32)  # recent odometry, to place each scan at its stamp
        self._last_stamp = -np.inf

    # ----- the estimate -------------------------------------------------------------------------
    @property
    def poses(self) -> np.ndarray:
        """(k, 3) the pose each scan was inserted at."""
        return np.array([s.pose for s in self.steps]).reshape(-1, 3)

    @property
    def odometry_poses(self) -> np.ndarray:
        """(k, 3) the odometry pose at each scan."""
        return np.array([s.odometry_pose for s in self.steps]).reshape(-1, 3)

    @property
    def acceptance(self) -> float:
        """Share of matched scans whose correction was accepted."""
        tried = [s for s in self.steps if s.match is not None]
        return float(np.mean([s.accepted for s in tried])) if tried else float("nan")

    def estimate(self, odometry_pose_WR) -> np.ndarray:
        """The corrected pose now: the last scan's pose moved on by odometry since then."""
        odometry_pose_WR = pose_array("odometry_pose_WR", odometry_pose_WR)
        if not self.steps:
            return odometry_pose_WR.copy()
        last = self.steps[-1]
        return compose(last.pose, relative_pose(last.odometry_pose, odometry_pose_WR))

    # ----- one scan -----------------------------------------------------------------------------
    def update(self, scan: Scan, odometry_pose_WR, stamp_s: float | None = None) -> np.ndarray:
        """Match ``scan`` (taken at odometry pose ``odometry_pose_WR``), insert it, return its pose."""
        instance_of("scan", scan, Scan, "turtlelab.Scan")
        odometry = pose_array("odometry_pose_WR", odometry_pose_WR)
        prior = self.estimate(odometry)
        # x_k^- = x_{k-1} (+) (o_{k-1}^-1 (+) o_k)
        match, accepted, pose = None, False, prior
        ranges_m = scan.ranges_m[scan.valid]
        near = ranges_m <= self.max_match_range_m
        points_R = scan.points_robot()[near]
        if self.steps and self.match:
            target = self._target()
            if target is not None:
                # sigma_i^2 = sigma_range(r_i)^2 + sigma_map^2
                sigma = np.hypot(self.lidar.range_sigma_m(ranges_m[near]), self.map_sigma_m)
                match = icp(points_R, target, prior, max_distance_m=self.max_distance_m, sigma_m=sigma,
                            prior_information=self._prior_information(odometry))
                correction = match.pose_WR - prior
                accepted = (
                    match.n_matched >= self.min_matches
                    and np.hypot(correction[0], correction[1]) <= self.max_correction_m
                    and abs(wrap_angle(correction[2])) <= self.max_correction_rad
                )
                if accepted:
                    pose = match.pose_WR
        inserted = self._due_for_insertion(pose)
        if inserted:
            self._insert(scan, pose)
        stamp = float(scan.stamp_s if stamp_s is None else stamp_s)
        self.steps.append(SlamStep(stamp, odometry, prior, pose.copy(), scan, match, accepted, inserted))
        return pose.copy()

    def _prior_information(self, odometry_pose_WR) -> np.ndarray:
        """Omega = diag(1/sigma_xy^2, 1/sigma_xy^2, 1/sigma_theta^2) of the odometry step since the last scan."""
        step = relative_pose(self.steps[-1].odometry_pose, odometry_pose_WR)
        # sigma_xy = sigma_0 + k d,   sigma_theta = sigma_0,theta + k |dtheta|
        sigma_xy = self.odometry_sigma_m + self.odometry_drift * float(np.hypot(step[0], step[1]))
        sigma_theta = self.odometry_sigma_rad + self.odometry_drift * abs(float(step[2]))
        return np.diag([sigma_xy**-2, sigma_xy**-2, sigma_theta**-2])

    def _due_for_insertion(self, pose_WR) -> bool:
        if self._last_insert is None:
            return True
        moved = relative_pose(self._last_insert, pose_WR)
        return bool(np.hypot(moved[0], moved[1]) >= self.insert_distance_m or abs(moved[2]) >= self.insert_angle_rad)

    def _insert(self, scan: Scan, pose_WR) -> None:
        self._last_insert = np.array(pose_WR, dtype=float)
        self._target_cache = None
        self.grid.update(scan, pose_WR)
        hits_W = scan.points_world(pose_WR)
        ix, iy = self.grid.cell_of(hits_W)
        inside = self.grid.inside(ix, iy)
        flat = iy[inside] * self.grid.shape[1] + ix[inside]
        np.add.at(self._hit_sum, flat, hits_W[inside])
        np.add.at(self._hit_count, flat, 1.0)

    def _target(self) -> LineTarget | None:
        """The map as match target: the mean return in each occupied cell, with normals."""
        if self._target_cache is not None:
            return self._target_cache
        cells = np.flatnonzero((self.grid.log_odds.reshape(-1) > 0.0) & (self._hit_count > 0))
        if cells.size < self.min_matches:
            return None
        points = self._hit_sum[cells] / self._hit_count[cells, None]
        target = LineTarget(points, k=self.normal_neighbours)
        if len(target) < self.min_matches:
            return None
        self._target_cache = target
        return target

    # ----- as the estimator of turtlelab.run ------------------------------------------------------
    def __call__(self, obs, sent=None) -> np.ndarray:
        """``run(..., estimator=slam)``: insert each new scan, return the pose estimate now."""
        self.lidar = modelled_lidar(self._lidar_given, obs)  # the robot says which LiDAR it carries
        odometry = obs.odometry
        self.odometry_history.append(odometry.stamp_s, odometry.pose)
        scan = obs.scan
        # a new scan, not older than the odometry kept (its pose is not guessed)
        if scan.stamp_s > self._last_stamp + 1e-9 and scan.stamp_s >= self.odometry_history.first_s - 1e-9:
            self.update(scan, self.odometry_history.at(scan.stamp_s))
            self._last_stamp = scan.stamp_s
        return self.estimate(odometry.pose)

def odometry_map(steps, grid: OccupancyGrid, **options) -> ScanMatchingSlam:
    """The baseline: the same scans inserted at their odometry poses, without matching.

    ``steps`` are a ScanMatchingSlam's ``steps``; the insertion policy is the same (pass the
    same ``options``), so the two maps differ only in the poses. Returns the replayed SLAM
    object, whose ``grid`` is the odometry map.
    """
    baseline = ScanMatchingSlam(grid, match=False, **options)
    for step in steps:
        baseline.update(step.scan, step.odometry_pose, stamp_s=step.stamp_s)
    return baseline
