"""What the robot reports about its own motion: odometry and the IMU.

Both backends return these same types; stamps are in the backend's clock (``robot.time()``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Odometry", "Imu"]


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
