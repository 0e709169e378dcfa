"""Lab 04's experiment: the EKF riding along the square course, and how far each estimate strays.

    start = look_around(robot, load_world("square"))            # five scans standing on the start mark
    trace, ekf = square_course(robot, load_world("square"))     # any backend: the map is the world file
    errors = CourseErrors.of(trace, ekf)                        # simulator only: needs the ground truth

The lab and its tests run exactly this, so a claim the lab makes about one seed is
checked over many in the tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..frames import robot_to_world
from ..readings import Scan
from ..run import Trace, run
from ..trajectory import WaypointFollower
from .ekf import Ekf, EkfNoise
from .landmarks import Detections, LandmarkMap, detect_landmarks

__all__ = ["look_around", "StartScans", "square_course", "CourseErrors"]


@dataclass(frozen=True)
class StartScans:
    """What the robot saw standing still: per scan, the scan, its detections, their centres in the map
    (k, 2) and ``gaps_m`` (k, m), the distance from each detection to each mapped post."""

    scans: list[Scan]
    detections: list[Detections]
    centres_W: list[np.ndarray]
    gaps_m: list[np.ndarray]

    def found(self, within_m: float = 0.1) -> np.ndarray:
        """(n_scans, m): True where a scan found the mapped post within ``within_m``."""
        return np.array([g.min(axis=0) < within_m if g.shape[0] else np.zeros(g.shape[1], dtype=bool) for g in self.gaps_m])

    def clutter(self, within_m: float = 0.1) -> list[int]:
        """Per scan, the detections farther than ``within_m`` from every mapped post."""
        return [int(np.sum(g.min(axis=1) > within_m)) if g.shape[0] else 0 for g in self.gaps_m]


def look_around(robot, world_map, *, scans: int = 5, period_s: float = 0.2, radius_m: float = 0.05) -> StartScans:
    """Find the map's posts in ``scans`` scans, ``period_s`` apart, with the robot standing on the start mark.

    There its odometry is the map's start pose, so each detection goes into the map's frame
    with it: centre_W = pose (+) (centre in the sensor frame + the LiDAR's mount offset).
    """
    landmarks = LandmarkMap.from_world(world_map)
    pose_WR = robot.odometry().pose
    taken, found, centres, gaps = [], [], [], []
    for k in range(scans):
        if k:
            robot.sleep(period_s)
        scan = robot.scan()
        detections = detect_landmarks(scan, radius_m=radius_m)
        centres_W = robot_to_world(detections.centres_sensor + np.asarray(scan.lidar_offset_R), pose_WR).reshape(-1, 2)
        taken.append(scan)
        found.append(detections)
        centres.append(centres_W)
        gaps.append(np.linalg.norm(centres_W[:, None, :] - landmarks.positions_W[None, :, :], axis=2).reshape(-1, len(landmarks)))
    return StartScans(taken, found, centres, gaps)


def square_course(robot, world_map, noise: EkfNoise = EkfNoise(), *, laps: int = 2, motion: str = "odometry", use_imu: bool = False) -> tuple[Trace, Ekf]:
    """Drive A -> B -> C -> D ``laps`` times with the waypoint follower, the EKF as the run's estimator.

    The filter starts at the map's start pose and knows the map's posts; the robot is
    stopped when the run ends (the ``with robot`` block).
    """
    ekf = Ekf(world_map.start_pose, LandmarkMap.from_world(world_map), noise, motion=motion, use_imu=use_imu)
    corners = [world_map.goals[name].position_W for name in "ABCD"] * laps
    follower = WaypointFollower(corners, labels="ABCD" * laps)
    with robot:
        trace = run(robot, follower, estimator=ekf, max_time_s=follower.max_time_s)
    return trace, ekf


@dataclass(frozen=True)
class CourseErrors:
    """Position errors [m] against the ground truth, one per filter step: odometry's and the EKF's."""

    odometry_m: np.ndarray
    ekf_m: np.ndarray

    @classmethod
    def of(cls, trace: Trace, ekf: Ekf) -> CourseErrors:
        if trace.truth is None:
            raise ValueError("CourseErrors needs the ground truth: run the course on the simulator")
        truth = trace.truth[:-1]
        odometry = np.hypot(*(trace.odometry[:-1, :2] - truth[:, :2]).T)
        estimate = np.hypot(*(ekf.history.x[:, :2] - truth[:, :2]).T)
        return cls(odometry, estimate)

    @property
    def odometry_rms_m(self) -> float:
        return float(np.sqrt(np.mean(self.odometry_m**2)))

    @property
    def ekf_rms_m(self) -> float:
        return float(np.sqrt(np.mean(self.ekf_m**2)))
