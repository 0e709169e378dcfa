"""Lab 01's exercises: the rotation R_z(theta), the two frame transforms, a LiDAR beam in the world.

Each reference is the package's own code (``turtlelab.frames``, ``turtlelab.readings.Scan``);
each mistake is a wrong answer students write, as code, with the hint it needs.
"""

from __future__ import annotations

import math

import numpy as np

from ..frames import robot_to_world, rotation, world_to_robot
from ..readings import Scan
from ..spec import BURGER, LDS01
from ._core import Case, Exercise, Mistake

__all__ = ["EXERCISES", "beam_to_world_reference"]

PI = math.pi


def _c_s(theta_rad):
    return math.cos(theta_rad), math.sin(theta_rad)


# ----- 1.1 R_z(theta) -----------------------------------------------------------------------------
def _rot_transposed(theta_rad):
    return rotation(theta_rad).T


def _rot_degrees(theta_rad):
    return rotation(math.radians(theta_rad))


def _rot_flat(theta_rad):
    return rotation(theta_rad).ravel()


def _rot_sin_cos_swapped(theta_rad):
    c, s = _c_s(theta_rad)
    return np.array([[s, -c], [c, s]])


ROT_Z = Exercise(
    "1.1",
    "the rotation matrix R_z(θ)",
    reference=rotation,
    cases=[
        Case((0.0,), "no turn: the identity"),
        Case((PI / 6,), "30° to the left"),
        Case((PI / 2,), "facing +y"),
        Case((-PI / 2,), "facing -y"),
        Case((PI,), "facing backward"),
        Case((-3 * PI / 4,), "back and to the right"),
        Case((2.9,), "just short of π"),
        Case((3.3,), "past π: the same heading as 3.3 - 2π"),
        Case((-7.0,), "more than a full turn clockwise"),
        Case((2 * PI,), "a full turn: the identity again"),
    ],
    arg_names=("theta_rad",),
    mistakes=[
        Mistake(
            "transposed",
            "your matrix is the transpose of R_z(θ): the robot's x axis (cos θ, sin θ) is the FIRST COLUMN, so the top row is [cos θ, -sin θ].",
            _rot_transposed,
        ),
        Mistake(
            "degrees",
            "theta_rad is already in radians: pass it to np.cos and np.sin as it is, without math.radians or a factor π/180.",
            _rot_degrees,
        ),
        Mistake(
            "flat",
            "return the (2, 2) matrix, np.array([[cos, -sin], [sin, cos]]), not four numbers in a row.",
            _rot_flat,
        ),
        Mistake(
            "sin-cos-swapped",
            "cos θ belongs on the diagonal and sin θ off it: at θ = 0 the matrix must be the identity.",
            _rot_sin_cos_swapped,
        ),
    ],
    points=2,
)


# ----- 1.2 world -> robot -------------------------------------------------------------------------
def _w2r_not_transposed(p_W, pose_WR):
    return rotation(pose_WR[2]) @ (np.asarray(p_W, dtype=float) - np.asarray(pose_WR[:2], dtype=float))


def _w2r_rotate_first(p_W, pose_WR):
    return rotation(pose_WR[2]).T @ np.asarray(p_W, dtype=float) - np.asarray(pose_WR[:2], dtype=float)


def _w2r_no_translation(p_W, pose_WR):
    return rotation(pose_WR[2]).T @ np.asarray(p_W, dtype=float)


def _w2r_no_rotation(p_W, pose_WR):
    return np.asarray(p_W, dtype=float) - np.asarray(pose_WR[:2], dtype=float)


def _w2r_reversed_difference(p_W, pose_WR):
    return rotation(pose_WR[2]).T @ (np.asarray(pose_WR[:2], dtype=float) - np.asarray(p_W, dtype=float))


_POSE_UP = (1.0, 2.0, PI / 2)
_FRAME_CASES_W = [
    Case(((1.0, 3.0), _POSE_UP), "the robot faces +y: one metre straight ahead"),
    Case(((0.0, 2.0), _POSE_UP), "one metre to its left"),
    Case(((1.8, 1.4), _POSE_UP), "behind it, to the right"),
    Case(((1.0, 2.0), _POSE_UP), "the goal is where the robot stands"),
    Case(((0.5, -0.2), (0.0, 0.0, 0.0)), "the robot at the origin, facing +x"),
    Case(((0.2, 0.9), (-0.5, 0.3, 3.0)), "facing almost backward (θ = 3.0)"),
    Case(((2.0, -1.5), (2.0, -1.0, -2.5)), "facing back-right (θ = -2.5)"),
    Case(((-1.0, 0.5), (0.4, 0.1, PI)), "facing -x (θ = π)"),
    Case(((1.2, 0.7), (0.3, 0.2, -PI / 4)), "facing 45° to the right"),
]

WORLD_TO_ROBOT = Exercise(
    "1.2",
    "a world point in the robot frame",
    reference=world_to_robot,
    cases=_FRAME_CASES_W,
    arg_names=("p_W", "pose_WR"),
    mistakes=[
        Mistake(
            "not-transposed",
            "from the world INTO the robot frame the rotation is R_z(θ) transposed, R_z(θ)ᵀ (p_W - t): R_z(θ) itself turns the other way.",
            _w2r_not_transposed,
        ),
        Mistake(
            "rotated-before-subtracting",
            "subtract the robot's position first, then rotate: R_z(θ)ᵀ (p_W - t), not R_z(θ)ᵀ p_W - t.",
            _w2r_rotate_first,
        ),
        Mistake(
            "no-translation",
            "the robot is not at the origin: subtract its position (x, y) from p_W before you rotate.",
            _w2r_no_translation,
        ),
        Mistake(
            "no-rotation",
            "the robot's frame turns with it: rotate the difference p_W - t by R_z(θ)ᵀ, using θ = pose_WR[2].",
            _w2r_no_rotation,
        ),
        Mistake(
            "reversed-difference",
            "the vector points FROM the robot TO the point: p_W - t, not t - p_W.",
            _w2r_reversed_difference,
        ),
    ],
    points=2,
)


# ----- 1.3 robot -> world -------------------------------------------------------------------------
def _r2w_transposed(p_R, pose_WR):
    return rotation(pose_WR[2]).T @ np.asarray(p_R, dtype=float) + np.asarray(pose_WR[:2], dtype=float)


def _r2w_translate_first(p_R, pose_WR):
    return rotation(pose_WR[2]) @ (np.asarray(p_R, dtype=float) + np.asarray(pose_WR[:2], dtype=float))


def _r2w_subtracted(p_R, pose_WR):
    return rotation(pose_WR[2]) @ np.asarray(p_R, dtype=float) - np.asarray(pose_WR[:2], dtype=float)


def _r2w_no_translation(p_R, pose_WR):
    return rotation(pose_WR[2]) @ np.asarray(p_R, dtype=float)


def _r2w_no_rotation(p_R, pose_WR):
    return np.asarray(p_R, dtype=float) + np.asarray(pose_WR[:2], dtype=float)


ROBOT_TO_WORLD = Exercise(
    "1.3",
    "a robot-frame point in the world",
    reference=robot_to_world,
    cases=[
        Case(((1.0, 0.0), _POSE_UP), "one metre ahead of a robot facing +y"),
        Case(((0.0, 1.0), _POSE_UP), "one metre to its left"),
        Case(((-0.6, -0.8), _POSE_UP), "behind it, to the right"),
        Case(((0.0, 0.0), _POSE_UP), "the robot's own position"),
        Case(((0.5, -0.2), (0.0, 0.0, 0.0)), "the robot at the origin, facing +x"),
        Case(((0.7, 0.6), (-0.5, 0.3, 3.0)), "facing almost backward (θ = 3.0)"),
        Case(((0.3, -0.4), (2.0, -1.0, -2.5)), "facing back-right (θ = -2.5)"),
        Case(((1.4, -0.4), (0.4, 0.1, PI)), "facing -x (θ = π)"),
        Case(((0.9, 0.2), (0.3, 0.2, -PI / 4)), "facing 45° to the right"),
    ],
    arg_names=("p_R", "pose_WR"),
    mistakes=[
        Mistake(
            "transposed",
            "from the robot frame OUT to the world the rotation is R_z(θ) itself: R_z(θ) p_R + t (the transpose is for the way in).",
            _r2w_transposed,
        ),
        Mistake(
            "translated-before-rotating",
            "rotate the robot-frame point first, then add the robot's position: R_z(θ) p_R + t, not R_z(θ) (p_R + t).",
            _r2w_translate_first,
        ),
        Mistake(
            "subtracted-position",
            "on the way out, ADD the robot's position t = (x, y): the inverse of subtracting it on the way in.",
            _r2w_subtracted,
        ),
        Mistake(
            "no-translation",
            "the robot is not at the origin: add its position (x, y) after rotating.",
            _r2w_no_translation,
        ),
        Mistake(
            "no-rotation",
            "the robot's axes are turned by θ in the world: rotate p_R by R_z(θ) before adding the position.",
            _r2w_no_rotation,
        ),
    ],
    points=1,
)


# ----- 1.4 a LiDAR beam in the world --------------------------------------------------------------
LIDAR_OFFSET_R = np.asarray(BURGER.lidar_offset_R, dtype=float)  # (-0.032, 0): 32 mm behind the axle


def beam_to_world_reference(range_m, angle_rad, pose_WR):
    """The world point (2,) of one LiDAR return, NaN (2,) for an invalid range: the package's Scan does it."""
    scan = Scan(np.array([range_m], dtype=float), angle_rad, 1.0, LDS01.range_min_m, LDS01.range_max_m, 0.0, BURGER.lidar_offset_R)
    points = scan.points_world(pose_WR)
    return points[0] if len(points) else np.full(2, np.nan)


def _beam(range_m, angle_rad, pose_WR, *, offset_R=LIDAR_OFFSET_R, offset_in_world=False, angle_sign=1.0, degrees=False, rotate=True, check_valid=True):
    """One beam to the world, with switches that make the listed mistakes."""
    if check_valid and not (math.isfinite(range_m) and LDS01.range_min_m <= range_m <= LDS01.range_max_m):
        return np.full(2, np.nan)
    alpha = angle_sign * (math.radians(angle_rad) if degrees else angle_rad)
    p_S = range_m * np.array([math.cos(alpha), math.sin(alpha)])
    R = rotation(pose_WR[2]) if rotate else np.eye(2)
    t = np.asarray(pose_WR[:2], dtype=float)
    with np.errstate(invalid="ignore"):  # an unchecked inf range makes inf - inf
        if offset_in_world:
            return R @ p_S + t + offset_R
        return R @ (p_S + offset_R) + t


_POSE_BEAM = (1.0, 0.5, PI / 2)
BEAM_TO_WORLD = Exercise(
    "1.4",
    "a LiDAR return in the world",
    reference=beam_to_world_reference,
    cases=[
        Case((1.0, 0.0, (0.0, 0.0, 0.0)), "straight ahead of a robot at the origin"),
        Case((0.5, PI / 2, (0.0, 0.0, 0.0)), "to the left"),
        Case((2.0, 0.0, _POSE_BEAM), "straight ahead of a robot facing +y"),
        Case((1.2, PI / 4, _POSE_BEAM), "front-left of a robot facing +y"),
        Case((0.8, -PI / 2, (0.2, -0.3, -0.6)), "to the right of a robot facing a little right"),
        Case((1.5, PI, (0.5, 0.5, 3.0)), "behind a robot facing almost backward"),
        Case((3.0, 5.5, (2.0, 1.0, -2.0)), "beam angle past π (5.5 rad: front-right)"),
        Case((LDS01.range_min_m, 1.0, (0.0, 0.0, 0.0)), "the shortest valid range, 0.12 m"),
        Case((LDS01.range_max_m, -2.0, (1.0, 1.0, 1.0)), "the longest valid range, 3.5 m"),
        Case((0.0, 0.3, _POSE_BEAM), "an invalid return: the LDS-01 reports 0.0"),
        Case((math.nan, 0.3, _POSE_BEAM), "an invalid return: NaN (the LDS-02)"),
        Case((math.inf, 0.3, _POSE_BEAM), "no return: inf (Gazebo)"),
        Case((0.05, 0.3, _POSE_BEAM), "closer than the 0.12 m minimum"),
        Case((4.0, 0.3, _POSE_BEAM), "farther than the 3.5 m maximum"),
    ],
    arg_names=("range_m", "angle_rad", "pose_WR"),
    mistakes=[
        Mistake(
            "no-offset",
            "the LiDAR is not on the axle: it sits 32 mm BEHIND it, so add (-0.032, 0) to the sensor point before turning it into the world.",
            lambda r, a, pose: _beam(r, a, pose, offset_R=np.zeros(2)),
        ),
        Mistake(
            "offset-ahead",
            "the 32 mm offset points backward: the LiDAR sits behind the axle, at (-0.032, 0) in the robot frame, not (+0.032, 0).",
            lambda r, a, pose: _beam(r, a, pose, offset_R=-LIDAR_OFFSET_R),
        ),
        Mistake(
            "offset-in-world-frame",
            "the offset (-0.032, 0) is in the ROBOT frame: add it before rotating by R_z(θ), so it turns with the robot.",
            lambda r, a, pose: _beam(r, a, pose, offset_in_world=True),
        ),
        Mistake(
            "degrees",
            "angle_rad is in radians already: use np.cos(angle_rad) and np.sin(angle_rad) directly.",
            lambda r, a, pose: _beam(r, a, pose, degrees=True),
        ),
        Mistake(
            "clockwise-beams",
            "beam angles run COUNTER-clockwise from forward (REP 103): a beam at +90° looks to the left, so p_S = r (cos α, +sin α).",
            lambda r, a, pose: _beam(r, a, pose, angle_sign=-1.0),
        ),
        Mistake(
            "no-heading",
            "the robot's heading θ = pose_WR[2] turns the beam too: rotate the robot-frame point by R_z(θ) before adding the position.",
            lambda r, a, pose: _beam(r, a, pose, rotate=False),
        ),
        Mistake(
            "invalid-kept",
            "an invalid range (0.0, NaN, inf, or outside the LDS-01's 0.12-3.5 m) is no point: return np.full(2, np.nan) for it.",
            lambda r, a, pose: _beam(r, a, pose, check_valid=False),
        ),
    ],
    points=2,
)

EXERCISES = [ROT_Z, WORLD_TO_ROBOT, ROBOT_TO_WORLD, BEAM_TO_WORLD]
