"""Differential-drive (unicycle) kinematics of the Burger, with the Jacobians an EKF needs.

Body velocities (v, w) and wheels, with half-track L and wheel radius r (the report's
section 3.1):

    r * phi_dot_r = v + L * w          v = r * (phi_dot_r + phi_dot_l) / 2
    r * phi_dot_l = v - L * w          w = r * (phi_dot_r - phi_dot_l) / (2 L)

Pose integration over a step dt at constant (v, w) is exact: the robot drives an arc.

    theta' = theta + w dt
    x'     = x + v/w (sin theta' - sin theta)          (w != 0)
    y'     = y - v/w (cos theta' - cos theta)
    x'     = x + v dt cos theta,  y' = y + v dt sin theta    (w = 0, the limit)
"""

from __future__ import annotations

import math

import numpy as np

from .frames import wrap_angle
from .spec import BURGER

__all__ = [
    "unicycle_to_wheels",
    "wheels_to_unicycle",
    "wheel_speeds_to_angular",
    "wheel_speeds_to_linear",
    "integrate_pose",
    "integrate_poses",
    "motion_jacobian_state",
    "motion_jacobian_control",
]

# Below this |w dt| the derivative of the arc terms is taken from their series.
_SMALL_TURN_RAD = 1e-6


def unicycle_to_wheels(v_mps, w_radps, half_track_m: float = BURGER.half_track_m):
    """Wheel surface speeds (v_left, v_right) [m/s] for body velocities (v, w)."""
    return v_mps - half_track_m * w_radps, v_mps + half_track_m * w_radps


def wheels_to_unicycle(v_left_mps, v_right_mps, half_track_m: float = BURGER.half_track_m):
    """Body velocities (v [m/s], w [rad/s]) for wheel surface speeds (v_left, v_right)."""
    return 0.5 * (v_right_mps + v_left_mps), (v_right_mps - v_left_mps) / (2.0 * half_track_m)


def wheel_speeds_to_angular(v_left_mps, v_right_mps, wheel_radius_m: float = BURGER.wheel_radius_m):
    """Wheel angular speeds (phi_dot_left, phi_dot_right) [rad/s] from surface speeds [m/s]."""
    return v_left_mps / wheel_radius_m, v_right_mps / wheel_radius_m


def wheel_speeds_to_linear(phi_dot_left, phi_dot_right, wheel_radius_m: float = BURGER.wheel_radius_m):
    """Wheel surface speeds [m/s] from wheel angular speeds (phi_dot_left, phi_dot_right) [rad/s]."""
    return wheel_radius_m * phi_dot_left, wheel_radius_m * phi_dot_right


def _arc_terms(theta, dtheta):
    """(a, b) with  dx = d * a,  dy = d * b  for an arc of length d turning by dtheta from theta.

    a = (sin(theta + dtheta) - sin theta) / dtheta = cos(theta + dtheta/2) * sinc(dtheta/2)
    b = (cos theta - cos(theta + dtheta)) / dtheta = sin(theta + dtheta/2) * sinc(dtheta/2)
    The chord leaves along the mean heading; the sinc form has no 0/0 at dtheta = 0.
    """
    if isinstance(theta, float) and isinstance(dtheta, float):  # one arc (a filter step): math, not numpy's per-call cost
        mid, half_turn = theta + 0.5 * dtheta, math.pi * (dtheta / (2.0 * math.pi))  # as np.sinc forms it: the same bits
        shrink = math.sin(half_turn) / half_turn if half_turn != 0.0 else 1.0
        return math.cos(mid) * shrink, math.sin(mid) * shrink
    mid = np.asarray(theta, dtype=float) + 0.5 * np.asarray(dtheta, dtype=float)
    shrink = np.sinc(np.asarray(dtheta, dtype=float) / (2.0 * np.pi))  # np.sinc(x) = sin(pi x)/(pi x)
    return np.cos(mid) * shrink, np.sin(mid) * shrink


def integrate_pose(pose, v_mps: float, w_radps: float, dt_s: float) -> np.ndarray:
    """The pose after driving (v, w) for dt seconds from ``pose`` = [x, y, theta]: an exact arc."""
    x, y, theta = pose
    dtheta = w_radps * dt_s
    a, b = _arc_terms(theta, dtheta)
    distance = v_mps * dt_s
    return np.array([x + distance * float(a), y + distance * float(b), wrap_angle(theta + dtheta)])


def integrate_poses(pose, distances_m: np.ndarray, dthetas_rad: np.ndarray) -> np.ndarray:
    """Poses after a sequence of arcs, vectorised: (n, 3) array of the pose after each arc.

    Arc k has length ``distances_m[k]`` and turns by ``dthetas_rad[k]``; each is exact.
    """
    x, y, theta = pose
    dthetas_rad = np.asarray(dthetas_rad, dtype=float)
    headings_after = theta + np.cumsum(dthetas_rad)
    headings_before = headings_after - dthetas_rad
    a, b = _arc_terms(headings_before, dthetas_rad)
    xs = x + np.cumsum(distances_m * a)
    ys = y + np.cumsum(distances_m * b)
    return np.column_stack([xs, ys, wrap_angle(headings_after)])


def motion_jacobian_state(pose, v_mps: float, w_radps: float, dt_s: float) -> np.ndarray:
    """F = d f / d [x, y, theta] of ``integrate_pose``, a (3, 3) matrix.

    With d = v dt and the arc terms a(theta), b(theta):   x' = x + d a,  y' = y + d b, so
    dx'/dtheta = d * da/dtheta = -d * b   and   dy'/dtheta = d * db/dtheta = d * a.
    """
    theta = pose[2]
    a, b = _arc_terms(theta, w_radps * dt_s)
    d = v_mps * dt_s
    return np.array([[1.0, 0.0, -d * float(b)], [0.0, 1.0, d * float(a)], [0.0, 0.0, 1.0]])


def motion_jacobian_control(pose, v_mps: float, w_radps: float, dt_s: float) -> np.ndarray:
    """V = d f / d [v, w] of ``integrate_pose``, a (3, 2) matrix (maps control noise into the state).

    dx'/dv = dt a, dy'/dv = dt b. For w: with dtheta = w dt,
      d a / d dtheta = (cos(theta + dtheta) - a) / dtheta,  d b / d dtheta = (sin(theta + dtheta) - b) / dtheta,
    so dx'/dw = v dt^2 (cos(theta') - a) / dtheta,  dy'/dw = v dt^2 (sin(theta') - b) / dtheta;
    near dtheta = 0 these tend to -v dt^2 sin(theta) / 2 and v dt^2 cos(theta) / 2.
    """
    theta = pose[2]
    dtheta = w_radps * dt_s
    a, b = (float(t) for t in _arc_terms(theta, dtheta))
    if abs(dtheta) < _SMALL_TURN_RAD:
        da, db = -0.5 * np.sin(theta + 0.5 * dtheta), 0.5 * np.cos(theta + 0.5 * dtheta)
    else:
        da = (np.cos(theta + dtheta) - a) / dtheta
        db = (np.sin(theta + dtheta) - b) / dtheta
    return np.array(
        [
            [dt_s * a, v_mps * dt_s**2 * da],
            [dt_s * b, v_mps * dt_s**2 * db],
            [0.0, dt_s],
        ]
    )
