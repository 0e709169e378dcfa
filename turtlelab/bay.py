"""Finding a three-sided parking box in a LiDAR scan.

The bay is known by its size: clear depth d and width w. In its own frame B (x into the
bay, origin at its centre) its walls are three segments:

    back wall    x = +d/2,        |y| <= w/2
    side walls   y = +-w/2,       |x| <= d/2

Seen from the world, a point p_W is  q = R(theta)^T (p_W - t)  in B, for the bay pose
(t, theta). ``locate_bay`` searches a window of poses around a guess for the one that
explains most scan points (a coarse grid of hypotheses, each scored by its inliers), then
refines it by Gauss-Newton on the point-to-wall residuals:

    back wall:  r = q_x - d/2,      dr/d(t_x, t_y, theta) = (-cos, -sin, q_y)
    side wall:  r = q_y -+ w/2,     dr/d(t_x, t_y, theta) = ( sin, -cos, -q_x)

(from  dq/dt = -R^T  and  dq/dtheta = (q_y, -q_x)). The fit is accepted only when the back
wall and at least one side wall each carry enough points, since the back wall alone leaves
the sideways position unobservable.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validate import pose_array, positive_float
from .errors import ConfigError
from .frames import world_to_robot, wrap_angle

__all__ = ["BayFix", "locate_bay", "bay_wall_residuals"]

_BACK, _LEFT, _RIGHT = 0, 1, 2


@dataclass(frozen=True)
class BayFix:
    """A bay found in a scan: ``pose`` (3,) in the points' frame, and the support it had.

    inliers: points within the gate of a wall, per wall (back, left, right);
    rms_m: root-mean-square residual of the inliers [m].
    """

    pose: np.ndarray
    inliers: tuple[int, int, int]
    rms_m: float

    @property
    def n_inliers(self) -> int:
        return int(sum(self.inliers))


def bay_wall_residuals(points_W, bay_pose, size_m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each point: (residual to its nearest wall [m], that wall's index, q in the bay frame).

    Walls: 0 back, 1 left (y = +w/2), 2 right (y = -w/2). The residual is the distance to
    the wall segment (beyond a segment's end, the distance to its end point).
    """
    depth, width = size_m
    q = world_to_robot(np.asarray(points_W, dtype=float).reshape(-1, 2), bay_pose)
    hx, hy = 0.5 * depth, 0.5 * width
    # distance to each segment: perpendicular part and the overshoot beyond its ends
    back = np.hypot(q[:, 0] - hx, np.maximum(np.abs(q[:, 1]) - hy, 0.0))
    over_x = np.maximum(np.abs(q[:, 0]) - hx, 0.0)
    left = np.hypot(q[:, 1] - hy, over_x)
    right = np.hypot(q[:, 1] + hy, over_x)
    distances = np.stack([back, left, right], axis=1)
    wall = np.argmin(distances, axis=1)
    return distances[np.arange(len(q)), wall], wall, q


def _score(points, pose, size_m, gate_m) -> float:
    residual, _, _ = bay_wall_residuals(points, pose, size_m)
    # truncated quadratic: each point counts 1 at the wall, 0 beyond the gate
    return float(np.sum(np.clip(1.0 - (residual / gate_m) ** 2, 0.0, None)))


def locate_bay(
    points_W,
    guess_pose,
    size_m,
    *,
    window_m: float = 0.10,
    window_rad: float = 0.15,
    gate_m: float = 0.03,
    min_points: int = 4,
    coarse: bool = True,
    iterations: int = 6,
) -> BayFix | None:
    """The pose of a bay of ``size_m`` = (depth, width) that best explains ``points_W`` (n, 2).

    ``guess_pose`` (3,) is where the bay is expected (from the map, or the last fix); the
    bay is searched within +-``window_m`` and +-``window_rad`` of it (``coarse=False``
    only refines the guess). Points farther than ``window_m`` + 2 ``gate_m`` from every wall
    of the guess are ignored. Returns None when the back wall or both side walls have fewer
    than ``min_points`` inliers within ``gate_m``.
    """
    guess = pose_array("guess_pose", guess_pose)
    depth, width = (positive_float("size_m[0]", size_m[0]), positive_float("size_m[1]", size_m[1]))
    size = (depth, width)
    gate_m = positive_float("gate_m", gate_m)
    points = np.asarray(points_W, dtype=float).reshape(-1, 2)
    if points.size == 0:
        return None
    residual, _, _ = bay_wall_residuals(points, guess, size)
    points = points[residual <= window_m + 2.0 * gate_m]
    if len(points) < 2 * min_points:
        return None

    best = guess
    if coarse:
        # hypotheses on a 5 x 5 x 5 grid around the guess; keep the best scored one
        steps = np.linspace(-1.0, 1.0, 5)
        c, s = np.cos(guess[2]), np.sin(guess[2])
        best_score = -1.0
        for da in steps * window_rad:
            for dx in steps * window_m:
                for dy in steps * window_m:
                    pose = np.array([guess[0] + c * dx - s * dy, guess[1] + s * dx + c * dy, guess[2] + da])
                    score = _score(points, pose, size, 2.0 * gate_m)
                    if score > best_score:
                        best, best_score = pose, score
    pose = best.copy()
    for _ in range(iterations):
        residual, wall, q = bay_wall_residuals(points, pose, size)
        inlier = residual <= (2.0 * gate_m)
        if inlier.sum() < 3:
            return None
        q, wall = q[inlier], wall[inlier]
        c, s = np.cos(pose[2]), np.sin(pose[2])
        is_back = wall == _BACK
        # signed residuals and their Jacobians with respect to (t_x, t_y, theta)
        r = np.where(is_back, q[:, 0] - 0.5 * depth, q[:, 1] - np.where(wall == _LEFT, 0.5 * width, -0.5 * width))
        J = np.where(
            is_back[:, None],
            np.column_stack([np.full(len(q), -c), np.full(len(q), -s), q[:, 1]]),
            np.column_stack([np.full(len(q), s), np.full(len(q), -c), -q[:, 0]]),
        )
        # Gauss-Newton step with a little damping:  (J^T J + lambda I) delta = -J^T r
        delta = np.linalg.solve(J.T @ J + 1e-6 * np.eye(3), -J.T @ r)
        pose = pose + delta
        pose[2] = wrap_angle(pose[2])
        if np.max(np.abs(delta)) < 1e-5:
            break
    residual, wall, _ = bay_wall_residuals(points, pose, size)
    inlier = residual <= gate_m
    counts = tuple(int(np.sum(inlier & (wall == k))) for k in (_BACK, _LEFT, _RIGHT))
    if counts[0] < min_points or max(counts[1], counts[2]) < min_points:
        return None
    rms = float(np.sqrt(np.mean(residual[inlier] ** 2)))
    return BayFix(pose, counts, rms)


def check_size(size_m) -> tuple[float, float]:
    """``size_m`` as (depth, width) > 0; ConfigError otherwise."""
    try:
        depth, width = size_m
    except (TypeError, ValueError):
        raise ConfigError(f"size_m must be (depth, width) in metres, got {size_m!r}") from None
    return positive_float("size_m[0]", depth), positive_float("size_m[1]", width)
