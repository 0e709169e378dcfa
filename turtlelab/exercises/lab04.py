"""Lab 04's exercises: the EKF's pieces, written by the student.

4.1  F = df/dx of the exact arc                       (motion_jacobians(...)[0])
4.2  h(x) and H of a post's range and bearing, from the LiDAR 32 mm behind the axle
4.3  one EKF update with a range-bearing measurement  (checked against filterpy's EKF)
4.4  the NEES of one step                             (consistency.nees)

Each exercise lists the wrong answers students commonly give, as code, with the hint that
answer needs; the cases are chosen so that each of them gives itself away.
"""

from __future__ import annotations

import numpy as np

from ..frames import wrap_angle
from ..localisation import landmark_jacobian, landmark_measurement, motion_jacobians, nees, residual_range_bearing
from ..localisation._filterpy import ExtendedKalmanFilter
from ..spec import BURGER
from ._core import Case, Exercise, Mistake, same_answer

__all__ = ["EXERCISES"]

LIDAR_OFFSET_R = tuple(BURGER.lidar_offset_R)  # (-0.032, 0.0): the LiDAR in the robot frame [m]


def _pose(x, y, theta):
    return np.array([x, y, theta], dtype=float)


def _same_parts(expected, got, rtol: float = 1e-6, atol: float = 1e-9) -> bool:
    """Two answers made of parts (a tuple of arrays): each part equal, relative to its size."""
    if not isinstance(got, (tuple, list)) or len(got) != len(expected):
        return False
    for e, g in zip(expected, got):
        try:
            e, g = np.asarray(e, dtype=float), np.asarray(g, dtype=float)
        except (TypeError, ValueError):
            return False
        if e.shape != g.shape or not np.allclose(g, e, rtol=rtol, atol=atol, equal_nan=True):
            return False
    return True


# ----- 4.1 the motion Jacobian F ---------------------------------------------------------------


def _motion_jacobian(pose, d_m, dtheta_rad):
    return motion_jacobians(pose, d_m, dtheta_rad)[0]


def _F(dx_dtheta, dy_dtheta):
    return np.array([[1.0, 0.0, dx_dtheta], [0.0, 1.0, dy_dtheta], [0.0, 0.0, 1.0]])


def _F_euler(pose, d_m, dtheta_rad):
    theta = pose[2]
    return _F(-d_m * np.sin(theta), d_m * np.cos(theta))


def _F_end_heading(pose, d_m, dtheta_rad):
    theta = pose[2] + dtheta_rad
    return _F(-d_m * np.sin(theta), d_m * np.cos(theta))


def _F_no_sinc(pose, d_m, dtheta_rad):
    mid = pose[2] + 0.5 * dtheta_rad
    return _F(-d_m * np.sin(mid), d_m * np.cos(mid))


def _F_wrong_sign(pose, d_m, dtheta_rad):
    F = _motion_jacobian(pose, d_m, dtheta_rad)
    F[:2, 2] *= -1.0
    return F


def _F_divides_by_dtheta(pose, d_m, dtheta_rad):
    theta = float(pose[2])
    # x' = x + d/dtheta (sin(theta + dtheta) - sin theta): a ZeroDivisionError when driving straight
    scale = float(d_m) / float(dtheta_rad)
    return _F(scale * (np.cos(theta + dtheta_rad) - np.cos(theta)), scale * (np.sin(theta + dtheta_rad) - np.sin(theta)))


MOTION_JACOBIAN = Exercise(
    "4.1",
    "the motion Jacobian F of the exact arc",
    reference=_motion_jacobian,
    cases=[
        Case((_pose(0.8, 0.6, 2.9), 0.016, 0.25), "one 0.1 s step at 0.16 m/s, 2.5 rad/s"),
        Case((_pose(0.0, 0.0, 0.0), 0.05, 0.0), "dtheta = 0: a straight step"),
        Case((_pose(1.0, -0.5, np.pi / 2), 0.03, 0.0), "straight, facing +y"),
        Case((_pose(0.0, 0.0, 0.7), 0.08, 1.2), "a sharp turn, where the sinc matters"),
        Case((_pose(0.3, 0.2, 3.1), 0.03, 0.4), "turning across theta = +pi"),
        Case((_pose(0.3, 0.2, -3.1), 0.03, -0.4), "turning clockwise across -pi"),
        Case((_pose(0.0, 0.0, 1.0), 0.0, 0.5), "turning on the spot (d = 0)"),
        Case((_pose(2.0, 1.0, -2.0), -0.04, 0.3), "reversing"),
        Case((_pose(0.0, 0.0, -1.2), 0.05, 1e-9), "nearly straight"),
    ],
    arg_names=("pose", "d_m", "dtheta_rad"),
    mistakes=[
        Mistake(
            "euler step",
            "that is the Jacobian of the Euler step (x' = x + d cos(theta)): the exact arc leaves along the mean "
            "heading theta + dtheta/2 and its chord is d sinc(dtheta/2), so F[0, 2] = -d sinc(dtheta/2) sin(theta + dtheta/2).",
            _F_euler,
        ),
        Mistake(
            "end heading",
            "you used the heading after the step, theta + dtheta: the chord of the arc points along the mean heading theta + dtheta/2.",
            _F_end_heading,
        ),
        Mistake(
            "no sinc",
            "the heading theta + dtheta/2 is right, but the chord of an arc of length d is shorter than d: multiply by sinc(dtheta/2) = sin(dtheta/2) / (dtheta/2).",
            _F_no_sinc,
        ),
        Mistake(
            "wrong sign",
            "the signs of the theta column are swapped: d/dtheta of d cos(.) is -d sin(.), so F[0, 2] < 0 when the robot faces +y.",
            _F_wrong_sign,
        ),
        Mistake(
            "divides by dtheta",
            "with dtheta = 0 (driving straight) d / dtheta is 0/0: write the arc with the sinc (np.sinc(x) = sin(pi x)/(pi x) is 1 at 0), "
            "or use the straight-line limit F[0, 2] = -d sin(theta), F[1, 2] = d cos(theta) when |dtheta| is tiny.",
            _F_divides_by_dtheta,
        ),
    ],
    points=2,
)


# ----- 4.2 the measurement h(x) and its Jacobian H ----------------------------------------------


def _range_bearing(pose, post_W, lidar_offset_R=LIDAR_OFFSET_R):
    return landmark_measurement(pose, post_W, lidar_offset_R), landmark_jacobian(pose, post_W, lidar_offset_R)


def _rb_no_offset(pose, post_W, lidar_offset_R=LIDAR_OFFSET_R):
    return _range_bearing(pose, post_W, (0.0, 0.0))


def _rb_offset_backwards(pose, post_W, lidar_offset_R=LIDAR_OFFSET_R):
    return _range_bearing(pose, post_W, (-lidar_offset_R[0], -lidar_offset_R[1]))


def _rb_offset_not_rotated(pose, post_W, lidar_offset_R=LIDAR_OFFSET_R):
    # s_W = [x, y] + s_R, as if the robot always faced +x
    x, y, theta = pose
    sensor_W = np.array([x, y]) + np.asarray(lidar_offset_R)
    dx, dy = np.asarray(post_W) - sensor_W
    q = dx * dx + dy * dy
    h = np.array([np.sqrt(q), wrap_angle(np.arctan2(dy, dx) - theta)])
    H = np.array([[-dx / np.sqrt(q), -dy / np.sqrt(q), 0.0], [dy / q, -dx / q, -1.0]])
    return h, H


def _rb_world_bearing(pose, post_W, lidar_offset_R=LIDAR_OFFSET_R):
    h, H = _range_bearing(pose, post_W, lidar_offset_R)
    h[1] = wrap_angle(h[1] + pose[2])
    H[1, 2] += 1.0
    return h, H


def _rb_unwrapped(pose, post_W, lidar_offset_R=LIDAR_OFFSET_R):
    h, H = _range_bearing(pose, post_W, lidar_offset_R)
    c, s = np.cos(pose[2]), np.sin(pose[2])
    sensor_W = pose[:2] + np.array([c * lidar_offset_R[0] - s * lidar_offset_R[1], s * lidar_offset_R[0] + c * lidar_offset_R[1]])
    dx, dy = np.asarray(post_W) - sensor_W
    h[1] = np.arctan2(dy, dx) - pose[2]
    return h, H


def _rb_landmark_sign(pose, post_W, lidar_offset_R=LIDAR_OFFSET_R):
    h, H = _range_bearing(pose, post_W, lidar_offset_R)
    H[:, :2] *= -1.0  # the derivative with respect to the post, not the robot
    return h, H


def _rb_H_without_offset(pose, post_W, lidar_offset_R=LIDAR_OFFSET_R):
    h, _ = _range_bearing(pose, post_W, lidar_offset_R)
    _, H = _range_bearing(pose, post_W, (0.0, 0.0))
    return h, H


def _rb_degrees(pose, post_W, lidar_offset_R=LIDAR_OFFSET_R):
    h, H = _range_bearing(pose, post_W, lidar_offset_R)
    h[1] = np.degrees(h[1])
    return h, H


RANGE_BEARING = Exercise(
    "4.2",
    "range and bearing to a post, h(x), and its Jacobian H",
    reference=_range_bearing,
    cases=[
        Case((_pose(1.0, 1.0, np.pi / 2), np.array([1.0, 2.9]), LIDAR_OFFSET_R), "a post 1.9 m straight ahead"),
        Case((_pose(0.8, 0.6, 2.9), np.array([0.0, 1.5]), LIDAR_OFFSET_R), "a post ahead on the left"),
        Case((_pose(0.5, 0.5, 0.3), np.array([1.5, -0.2]), LIDAR_OFFSET_R), "a post ahead on the right"),
        Case((_pose(0.0, 0.0, 3.0), np.array([-1.0, -0.2]), LIDAR_OFFSET_R), "atan2(dy, dx) - theta leaves (-pi, pi]"),
        Case((_pose(1.0, 0.0, -3.1), np.array([-0.5, 0.1]), LIDAR_OFFSET_R), "theta near -pi"),
        Case((_pose(0.0, 0.0, 0.0), np.array([-1.0, 0.05]), LIDAR_OFFSET_R), "a post behind: bearing near +-180 deg"),
        Case((_pose(0.2, -0.3, 1.0), np.array([1.0, 1.0]), (0.05, -0.02)), "a sensor mounted off the centre line"),
        Case((_pose(0.2, -0.3, 1.0), np.array([1.0, 1.0]), (0.0, 0.0)), "a sensor on the axle"),
    ],
    arg_names=("pose", "post_W", "lidar_offset_R"),
    mistakes=[
        Mistake(
            "offset forgotten",
            "the LiDAR sits 32 mm behind the axle: measure from s_W = [x, y] + R(theta) s_R, not from [x, y] "
            "(and the theta column of H then picks up d s_W / d theta).",
            _rb_no_offset,
        ),
        Mistake(
            "offset backwards",
            "the sensor is at [x, y] + R(theta) s_R (s_R = (-0.032, 0): behind the axle); you moved it the other way.",
            _rb_offset_backwards,
        ),
        Mistake(
            "offset not rotated",
            "s_R is in the robot frame: rotate it into the world, s_W = [x, y] + R(theta) s_R, before you add it "
            "(so it also enters H's theta column).",
            _rb_offset_not_rotated,
        ),
        Mistake(
            "world bearing",
            "the bearing is seen from the robot: atan2(dy, dx) - theta, and so H[1, 2] has the extra -1.",
            _rb_world_bearing,
        ),
        Mistake(
            "bearing not wrapped",
            "wrap the bearing to (-pi, pi]: atan2(dy, dx) - theta can leave that interval (use turtlelab.wrap_angle).",
            _rb_unwrapped,
        ),
        Mistake(
            "H sign",
            "H is the derivative with respect to the robot's pose: moving the robot by +dx shortens dx = c_x - s_x, "
            "so dr/dx = -dx/r and db/dx = +dy/q; you took it with respect to the post.",
            _rb_landmark_sign,
        ),
        Mistake(
            "H without the offset",
            "h uses the sensor's position, but your H's theta column does not: turning the robot swings the sensor "
            "around the axle, d[dx, dy]/dtheta = -dR/dtheta s_R.",
            _rb_H_without_offset,
        ),
        Mistake("degrees", "the bearing must be in radians, not degrees.", _rb_degrees),
    ],
    compare=_same_parts,
    points=3,
)


# ----- 4.3 one EKF update ---------------------------------------------------------------------


def _ekf_update(x, P, z, post_W, R, lidar_offset_R=LIDAR_OFFSET_R):
    """filterpy's EKF update (Joseph form), with the bearing innovation wrapped: the package's filter."""
    ekf = ExtendedKalmanFilter(dim_x=3, dim_z=2)
    ekf.x, ekf.P = np.array(x, dtype=float), np.array(P, dtype=float)
    args = (np.asarray(post_W, dtype=float), lidar_offset_R)
    ekf.update(np.asarray(z, dtype=float), HJacobian=landmark_jacobian, Hx=landmark_measurement, R=np.asarray(R, dtype=float), args=args, hx_args=args, residual=residual_range_bearing)
    x_new = np.array(ekf.x, dtype=float)
    x_new[2] = wrap_angle(x_new[2])
    return x_new, np.array(ekf.P, dtype=float)


def _update_with(x, P, z, post_W, R, lidar_offset_R, *, wrap_y=True, flip_y=False, with_R=True, invert_S=True, P_rule="right", wrap_x=True):
    """The textbook update, with one piece changed at a time to write the common mistakes."""
    x, P, R = np.asarray(x, dtype=float), np.asarray(P, dtype=float), np.asarray(R, dtype=float)
    h = landmark_measurement(x, post_W, lidar_offset_R)
    H = landmark_jacobian(x, post_W, lidar_offset_R)
    y = np.asarray(z, dtype=float) - h
    if flip_y:
        y = -y
    if wrap_y:
        y[1] = wrap_angle(y[1])
    S = H @ P @ H.T + (R if with_R else 0.0)
    K = P @ H.T @ (np.linalg.inv(S) if invert_S else S)
    x_new = x + K @ y
    if wrap_x:
        x_new[2] = wrap_angle(x_new[2])
    if P_rule == "right":
        P_new = (np.eye(3) - K @ H) @ P
    elif P_rule == "unchanged":
        P_new = P.copy()
    else:  # "no P": P - K H
        P_new = P - K @ H
    return x_new, P_new


def _mistake_update(**changes):
    return lambda x, P, z, post_W, R, lidar_offset_R=LIDAR_OFFSET_R: _update_with(x, P, z, post_W, R, lidar_offset_R, **changes)


_P0 = np.diag([0.05**2, 0.05**2, 0.05**2])
_P_CORRELATED = np.array([[0.0025, 0.0012, 0.0004], [0.0012, 0.0016, -0.0003], [0.0004, -0.0003, 0.0030]])
_R = np.diag([0.015**2, 0.01**2])


def _z_near(pose, post_W, d_range_m, d_bearing_rad, lidar_offset_R=LIDAR_OFFSET_R):
    """A measurement near what the pose predicts: h(x) + [d_range, d_bearing], the bearing wrapped."""
    h = landmark_measurement(pose, post_W, lidar_offset_R)
    return np.array([h[0] + d_range_m, wrap_angle(h[1] + d_bearing_rad)])


_x_ahead = _pose(0.5, 0.5, 0.2)
_x_behind = _pose(0.0, 0.0, 0.0)
_x_near_pi = _pose(1.0, 1.0, 3.13)
EKF_UPDATE = Exercise(
    "4.3",
    "one EKF update with a post's range and bearing",
    reference=_ekf_update,
    cases=[
        Case((_x_ahead, _P0, _z_near(_x_ahead, [1.8, 0.9], 0.03, 0.02), np.array([1.8, 0.9]), _R), "a post ahead, seen a little farther and to the left"),
        Case((_x_ahead, _P0, _z_near(_x_ahead, [1.8, 0.9], 0.0, 0.0), np.array([1.8, 0.9]), _R), "z = h(x): the pose stays, P shrinks"),
        Case((_x_ahead, _P_CORRELATED, _z_near(_x_ahead, [0.6, 1.7], -0.04, 0.03), np.array([0.6, 1.7]), _R), "a correlated P"),
        Case((_x_behind, _P0, _z_near(_x_behind, [-1.2, 0.005], 0.01, 0.03), np.array([-1.2, 0.005]), _R), "a post behind: z and h(x) on either side of +-pi"),
        Case((_x_near_pi, _P0, _z_near(_x_near_pi, [2.0, 1.6], 0.0, -0.06), np.array([2.0, 1.6]), _R), "the update turns theta across +pi"),
        Case((_x_ahead, _P0, _z_near(_x_ahead, [1.8, 0.9], 0.05, -0.04), np.array([1.8, 0.9]), np.diag([1.0, 1.0])), "a very noisy sensor: R much larger than P"),
        Case((_x_ahead, _P0, _z_near(_x_ahead, [1.8, 0.9], 0.05, -0.04, (0.0, 0.0)), np.array([1.8, 0.9]), _R, (0.0, 0.0)), "a sensor on the axle"),
    ],
    arg_names=("x", "P", "z", "post_W", "R", "lidar_offset_R"),
    mistakes=[
        Mistake(
            "innovation not wrapped",
            "wrap the bearing of the innovation, y[1] = wrap_angle(z[1] - h[1]): a post seen at +179 deg and predicted "
            "at -179 deg is 2 deg off, not 358.",
            _mistake_update(wrap_y=False),
        ),
        Mistake("innovation sign", "the innovation is y = z - h(x), measured minus predicted; yours is the other way round.", _mistake_update(flip_y=True)),
        Mistake("R left out", "S = H P H^T + R: without R the filter trusts the measurement completely.", _mistake_update(with_R=False)),
        Mistake("S not inverted", "the gain is K = P H^T S^-1: invert S (np.linalg.inv(S), or np.linalg.solve).", _mistake_update(invert_S=False)),
        Mistake("P not updated", "a measurement makes the filter surer: P+ = (I - K H) P, not the P you started with.", _mistake_update(P_rule="unchanged")),
        Mistake("P update without P", "P+ = (I - K H) P: the product with P on the right is missing (you wrote P - K H).", _mistake_update(P_rule="no P")),
        Mistake("theta not wrapped", "after x+ = x + K y, wrap the heading x+[2] to (-pi, pi] again.", _mistake_update(wrap_x=False)),
    ],
    compare=_same_parts,
    points=3,
)


# ----- 4.4 NEES -------------------------------------------------------------------------------


def _nees_one(x_true, x_est, P):
    return float(nees(np.asarray(x_true)[None], np.asarray(x_est)[None], np.asarray(P)[None])[0])


def _error(x_true, x_est, wrap=True):
    e = np.asarray(x_true, dtype=float) - np.asarray(x_est, dtype=float)
    if wrap:
        e[2] = wrap_angle(e[2])
    return e


def _nees_times_P(x_true, x_est, P):
    e = _error(x_true, x_est)
    return float(e @ np.asarray(P) @ e)


def _nees_unwrapped(x_true, x_est, P):
    e = _error(x_true, x_est, wrap=False)
    return float(e @ np.linalg.solve(P, e))


def _nees_root(x_true, x_est, P):
    return float(np.sqrt(_nees_one(x_true, x_est, P)))


def _nees_diagonal(x_true, x_est, P):
    e = _error(x_true, x_est)
    return float(np.sum(e**2 / np.diag(P)))


def _nees_position_only(x_true, x_est, P):
    e = _error(x_true, x_est)[:2]
    return float(e @ np.linalg.solve(np.asarray(P)[:2, :2], e))


NEES = Exercise(
    "4.4",
    "the NEES of one step",
    reference=_nees_one,
    cases=[
        Case((_pose(1.0, 1.0, 0.5), _pose(1.0, 1.0, 0.5), _P0), "no error at all"),
        Case((_pose(1.0, 1.0, 0.5), _pose(0.95, 1.02, 0.45), _P0), "an error of about one sigma in each"),
        Case((_pose(1.0, 1.0, 0.5), _pose(0.97, 1.01, 0.52), _P_CORRELATED), "a correlated P"),
        Case((_pose(0.2, 0.1, 3.13), _pose(0.21, 0.1, -3.13), _P0), "headings either side of +-pi"),
        Case((_pose(0.0, 0.0, 0.0), _pose(0.2, -0.1, 0.0), np.diag([1e-4, 1e-4, 1e-4])), "an overconfident filter: a large error, a small P"),
        Case((_pose(0.0, 0.0, 1.0), _pose(0.0, 0.0, 1.1), np.diag([0.01, 0.01, 0.0025])), "a heading error only"),
    ],
    arg_names=("x_true", "x_est", "P"),
    mistakes=[
        Mistake("P instead of its inverse", "NEES = e^T P^-1 e: divide by the covariance (np.linalg.solve(P, e)), do not multiply by it.", _nees_times_P),
        Mistake("heading error not wrapped", "wrap the heading error e[2] = wrap_angle(theta_true - theta_est): 3.13 and -3.13 rad are 0.02 rad apart.", _nees_unwrapped),
        Mistake("square root", "the NEES is the squared Mahalanobis distance, e^T P^-1 e, with no square root.", _nees_root),
        Mistake("diagonal only", "use the whole P: e^T P^-1 e, not sum(e_i^2 / P_ii), which ignores the correlations.", _nees_diagonal),
        Mistake("position only", "the state has three parts: e = [dx, dy, dtheta] and the whole 3 x 3 P.", _nees_position_only),
    ],
    compare=lambda expected, got: same_answer(expected, got, atol=1e-6 * max(1.0, abs(expected))),
    points=2,
)


EXERCISES = [MOTION_JACOBIAN, RANGE_BEARING, EKF_UPDATE, NEES]
