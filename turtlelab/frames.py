"""Frames and rotations in the plane (ROS REP 103: x forward, y left, angles counter-clockwise).

Notation: ``p_W`` is a point in the world (inertial) frame W, ``p_R`` the same point in the
robot frame R, ``pose_WR = [x, y, theta]`` the pose of R in W. The report writes the world
to robot transform as  ^R p = ^R R_I (^I p - ^I Q),  with ^I Q the robot's position and
^R R_I = R_z(theta)^T.

Names say their frame and unit: a point or an offset carries its frame and is in metres
(``center_W``, ``lidar_offset_R``), a length or a size its unit (``radius_m``, ``size_m``).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections import deque

import numpy as np

from .errors import ConfigError

__all__ = [
    "wrap_angle",
    "rotation",
    "world_to_robot",
    "robot_to_world",
    "compose",
    "inverse",
    "relative_pose",
    "interpolate_pose",
    "PoseHistory",
]


def wrap_angle(angle_rad):
    """Angle(s) wrapped to (-pi, pi] [rad]. Works on floats and arrays."""
    if isinstance(angle_rad, float):  # one angle: Python's float % is numpy's mod, without numpy's per-call cost
        return math.pi - (math.pi - angle_rad) % (2.0 * math.pi)
    wrapped = np.pi - np.mod(np.pi - np.asarray(angle_rad, dtype=float), 2.0 * np.pi)
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def rotation(theta_rad: float) -> np.ndarray:
    """R_z(theta): the (2, 2) matrix that rotates a vector counter-clockwise by theta.

    Columns are the robot's x and y axes written in the world frame, so
    p_W = R_z(theta) p_R  and  p_R = R_z(theta)^T p_W.
    """
    c, s = np.cos(theta_rad), np.sin(theta_rad)
    return np.array([[c, -s], [s, c]])


def world_to_robot(points_W, pose_WR) -> np.ndarray:
    """Points from the world frame into the robot frame:  p_R = R_z(theta)^T (p_W - t_W).

    ``points_W`` is (2,) or (n, 2); the result has the same shape.
    """
    d = np.asarray(points_W, dtype=float)
    x, y, theta = np.asarray(pose_WR, dtype=float).tolist()  # plain floats: numpy's scalars cost more than the products
    c, s = math.cos(theta), math.sin(theta)
    if d.shape == (2,):  # one point: the same products in plain floats, without numpy's per-call cost
        p_x, p_y = d.tolist()
        d_x, d_y = p_x - x, p_y - y
        return np.array([c * d_x + s * d_y, -s * d_x + c * d_y])
    d = d - (x, y)
    # row-vector form of R^T d:  [c*dx + s*dy, -s*dx + c*dy], written into one array (np.stack's own checks cost more)
    p_R = np.empty((*d.shape[:-1], 2))
    p_R[..., 0] = c * d[..., 0] + s * d[..., 1]
    p_R[..., 1] = -s * d[..., 0] + c * d[..., 1]
    return p_R


def robot_to_world(points_R, pose_WR) -> np.ndarray:
    """Points from the robot frame into the world frame:  p_W = R_z(theta) p_R + t_W."""
    p = np.asarray(points_R, dtype=float)
    x, y, theta = np.asarray(pose_WR, dtype=float).tolist()  # plain floats: numpy's scalars cost more than the products
    c, s = math.cos(theta), math.sin(theta)
    if p.shape == (2,):  # one point: the same products in plain floats, without numpy's per-call cost
        p_x, p_y = p.tolist()
        return np.array([c * p_x - s * p_y + x, s * p_x + c * p_y + y])
    p_W = np.empty((*p.shape[:-1], 2))  # written column by column (np.stack's own checks cost more)
    p_W[..., 0] = c * p[..., 0] - s * p[..., 1] + x
    p_W[..., 1] = s * p[..., 0] + c * p[..., 1] + y
    return p_W


def compose(pose_AB, pose_BC) -> np.ndarray:
    """pose_AC = pose_AB (+) pose_BC: the pose of C in A, from B in A and C in B."""
    x, y = robot_to_world(np.asarray(pose_BC, dtype=float)[:2], pose_AB)
    return np.array([x, y, wrap_angle(pose_AB[2] + pose_BC[2])])


def inverse(pose_AB) -> np.ndarray:
    """pose_BA, the inverse of pose_AB, so that compose(pose_AB, inverse(pose_AB)) = 0."""
    x, y = world_to_robot(np.zeros(2), pose_AB)
    return np.array([x, y, wrap_angle(-pose_AB[2])])


def relative_pose(pose_WA, pose_WB) -> np.ndarray:
    """pose_AB: where B stands seen from A, from both poses in W."""
    return compose(inverse(pose_WA), pose_WB)


def interpolate_pose(times_s, poses_WR, t_s) -> np.ndarray:
    """The pose at time(s) ``t_s``, interpolated between poses (k, 3) recorded at ``times_s`` (k,).

    Between the samples i and i + 1 around t, with  f = (t - t_i) / (t_{i+1} - t_i):

        p(t)     = p_i + f (p_{i+1} - p_i)                     the position on a straight line
        theta(t) = theta_i + f wrap(theta_{i+1} - theta_i)     the heading along the shorter arc

    Before the first sample it is the first pose, after the last the last (no extrapolation);
    of samples that share a time, the later one counts. ``times_s`` must not decrease.
    Returns (3,) for a scalar ``t_s``, (m, 3) for m times.
    """
    times = np.asarray(times_s, dtype=float)
    poses = np.asarray(poses_WR, dtype=float)
    if times.ndim != 1 or times.size == 0 or not np.all(np.isfinite(times)):
        raise ConfigError(f"times_s must be a non-empty (k,) array of finite times [s], got {times_s!r}")
    if poses.shape != (times.size, 3) or not np.all(np.isfinite(poses)):
        raise ConfigError(f"poses_WR must be a ({times.size}, 3) array of finite poses, one per time, got shape {poses.shape}")
    if np.any(np.diff(times) < 0.0):
        raise ConfigError(f"times_s must not decrease, got {times_s!r}")
    t = np.asarray(t_s, dtype=float)
    if not np.all(np.isfinite(t)):
        raise ConfigError(f"t_s must be finite, got {t_s!r}")
    if times.size == 1:
        return np.broadcast_to(poses[0], (*t.shape, 3)).copy()
    # i: the sample at or before t (clipped to the first and the last interval)
    i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, times.size - 2)
    t0, t1 = times[i], times[i + 1]
    span = t1 - t0
    f = np.clip(np.divide(t - t0, span, out=np.ones(np.shape(span)), where=span > 0.0), 0.0, 1.0)[..., None]
    p0, p1 = poses[i], poses[i + 1]
    xy = p0[..., :2] + f * (p1[..., :2] - p0[..., :2])
    theta = p0[..., 2:] + f * wrap_angle(p1[..., 2:] - p0[..., 2:])
    return np.concatenate([xy, wrap_angle(theta)], axis=-1)


class PoseHistory:
    """The last ``maxlen`` poses with their times, to read the pose at a moment in between.

    A scan is stamped when its revolution was taken, odometry arrives more often: a scan is
    placed with ``history.at(scan.stamp_s)``, the pose interpolated as ``interpolate_pose``
    does (the oldest and the newest pose held beyond the ends). ``first_s`` is the time of
    the oldest pose kept, for a caller that would rather not place a scan older than that.
    """

    def __init__(self, maxlen: int):
        self._times_s: deque[float] = deque(maxlen=maxlen)
        self._poses_WR: deque[np.ndarray] = deque(maxlen=maxlen)

    def append(self, t_s: float, pose_WR) -> None:
        """Record ``pose_WR`` [x, y, theta] at time ``t_s`` [s] (times must not decrease)."""
        t_s = float(t_s)
        pose = np.array(pose_WR, dtype=float).reshape(-1)
        if not math.isfinite(t_s) or (self._times_s and t_s < self._times_s[-1]):
            raise ConfigError(f"t_s must be finite and not before the last pose's {self.newest_s!r} s, got {t_s!r}")
        if pose.shape != (3,) or not all(map(math.isfinite, pose.tolist())):
            raise ConfigError(f"pose_WR must be a pose [x, y, theta] of 3 finite numbers, got {pose_WR!r}")
        self._times_s.append(t_s)
        self._poses_WR.append(pose)

    @property
    def newest_s(self) -> float:
        """Time of the newest pose kept [s] (-inf while empty)."""
        return self._times_s[-1] if self._times_s else -math.inf

    def __len__(self) -> int:
        return len(self._times_s)

    @property
    def first_s(self) -> float:
        """Time of the oldest pose kept [s] (+inf while empty)."""
        return self._times_s[0] if self._times_s else float("inf")

    def at(self, t_s: float) -> np.ndarray:
        """(3,) the pose at ``t_s`` [s], interpolated between the two poses kept around it."""
        if not self._times_s:
            raise ConfigError(f"no pose recorded yet to read the pose at t_s = {t_s!r} from")
        i = bisect_right(self._times_s, t_s)  # the first pose after t_s
        if i == len(self._times_s):
            return self._poses_WR[-1].copy()  # at or after the newest pose
        if i == 0:
            return self._poses_WR[0].copy()  # before the oldest pose
        return _interpolate_two(self._times_s[i - 1], self._poses_WR[i - 1], self._times_s[i], self._poses_WR[i], t_s)


def _interpolate_two(t0_s: float, pose0_WR: np.ndarray, t1_s: float, pose1_WR: np.ndarray, t_s: float) -> np.ndarray:
    """``interpolate_pose`` between two checked samples at one time, in plain floats: its operations, so its bits."""
    (x0, y0, theta0), (x1, y1, theta1) = pose0_WR.tolist(), pose1_WR.tolist()
    span = t1_s - t0_s
    f = min(max((t_s - t0_s) / span, 0.0), 1.0) if span > 0.0 else 1.0
    return np.array([x0 + f * (x1 - x0), y0 + f * (y1 - y0), wrap_angle(theta0 + f * wrap_angle(theta1 - theta0))])
