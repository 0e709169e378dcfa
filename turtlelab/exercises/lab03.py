"""Lab 03's exercises: the square's corners, the odometry's drift from the ground truth, and how
far a path strays from the square.

References: ``turtlelab.trajectory.square_waypoints``, ``turtlelab.frames.wrap_angle`` (the
drift is the trace's ``drift_m`` beside the heading's wrapped difference) and
``turtlelab.geometry.polyline_distance_m``.
"""

from __future__ import annotations

import math

import numpy as np

from ..frames import rotation, wrap_angle
from ..geometry import polyline_distance_m
from ..trajectory import square_waypoints
from ._core import Case, Exercise, Mistake

__all__ = ["EXERCISES", "square_corners_reference", "pose_drift_reference", "distance_to_square_reference"]

PI = math.pi


# ----- 3.1 the square's corners -------------------------------------------------------------------
def square_corners_reference(side_m, start_pose_WR, turn):
    """(4, 2) corners in the world, first edge straight ahead, ending at the start (``square_waypoints``)."""
    return square_waypoints(side_m, start_pose_WR, turn=turn)


def _corners_R(side, turn, *, reverse_turn=False):
    sign = 1.0 if (turn == "left") != reverse_turn else -1.0
    return np.array([[side, 0.0], [side, sign * side], [0.0, sign * side], [0.0, 0.0]])


def _square(side, start, turn, *, reverse_turn=False, to_world=True, transposed=False, degrees=False, order=(0, 1, 2, 3), start_first=False):
    corners_R = _corners_R(side, turn, reverse_turn=reverse_turn)
    if start_first:  # the start, then three corners: the square stops one short of closing
        corners_R = np.vstack([[0.0, 0.0], corners_R[:3]])
    corners_R = corners_R[list(order)]
    if not to_world:
        return corners_R
    theta = math.radians(start[2]) if degrees else start[2]
    R = rotation(theta).T if transposed else rotation(theta)
    return corners_R @ R.T + np.asarray(start[:2], dtype=float)


SQUARE_CORNERS = Exercise(
    "3.1",
    "the square's corners",
    reference=square_corners_reference,
    cases=[
        Case((1.0, (0.0, 0.0, 0.0), "left"), "from the origin facing +x, counter-clockwise"),
        Case((1.0, (0.75, 0.75, 0.0), "left"), "the square world's start, counter-clockwise (the report's Figure 4)"),
        Case((1.0, (0.75, 1.75, 0.0), "right"), "clockwise from the top-left corner"),
        Case((0.5, (1.0, 2.0, PI / 2), "left"), "facing +y, a 0.5 m square"),
        Case((0.8, (-0.5, 0.3, -PI / 3), "right"), "facing 60° to the right, clockwise"),
        Case((2.0, (0.2, -0.1, PI), "left"), "facing -x, a 2 m square"),
        Case((1.0, (0.0, 0.0, 2.8), "right"), "heading 2.8 rad, clockwise"),
    ],
    arg_names=("side_m", "start_pose_WR", "turn"),
    mistakes=[
        Mistake(
            "wrong-direction",
            "turn='left' is counter-clockwise: the second corner is at (s, +s) in the start's frame, to the LEFT of the first edge; 'right' puts it at (s, -s).",
            lambda s, p, t: _square(s, p, t, reverse_turn=True),
        ),
        Mistake(
            "robot-frame",
            "these corners are still in the start's robot frame: map each into the world with p_W = R_z(θ₀) p_R + t₀ (lab 01).",
            lambda s, p, t: _square(s, p, t, to_world=False),
        ),
        Mistake(
            "transposed-rotation",
            "out of the start's frame into the world the rotation is R_z(θ₀), not its transpose.",
            lambda s, p, t: _square(s, p, t, transposed=True),
        ),
        Mistake(
            "degrees",
            "the start heading is in radians: use it in R_z as it is.",
            lambda s, p, t: _square(s, p, t, degrees=True),
        ),
        Mistake(
            "sideways-first",
            "the first edge runs straight AHEAD of the start pose: the first corner is (s, 0) in the start's frame, then (s, ±s), (0, ±s), (0, 0).",
            lambda s, p, t: _square(s, p, t, reverse_turn=True, order=(2, 1, 0, 3)),
        ),
        Mistake(
            "start-first",
            "leave the start out at the front: the robot already stands there. The four corners end WITH the start, (0, 0), so the square closes.",
            lambda s, p, t: _square(s, p, t, start_first=True),
        ),
    ],
    points=2,
)


# ----- 3.3 the drift ------------------------------------------------------------------------------
def pose_drift_reference(odometry_WR, truth_WR):
    """(n, 2): position drift |odometry - truth| [m] and heading drift wrap(θ_odometry - θ_truth) [rad]."""
    odometry = np.asarray(odometry_WR, dtype=float)
    truth = np.asarray(truth_WR, dtype=float)
    return np.column_stack([np.hypot(*(odometry[:, :2] - truth[:, :2]).T), wrap_angle(odometry[:, 2] - truth[:, 2])])


def _drift(odometry_WR, truth_WR, *, position="hypot", heading="wrapped", sign=1.0):
    odometry = np.asarray(odometry_WR, dtype=float)
    truth = np.asarray(truth_WR, dtype=float)
    d = sign * (odometry - truth)
    dx, dy = d[:, 0], d[:, 1]
    position_m = {"hypot": np.hypot(dx, dy), "squared": dx**2 + dy**2, "manhattan": np.abs(dx) + np.abs(dy), "x-only": np.abs(dx)}[position]
    heading_rad = {"wrapped": wrap_angle(d[:, 2]), "raw": d[:, 2], "absolute": np.abs(wrap_angle(d[:, 2]))}[heading]
    return np.column_stack([position_m, heading_rad])


def _poses(rows):
    return np.array(rows, dtype=float)


_RNG_ODOMETRY = np.random.default_rng(3)
_TRUE_PATH = np.column_stack([np.linspace(0.0, 1.0, 30), 0.3 * np.sin(np.linspace(0.0, 3.0, 30)), wrap_angle(np.linspace(0.0, 6.0, 30))])
_ODOMETRY_PATH = _TRUE_PATH + _RNG_ODOMETRY.normal(0.0, [0.02, 0.02, 0.05], size=_TRUE_PATH.shape)
_ODOMETRY_PATH[:, 2] = wrap_angle(_ODOMETRY_PATH[:, 2])

POSE_DRIFT = Exercise(
    "3.3",
    "the odometry's drift",
    reference=pose_drift_reference,
    cases=[
        Case((_poses([[0.0, 0.0, 0.0]]), _poses([[0.0, 0.0, 0.0]])), "one step, no drift"),
        Case((_poses([[1.0, 2.0, 0.1], [1.5, 2.0, 0.2]]), _poses([[1.0, 2.0, 0.1], [1.47, 2.04, 0.25]])), "a 5 cm drift, the heading 0.05 rad behind"),
        Case((_poses([[0.3, 0.4, -0.2]]), _poses([[0.0, 0.0, 0.1]])), "a 0.5 m drift, odometry turned 0.3 rad clockwise of the truth"),
        Case((_poses([[0.0, 0.0, 3.1]]), _poses([[0.0, 0.0, -3.1]])), "headings either side of ±π: the drift is -0.083 rad, not 6.2"),
        Case((_poses([[0.0, 0.0, -3.0], [0.1, 0.0, 3.0]]), _poses([[0.0, 0.05, 3.0], [0.1, 0.0, -3.0]])), "across ±π both ways"),
        Case((_ODOMETRY_PATH, _TRUE_PATH), "a noisy path of 30 steps, turning a full circle"),
    ],
    arg_names=("odometry_WR", "truth_WR"),
    mistakes=[
        Mistake(
            "heading-unwrapped",
            "wrap the heading difference to (-π, π]: 3.1 and -3.1 rad are only 0.083 rad apart (use turtlelab.wrap_angle or atan2(sin, cos)).",
            lambda o, t: _drift(o, t, heading="raw"),
        ),
        Mistake(
            "truth-minus-odometry",
            "the drift is odometry MINUS truth: how far the odometry has wandered from where the robot really is; your heading has the opposite sign.",
            lambda o, t: _drift(o, t, sign=-1.0),
        ),
        Mistake(
            "heading-absolute",
            "keep the heading drift's sign (negative: the odometry has turned clockwise of the truth); only the position drift is a distance.",
            lambda o, t: _drift(o, t, heading="absolute"),
        ),
        Mistake(
            "squared-distance",
            "the position drift is a distance in metres: take the square root, sqrt(dx² + dy²) (np.hypot).",
            lambda o, t: _drift(o, t, position="squared"),
        ),
        Mistake(
            "manhattan",
            "the position drift is the straight-line distance sqrt(dx² + dy²), not |dx| + |dy|.",
            lambda o, t: _drift(o, t, position="manhattan"),
        ),
        Mistake(
            "x-only",
            "the drift has a y part too: the distance is sqrt(dx² + dy²), not |dx|.",
            lambda o, t: _drift(o, t, position="x-only"),
        ),
    ],
    points=2,
)



# ----- 3.2 how far a path strays from the square --------------------------------------------------
def distance_to_square_reference(points_W, corners_W):
    """(n,) distance [m] from each point (n, 2) to the nearest edge of the closed polygon ``corners_W`` (k, 2)."""
    return polyline_distance_m(np.asarray(points_W, dtype=float), np.asarray(corners_W, dtype=float), closed=True)


def _edges(corners, closed=True):
    corners = np.asarray(corners, dtype=float)
    ends = np.roll(corners, -1, axis=0)
    return (corners, ends) if closed else (corners[:-1], ends[:-1])


def _to_edges(points_W, corners_W, *, closed=True, clamp=True, squared=False):
    p = np.asarray(points_W, dtype=float)[:, None, :]
    a, b = _edges(corners_W, closed)
    ab = b - a
    # the foot of the perpendicular: a + f (b - a), f = (p - a).(b - a) / |b - a|^2, kept on the edge
    f = np.sum((p - a) * ab, axis=-1) / np.sum(ab * ab, axis=-1)
    if clamp:
        f = np.clip(f, 0.0, 1.0)
    gap = p - (a + f[..., None] * ab)
    squared_m2 = np.sum(gap * gap, axis=-1).min(axis=1)
    return squared_m2 if squared else np.sqrt(squared_m2)


def _to_corners(points_W, corners_W):
    p = np.asarray(points_W, dtype=float)[:, None, :]
    return np.hypot(*(p - np.asarray(corners_W, dtype=float)).transpose(2, 0, 1)).min(axis=1)


_UNIT_SQUARE = np.array([[1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]])  # from the origin facing +x, counter-clockwise
_LAB_SQUARE = np.array([[1.75, 0.75], [1.75, 1.75], [0.75, 1.75], [0.75, 0.75]])
DISTANCE_TO_SQUARE = Exercise(
    "3.2",
    "how far a path strays from the square",
    reference=distance_to_square_reference,
    cases=[
        Case((np.array([[0.5, 0.0], [1.0, 0.5], [0.5, 1.0]]), _UNIT_SQUARE), "points on three edges: all 0"),
        Case((np.array([[0.5, 0.1], [0.9, 0.5], [0.5, 0.5]]), _UNIT_SQUARE), "inside, near edges, and the middle"),
        Case((np.array([[0.0, 0.5], [0.05, 0.4]]), _UNIT_SQUARE), "on and near the edge from the last corner back to the first (the start's left side)"),
        Case((np.array([[0.5, -0.04], [0.3, 0.02]]), _UNIT_SQUARE), "near the first edge, from the start to the first corner"),
        Case((np.array([[1.1, -0.1], [1.2, 1.3], [-0.3, -0.4]]), _UNIT_SQUARE), "outside, beyond the corners: the nearest point is a corner"),
        Case((np.array([[2.0, 0.5], [0.5, 3.0]]), _UNIT_SQUARE), "far outside, level with an edge"),
        Case((np.array([[1.0, 1.0], [0.0, 0.0]]), _UNIT_SQUARE), "on two corners"),
        Case((np.array([[1.80, 0.80], [1.25, 1.70], [0.70, 1.20], [1.2, 0.76], [1.25, 1.25]]), _LAB_SQUARE), "the lab's square: a rounded path near each edge, and the middle"),
    ],
    arg_names=("points_W", "corners_W"),
    mistakes=[
        Mistake(
            "not-closed",
            "the square closes: the edge from the last corner (the start) back to the first is the path's first edge, so include it.",
            lambda p, c: _to_edges(p, c, closed=False),
        ),
        Mistake(
            "infinite-lines",
            "an edge ends at its corners: keep the foot of the perpendicular on the edge, f = clip((p - a)·(b - a) / |b - a|², 0, 1), so a point beyond a corner measures to the corner.",
            lambda p, c: _to_edges(p, c, clamp=False),
        ),
        Mistake(
            "corners-only",
            "measure to the nearest point of each EDGE, not only to the corners: a point beside the middle of an edge is close to the square.",
            _to_corners,
        ),
        Mistake(
            "squared",
            "a distance in metres: take the square root of the squared distance to the nearest foot point.",
            lambda p, c: _to_edges(p, c, squared=True),
        ),
    ],
    points=2,
)

EXERCISES = [SQUARE_CORNERS, DISTANCE_TO_SQUARE, POSE_DRIFT]

