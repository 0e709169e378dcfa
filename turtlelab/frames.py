"""Frames and rotations in the plane (ROS REP 103: x forward, y left, angles counter-clockwise).

Notation: ``p_W`` is a point in the world (inertial) frame W, ``p_R`` the same point in the
robot frame R, ``pose_WR = [x, y, theta]`` the pose of R in W. The report writes the world
to robot transform as  ^R p = ^R R_I (^I p - ^I Q),  with ^I Q the robot's position and
^R R_I = R_z(theta)^T.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "wrap_angle",
    "rotation",
    "world_to_robot",
    "robot_to_world",
    "compose",
    "inverse",
    "relative_pose",
]


def wrap_angle(angle_rad):
    """Angle(s) wrapped to (-pi, pi] [rad]. Works on floats and arrays."""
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
    x, y, theta = pose_WR
    d = np.asarray(points_W, dtype=float) - (x, y)
    c, s = np.cos(theta), np.sin(theta)
    # row-vector form of R^T d:  [c*dx + s*dy, -s*dx + c*dy]
    return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)


def robot_to_world(points_R, pose_WR) -> np.ndarray:
    """Points from the robot frame into the world frame:  p_W = R_z(theta) p_R + t_W."""
    x, y, theta = pose_WR
    p = np.asarray(points_R, dtype=float)
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * p[..., 0] - s * p[..., 1] + x, s * p[..., 0] + c * p[..., 1] + y], axis=-1)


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
