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
from .frames import wrap_angle

__all__ = ["BayFix", "locate_bay", "bay_wall_residuals"]

_BACK, _LEFT, _RIGHT = 0, 1, 2
_DAMPING = 1e-6 * np.eye(3)  # the lambda I of the Gauss-Newton step
_BLOCK_ELEMENTS = 16384  # hypotheses x points scored at once by the coarse search (arrays of 128 kB)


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


def _wall_distances(qx, qy, half_depth_m: float, half_width_m: float) -> np.ndarray:
    """(..., 3) distance of each bay-frame point (qx, qy) to the back, left and right wall segments.

    Perpendicular part and overshoot beyond a segment's ends:  back = hypot(qx - d/2, max(|qy| - w/2, 0)),
    left/right = hypot(qy -+ w/2, max(|qx| - d/2, 0)).
    """
    over_x = np.maximum(np.abs(qx) - half_depth_m, 0.0)
    back = np.hypot(qx - half_depth_m, np.maximum(np.abs(qy) - half_width_m, 0.0))
    left = np.hypot(qy - half_width_m, over_x)
    right = np.hypot(qy + half_width_m, over_x)
    return np.stack([back, left, right], axis=-1)


def _nearest_wall(qx, qy, half_depth_m: float, half_width_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(distance to the nearest wall, its index) of each bay-frame point: ``_wall_distances``
    without the stacked array, for the fit's inner loop and the coarse search (the same
    minimum, bit for bit: the side wall on the point's side is never farther than the other)."""
    over_x = np.maximum(np.abs(qx) - half_depth_m, 0.0)
    back = np.hypot(qx - half_depth_m, np.maximum(np.abs(qy) - half_width_m, 0.0))
    # the nearer side wall is the one on the point's side: |qy - w/2| vs |qy + w/2|
    side = np.hypot(np.abs(qy) - half_width_m, over_x)
    wall = np.where(back <= side, _BACK, np.where(qy >= 0.0, _LEFT, _RIGHT))
    return np.minimum(back, side), wall


def _to_bay(points, poses):
    """Points (n, 2) into the frames of poses (..., 3): q = R(theta)^T (p - t), as qx, qy of shape (..., n)."""
    poses = np.asarray(poses, dtype=float)
    c, s = np.cos(poses[..., 2:3]), np.sin(poses[..., 2:3])
    dx, dy = points[:, 0] - poses[..., 0:1], points[:, 1] - poses[..., 1:2]
    return c * dx + s * dy, -s * dx + c * dy


def bay_wall_residuals(points_W, bay_pose, size_m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each point: (residual to its nearest wall [m], that wall's index, q in the bay frame).

    Walls: 0 back, 1 left (y = +w/2), 2 right (y = -w/2). The residual is the distance to
    the wall segment (beyond a segment's end, the distance to its end point).
    """
    depth, width = size_m
    points = np.asarray(points_W, dtype=float).reshape(-1, 2)
    qx, qy = _to_bay(points, np.asarray(bay_pose, dtype=float))
    distances = _wall_distances(qx, qy, 0.5 * depth, 0.5 * width)
    wall = np.argmin(distances, axis=1)
    return distances[np.arange(len(points)), wall], wall, np.column_stack([qx, qy])


def _hypotheses(guess, window_m: float, window_rad: float, step_m: float, step_rad: float) -> np.ndarray:
    """(m, 3) poses on a grid of +-window around ``guess``, offsets taken in the guess's frame."""
    n_xy = 2 * int(np.ceil(window_m / step_m)) + 1
    n_rad = 2 * int(np.ceil(window_rad / step_rad)) + 1
    da, dx, dy = np.meshgrid(np.linspace(-window_rad, window_rad, n_rad), np.linspace(-window_m, window_m, n_xy), np.linspace(-window_m, window_m, n_xy), indexing="ij")
    c, s = np.cos(guess[2]), np.sin(guess[2])
    return np.column_stack([(guess[0] + c * dx - s * dy).ravel(), (guess[1] + s * dx + c * dy).ravel(), (guess[2] + da).ravel()])


def _best_hypothesis(points, hypotheses, size_m, gate_m: float) -> np.ndarray:
    """The hypothesis (3,) whose walls explain most points: each point scores a truncated quadratic,
    1 at a wall and 0 beyond ``gate_m``.

    The (m, n) arrays of every hypothesis and point are the costly part of a fit, so they are
    scored in blocks of hypotheses small enough to stay in the processor's cache (``_scores``;
    each hypothesis's sum is its own row's, so the blocks change no bit).
    """
    # in blocks of hypotheses whose arrays stay in the processor's cache (each row is scored alone)
    rows = max(1, _BLOCK_ELEMENTS // max(1, len(points)))
    score = np.concatenate([_scores(points, hypotheses[k : k + rows], size_m, gate_m) for k in range(0, len(hypotheses), rows)])
    return hypotheses[int(np.argmax(score))]


def _scores(points, hypotheses, size_m, gate_m: float) -> np.ndarray:
    """(m,) the score of each hypothesis (``_best_hypothesis``).

    The arithmetic of ``_to_bay``, ``_nearest_wall`` (its distance only) and ``_well_inside``,
    done in place, each |q_x| and |q_y| once, hypot only where it can score (``_gated_hypot``):
    the same operations on the same numbers, so the same sums bit for bit.
    """
    half_depth, half_width = 0.5 * size_m[0], 0.5 * size_m[1]
    theta = hypotheses[:, 2:3]
    c, s = np.cos(theta), np.sin(theta)
    dx = points[:, 0] - hypotheses[:, 0:1]  # (m, n)
    dy = points[:, 1] - hypotheses[:, 1:2]
    qx = c * dx
    qx += s * dy  # q = R(theta)^T (p - t)
    qy = c * dy
    qy -= s * dx  # -s dx + c dy, as c dy - s dx: the same two products, one sum
    abs_qx, abs_qy = np.abs(qx, out=dx), np.abs(qy, out=dy)
    # the nearest wall's distance (``_nearest_wall``): back = hypot(qx - d/2, max(|qy| - w/2, 0)),
    # side = hypot(|qy| - w/2, max(|qx| - d/2, 0))
    over_y = abs_qy - half_width
    over_x = np.maximum(abs_qx - half_depth, 0.0)
    back = _gated_hypot(np.abs(np.subtract(qx, half_depth, out=qx), out=qx), np.maximum(over_y, 0.0), gate_m)
    side = _gated_hypot(np.abs(over_y, out=over_y), over_x, gate_m)
    residual = np.minimum(back, side, out=back)
    residual /= gate_m
    np.square(residual, out=residual)
    score = np.maximum(np.subtract(1.0, residual, out=residual), 0.0, out=residual).sum(axis=1)
    # a bay is empty: a point well inside its clear area counts against the hypothesis (``_well_inside``)
    inside = abs_qx < half_depth - gate_m
    inside &= abs_qy < half_width - gate_m
    score -= np.count_nonzero(inside, axis=1)
    return score


def _gated_hypot(a, b, gate_m: float) -> np.ndarray:
    """hypot(a, b) of arrays a, b >= 0 where it is below ``gate_m``; elsewhere a number >= ``gate_m``.

    A score that is 0 beyond the gate needs no more: hypot(a, b) >= max(a, b), with equality
    when b = 0 (hypot is exact then). So max(a, b) stands for hypot wherever it is at the gate
    or beyond, or b = 0, and hypot is computed only for the rest, which is few of the points.
    """
    bound = np.maximum(a, b)
    exact = b > 0.0
    exact &= bound < gate_m
    return np.hypot(a, b, out=bound, where=exact)


def _well_inside(qx, qy, half_depth_m: float, half_width_m: float, gate_m: float):
    """True for bay-frame points more than ``gate_m`` inside the clear area (|qx| < d/2, |qy| < w/2)."""
    return (np.abs(qx) < half_depth_m - gate_m) & (np.abs(qy) < half_width_m - gate_m)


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
    both_sides: bool = False,
) -> BayFix | None:
    """The pose of a bay of ``size_m`` = (depth, width) that best explains ``points_W`` (n, 2).

    ``guess_pose`` (3,) is where the bay is expected (from the map, or the last fix); the
    bay is searched within +-``window_m`` and +-``window_rad`` of it (``coarse=False``
    only refines the guess), on a grid of hypotheses 1.5 ``gate_m`` and 0.05 rad apart. Points
    farther than ``window_m`` + 2 ``gate_m`` from every wall of the guess are ignored. Returns
    None when the back wall or both side walls have fewer than ``min_points`` inliers within
    ``gate_m``, or when ``min_points`` or more points lie inside the bay (a bay is empty; the coarse
    search counts each such point against a hypothesis). ``both_sides`` asks for ``min_points``
    on each side wall: a corner of two walls elsewhere then passes for no bay.
    """
    guess = pose_array("guess_pose", guess_pose)
    depth, width = (positive_float("size_m[0]", size_m[0]), positive_float("size_m[1]", size_m[1]))
    size = (depth, width)
    gate_m = positive_float("gate_m", gate_m)
    points = np.asarray(points_W, dtype=float).reshape(-1, 2)
    if points.size == 0:
        return None
    half_depth, half_width = 0.5 * depth, 0.5 * width
    qx, qy = _to_bay(points, guess)
    points = points[_nearest_wall(qx, qy, half_depth, half_width)[0] <= window_m + 2.0 * gate_m]
    if len(points) < 2 * min_points:
        return None

    pose = _best_hypothesis(points, _hypotheses(guess, window_m, window_rad, 1.5 * gate_m, 0.05), size, 2.0 * gate_m) if coarse else guess.copy()
    for _ in range(iterations):
        qx, qy = _to_bay(points, pose)
        residual, wall = _nearest_wall(qx, qy, half_depth, half_width)
        inlier = residual <= 2.0 * gate_m
        if np.count_nonzero(inlier) < 3:
            return None
        qx, qy, wall = qx[inlier], qy[inlier], wall[inlier]
        c, s = np.cos(pose[2]), np.sin(pose[2])
        is_back = wall == _BACK
        # signed residuals and their Jacobians with respect to (t_x, t_y, theta)
        r = np.where(is_back, qx - half_depth, qy - np.where(wall == _LEFT, half_width, -half_width))
        J = np.empty((len(r), 3))
        J[:, 0] = np.where(is_back, -c, s)
        J[:, 1] = np.where(is_back, -s, -c)
        J[:, 2] = np.where(is_back, qy, -qx)
        # Gauss-Newton step with a little damping:  (J^T J + lambda I) delta = -J^T r
        delta = np.linalg.solve(J.T @ J + _DAMPING, -J.T @ r)
        pose = pose + delta
        pose[2] = wrap_angle(pose[2])
        if np.max(np.abs(delta)) < 1e-4:
            break
    qx, qy = _to_bay(points, pose)
    residual, wall = _nearest_wall(qx, qy, half_depth, half_width)
    # support counts away from the corners only: a point near a corner is near two walls, and a
    # wall elsewhere meeting a side wall would pass for the other side
    along_wall = np.where(wall == _BACK, np.abs(qy) <= half_width - gate_m, np.abs(qx) <= half_depth - gate_m)
    inlier = residual <= gate_m
    counts = tuple(int(np.count_nonzero(inlier & along_wall & (wall == k))) for k in (_BACK, _LEFT, _RIGHT))
    sides = min(counts[1], counts[2]) if both_sides else max(counts[1], counts[2])
    if counts[0] < min_points or sides < min_points:
        return None
    if np.count_nonzero(_well_inside(qx, qy, half_depth, half_width, gate_m)) >= min_points:
        return None  # something stands in it: not an empty bay
    rms = float(np.sqrt(np.mean(residual[inlier] ** 2)))
    return BayFix(pose, counts, rms)


def check_size(size_m) -> tuple[float, float]:
    """``size_m`` as (depth, width) > 0; ConfigError otherwise."""
    try:
        depth, width = size_m
    except (TypeError, ValueError):
        raise ConfigError(f"size_m must be (depth, width) in metres, got {size_m!r}") from None
    return positive_float("size_m[0]", depth), positive_float("size_m[1]", width)
