"""The EKF's models: how the pose moves, what the sensors see, and their Jacobians.

State: the robot's pose in the world, x = [x, y, theta] (REP 103, theta wrapped).

Motion: one step is an arc of length d [m] turning by dtheta [rad] (from wheel odometry
increments, or from a commanded (v, w) held for dt: d = v dt, dtheta = w dt). It is the
exact arc of ``turtlelab.kinematics.integrate_pose`` with dt = 1, so

    x' = f(x, u),   u = [d, dtheta]
    F  = df/dx = kinematics.motion_jacobian_state(x, d, dtheta, 1)      (3, 3)
    V  = df/du = kinematics.motion_jacobian_control(x, d, dtheta, 1)    (3, 2)
    Q  = V M V^T,   M = diag(sigma_d^2, sigma_dtheta^2)                 the noise of u, mapped into x

Landmark (range and bearing of a post centre c = [c_x, c_y], seen from the LiDAR, which
sits at s_R = [o_x, o_y] in the robot frame):

    s_W      = [x, y] + R(theta) s_R                      the sensor in the world
    [dx, dy] = c - s_W,   q = dx^2 + dy^2
    h(x)     = [sqrt(q), atan2(dy, dx) - theta]           range [m], bearing [rad] in the sensor frame

IMU yaw (the IMU's attitude in its own frame, which differs from the world by a constant
offset fixed when the filter starts):  h(x) = theta - yaw_offset.

A Jacobian written by hand is checked against ``numerical_jacobian``, central differences
column by column:  df/dx_i ~ (f(x + eps e_i) - f(x - eps e_i)) / (2 eps).
"""

from __future__ import annotations

import math

import numpy as np

from ..frames import relative_pose, wrap_angle
from ..kinematics import integrate_pose, motion_jacobian_control, motion_jacobian_state

__all__ = [
    "arc_from_poses",
    "motion_model",
    "motion_jacobians",
    "landmark_measurement",
    "landmark_jacobian",
    "range_bearing_model",
    "yaw_measurement",
    "yaw_jacobian",
    "residual_range_bearing",
    "residual_angle",
    "numerical_jacobian",
]


def arc_from_poses(pose_before, pose_after) -> tuple[float, float]:
    """The arc (d [m], dtheta [rad]) that carries ``pose_before`` to ``pose_after``.

    Works in any frame (the odometry frame of a real robot included): the increment is
    taken in the frame of the first pose, [dx_R, dy_R, dtheta] = pose_before^-1 (+) pose_after.
    An arc of length d turning by dtheta ends at the chord
        [dx_R, dy_R] = d sinc(dtheta / 2) [cos(dtheta / 2), sin(dtheta / 2)],
    so  d = +-|chord| / sinc(dtheta / 2),  negative when the chord points backwards.
    The inverse of ``motion_model`` for increments that are arcs; otherwise (a sideways
    slide) the chord's projection on the mean heading is kept.
    """
    dx, dy, dtheta = relative_pose(pose_before, pose_after)
    half = 0.5 * dtheta
    along = dx * np.cos(half) + dy * np.sin(half)  # chord component along the mean heading
    shrink = np.sinc(half / np.pi)  # sin(half) / half
    return float(along / shrink), float(dtheta)


def motion_model(pose, d_m: float, dtheta_rad: float) -> np.ndarray:
    """x' = f(x, u): the pose after an arc of length ``d_m`` turning by ``dtheta_rad``."""
    return integrate_pose(pose, d_m, dtheta_rad, 1.0)


def motion_jacobians(pose, d_m: float, dtheta_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """(F, V): df/dx (3, 3) and df/du (3, 2) of ``motion_model`` at (pose, u = [d, dtheta])."""
    # with dt = 1 a velocity is the increment itself: v = d, w = dtheta
    return motion_jacobian_state(pose, d_m, dtheta_rad, 1.0), motion_jacobian_control(pose, d_m, dtheta_rad, 1.0)


def range_bearing_model(pose, landmarks_W, lidar_offset_R=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """(h (m, 2), H (m, 2, 3)): ``landmark_measurement`` and ``landmark_jacobian`` of m points (m, 2) at once.

    Post by post in Python floats: a filter step asks for a handful of posts, where each
    numpy call would cost more than the arithmetic it does.
    """
    x, y, theta = np.ravel(pose)[:3].tolist()
    o_x, o_y = np.ravel(lidar_offset_R).tolist()
    c, s = math.cos(theta), math.sin(theta)
    # the sensor s_W = [x, y] + R(theta) [o_x, o_y], and d[dx, dy]/dtheta = -dR/dtheta [o_x, o_y]
    sensor_x, sensor_y = x + (c * o_x - s * o_y), y + (s * o_x + c * o_y)
    ddx, ddy = s * o_x + c * o_y, -(c * o_x - s * o_y)
    h, H = [], []
    for post_x, post_y in np.reshape(landmarks_W, (-1, 2)).tolist():
        dx, dy = post_x - sensor_x, post_y - sensor_y  # [dx, dy] = c - s_W
        q = dx * dx + dy * dy
        r = math.sqrt(q)
        h += (r, wrap_angle(math.atan2(dy, dx) - theta))
        H += (-dx / r, -dy / r, (dx * ddx + dy * ddy) / r, dy / q, -dx / q, (dx * ddy - dy * ddx) / q - 1.0)
    return np.array(h).reshape(-1, 2), np.array(H).reshape(-1, 2, 3)


def landmark_measurement(pose, landmark_W, lidar_offset_R=(0.0, 0.0)) -> np.ndarray:
    """h(x) = [range [m], bearing [rad]] of the point ``landmark_W`` seen from the sensor.

    ``landmark_W`` (2,) gives h (2,); m points (m, 2) give their h stacked, (m, 2).
    """
    h, _ = range_bearing_model(pose, landmark_W, lidar_offset_R)
    return h.reshape(np.shape(landmark_W))


def landmark_jacobian(pose, landmark_W, lidar_offset_R=(0.0, 0.0)) -> np.ndarray:
    """H = dh/dx (2, 3) of ``landmark_measurement``; (m, 2, 3) for m points (m, 2).

    With [dx, dy] = c - s_W, q = dx^2 + dy^2 and r = sqrt(q):
        dr/dx = -dx/r,   dr/dy = -dy/r,   dr/dtheta = (dx ddx/dtheta + dy ddy/dtheta) / r
        db/dx =  dy/q,   db/dy = -dx/q,   db/dtheta = (dx ddy/dtheta - dy ddx/dtheta) / q - 1
    """
    _, H = range_bearing_model(pose, landmark_W, lidar_offset_R)
    return H.reshape(np.shape(landmark_W)[:-1] + (2, 3))


def yaw_measurement(pose, yaw_offset_rad: float = 0.0) -> np.ndarray:
    """h(x) = [theta - yaw_offset]: what the IMU's yaw reads at this pose, shape (1,)."""
    return np.array([wrap_angle(float(np.ravel(pose)[2]) - yaw_offset_rad)])


def yaw_jacobian(pose, yaw_offset_rad: float = 0.0) -> np.ndarray:
    """H = dh/dx = [[0, 0, 1]] of ``yaw_measurement``."""
    return np.array([[0.0, 0.0, 1.0]])


def residual_range_bearing(z, z_predicted) -> np.ndarray:
    """y = z - h(x) for [range, bearing], the bearing wrapped to (-pi, pi] (filterpy's ``residual`` hook).

    Also for k pairs stacked as [r_1, b_1, ..., r_k, b_k]: every bearing is wrapped.
    """
    y = np.asarray(z, dtype=float) - np.asarray(z_predicted, dtype=float)
    y[1::2] = wrap_angle(y[1::2])
    return y


def residual_angle(z, z_predicted) -> np.ndarray:
    """y = z - h(x) for angles, wrapped to (-pi, pi]."""
    return np.atleast_1d(wrap_angle(np.asarray(z, dtype=float) - np.asarray(z_predicted, dtype=float)))


def numerical_jacobian(f, x, eps: float = 1e-6, angle_rows=()) -> np.ndarray:
    """df/dx (m, n) of ``f`` at ``x`` (n,) by central differences; the outputs in ``angle_rows`` are angles.

    Column i is  (f(x + eps e_i) - f(x - eps e_i)) / (2 eps), with the difference of each
    angle row wrapped to (-pi, pi]: a heading that steps across +-pi changes by 2 eps, not 2 pi.
    """
    x = np.asarray(x, dtype=float)
    columns = []
    for i in range(x.size):
        step = np.zeros_like(x)
        step[i] = eps
        diff = np.asarray(f(x + step), dtype=float) - np.asarray(f(x - step), dtype=float)
        for row in angle_rows:
            diff[row] = wrap_angle(diff[row])
        columns.append(diff / (2.0 * eps))
    return np.column_stack(columns)
