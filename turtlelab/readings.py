"""What the robot reports: odometry, the IMU and the LiDAR scan.

Both backends return these same types; stamps are in the backend's clock (``robot.time()``).

The scan: beam i points at ``angle_min_rad + i * angle_increment_rad`` in the sensor frame,
counter-clockwise from forward (REP 103). Code never assumes 360 beams or index = degree.
Invalid returns arrive differently per driver (LDS-01: 0.0, LDS-02: NaN, Gazebo: inf);
``Scan.valid`` marks every one of them, whatever the raw value, and helpers skip them.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ._validate import finite_float, nonnegative_float, point_array
from .errors import ConfigError
from .frames import robot_to_world

__all__ = ["Odometry", "Imu", "Scan"]


@dataclass(frozen=True)
class Odometry:
    """The robot's own estimate of its pose in the odometry frame (wheel encoders + IMU yaw).

    ``pose`` is a (3,) array [x (m), y (m), theta (rad)], theta wrapped to (-pi, pi].
    ``v_mps`` and ``w_radps`` are the body velocities the encoders measured.
    """

    stamp_s: float
    pose: np.ndarray
    v_mps: float
    w_radps: float

    def __post_init__(self):
        pose = np.array(self.pose, dtype=float).reshape(3)
        pose.setflags(write=False)
        object.__setattr__(self, "pose", pose)

    @property
    def x(self) -> float:
        return float(self.pose[0])

    @property
    def y(self) -> float:
        return float(self.pose[1])

    @property
    def theta(self) -> float:
        return float(self.pose[2])


@dataclass(frozen=True)
class Imu:
    """Yaw from the IMU's own attitude estimate and the gyro's yaw rate (about +z, counter-clockwise)."""

    stamp_s: float
    yaw_rad: float
    yaw_rate_radps: float


@dataclass(frozen=True)
class Scan:
    """One full LiDAR revolution.

    ranges_m: (n,) raw ranges as the driver reported them [m] (invalid ones kept as they came)
    angle_min_rad, angle_increment_rad: beam i at angle_min + i * increment in the sensor frame
    range_min_m, range_max_m: the sensor's valid window [m], finite with 0 <= min < max
    stamp_s: time of the revolution [s]
    lidar_offset_R: (x, y) of the LiDAR in the robot frame R [m] (the Burger's sits 32 mm behind the axle)
    """

    ranges_m: np.ndarray
    angle_min_rad: float
    angle_increment_rad: float
    range_min_m: float
    range_max_m: float
    stamp_s: float
    lidar_offset_R: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self):
        ranges = np.array(self.ranges_m, dtype=float).reshape(-1)
        if ranges.size == 0:
            raise ConfigError("ranges_m must hold at least one beam, got an empty array")
        try:
            increment = float(self.angle_increment_rad)
        except (TypeError, ValueError):
            increment = math.nan
        if not (math.isfinite(increment) and increment != 0.0):
            raise ConfigError(f"angle_increment_rad must be finite and non-zero, got {self.angle_increment_rad!r}")
        # a NaN or inverted range window would silently mark every beam invalid
        range_min_m = nonnegative_float("range_min_m", self.range_min_m)
        range_max_m = finite_float("range_max_m", self.range_max_m)
        if not range_max_m > range_min_m:
            raise ConfigError(f"range_max_m must exceed range_min_m = {self.range_min_m!r}, got {self.range_max_m!r}")
        checked = {
            "angle_min_rad": finite_float("angle_min_rad", self.angle_min_rad),
            "angle_increment_rad": increment,
            "range_min_m": range_min_m,
            "range_max_m": range_max_m,
            "stamp_s": finite_float("stamp_s", self.stamp_s),
            "lidar_offset_R": tuple(point_array("lidar_offset_R", self.lidar_offset_R).tolist()),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)
        ranges.setflags(write=False)
        object.__setattr__(self, "ranges_m", ranges)

    def __len__(self) -> int:
        return self.ranges_m.size

    @property
    def angles_rad(self) -> np.ndarray:
        """(n,) beam angles in the sensor frame [rad]."""
        return _beam_angles_rad(self.angle_min_rad, self.angle_increment_rad, self.ranges_m.size)

    @property
    def valid(self) -> np.ndarray:
        """(n,) True where the beam returned a range inside [range_min, range_max]."""
        return self._valid.copy()

    @functools.cached_property
    def _valid(self) -> np.ndarray:
        """``valid``, computed once per scan (read-only: the ranges never change).

        range_min >= 0 and range_max are finite, so the window alone rejects 0.0 below
        range_min, NaN (every comparison with it is False) and +-inf.
        """
        r = self.ranges_m
        ok = (r >= self.range_min_m) & (r <= self.range_max_m)
        ok.setflags(write=False)
        return ok

    def points_sensor(self) -> np.ndarray:
        """(k, 2) valid returns as points in the sensor frame [m]."""
        ok = self._valid
        cos_a, sin_a = _beam_directions(self.angle_min_rad, self.angle_increment_rad, self.ranges_m.size)
        r = self.ranges_m[ok]
        points = np.empty((r.size, 2))
        np.multiply(r, cos_a[ok], out=points[:, 0])
        np.multiply(r, sin_a[ok], out=points[:, 1])
        return points

    def points_robot(self) -> np.ndarray:
        """(k, 2) valid returns in the robot frame [m] (sensor points shifted by the mount offset)."""
        points = self.points_sensor()
        points += self.lidar_offset_R
        return points

    def points_world(self, pose_WR) -> np.ndarray:
        """(k, 2) valid returns in the world frame, seen from the robot pose ``pose_WR`` [m]."""
        return robot_to_world(self.points_robot(), pose_WR)


def _beam_angles_rad(angle_min_rad: float, angle_increment_rad: float, n_beams: int) -> np.ndarray:
    """(n,) angle_min + i increment [rad], i = 0 .. n - 1."""
    return angle_min_rad + angle_increment_rad * np.arange(n_beams)


@functools.lru_cache(maxsize=16)
def _beam_directions(angle_min_rad: float, angle_increment_rad: float, n_beams: int) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of the beam angles (read-only): computed once for all the scans of a steady LiDAR."""
    angles = _beam_angles_rad(angle_min_rad, angle_increment_rad, n_beams)
    cos_a, sin_a = np.cos(angles), np.sin(angles)
    cos_a.setflags(write=False)
    sin_a.setflags(write=False)
    return cos_a, sin_a
