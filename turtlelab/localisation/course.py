"""Lab 04's experiment: the EKF riding along the square course, and how far each estimate strays.

    trace, ekf = square_course(robot, load_world("square"))     # any backend: the map is the world file
    errors = CourseErrors.of(trace, ekf)                        # simulator only: needs the ground truth

The lab and its tests run exactly this, so a claim the lab makes about one seed is
checked over many in the tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..run import Trace, run
from ..trajectory import WaypointFollower
from .ekf import Ekf, EkfNoise
from .landmarks import LandmarkMap

__all__ = ["square_course", "CourseErrors"]


def square_course(robot, world_map, noise: EkfNoise = EkfNoise(), *, laps: int = 2, motion: str = "odometry", use_imu: bool = False) -> tuple[Trace, Ekf]:
    """Drive A -> B -> C -> D ``laps`` times with the waypoint follower, the EKF as the run's estimator.

    The filter starts at the map's start pose and knows the map's posts; the robot is
    stopped when the run ends (the ``with robot`` block).
    """
    ekf = Ekf(world_map.start_pose, LandmarkMap.from_world(world_map), noise, motion=motion, use_imu=use_imu)
    corners = [world_map.goals[name].position for name in "ABCD"] * laps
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
