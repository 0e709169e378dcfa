"""Scan matching: point-to-line ICP (Chen & Medioni 1991; Censi 2008 for the 2D case).

Find the pose x = (t_x, t_y, theta) that puts the scan's points p_i (robot frame R) onto
the target's points q_i (world frame W), each target point carrying the unit normal n_i
of the surface it lies on. The residual of a match is the distance along the normal,

    r_i(x) = n_i . (R(theta) p_i + t - q_i),

so a point may slide along a wall without cost: walls hold the pose across themselves,
and a corner or a post holds it along them. Each iteration pairs every scan point with
its nearest target point (a k-d tree), drops pairs further apart than ``max_distance_m``,
and takes one Gauss-Newton step:

    J_i = [n_x, n_y, n_i . (dR/dtheta p_i)],    dR/dtheta p = [-sin th p_x - cos th p_y,
                                                                 cos th p_x - sin th p_y]
    (J^T W J + Omega + lambda I) dx = -(J^T W r + Omega (x - x0)),    x <- x + dx

with W the weights of the pairs (1 / sigma^2 of each point's range noise, and Huber's
down-weighting of outliers), Omega the information of the prior x0 (odometry, while
mapping; zero for a plain ICP), and a little damping lambda, so a view that pins only some directions (a long corridor)
leaves the others where the initial guess put them instead of diverging.

Normals of the target come from its own neighbourhoods: the eigenvector of the smallest
eigenvalue of the covariance of each point's k nearest neighbours. Points whose
neighbourhood is not line-like (a corner, a lone point) get no normal and are not used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .._validate import integer_at_least, points_array, pose_array, positive_float
from ..errors import ConfigError
from ..frames import robot_to_world, wrap_angle

__all__ = ["LineTarget", "IcpResult", "icp"]


class LineTarget:
    """Target points with their surface normals, and a k-d tree over them, ready for ``icp``.

    points_W: (n, 2) points in W; k: neighbours for each normal; max_flatness: a
    neighbourhood is line-like when its smaller covariance eigenvalue is at most this share
    of the larger.
    """

    def __init__(self, points_W, *, k: int = 10, max_flatness: float = 0.3):
        points = points_array("points_W", points_W)
        k = integer_at_least("k", k, 3)
        if points.shape[0] < k:
            raise ConfigError(f"points_W must hold at least k = {k} points to estimate normals, got {points.shape[0]}")
        _, neighbours = cKDTree(points).query(points, k=k)
        local = points[neighbours] - points[neighbours].mean(axis=1, keepdims=True)  # (n, k, 2)
        covariance = np.einsum("nki,nkj->nij", local, local) / k
        eigenvalues, eigenvectors = np.linalg.eigh(covariance)  # ascending
        line_like = eigenvalues[:, 0] <= max_flatness * np.maximum(eigenvalues[:, 1], 1e-18)
        self.points_W = points[line_like]
        self.normals_W = eigenvectors[line_like, :, 0]
        self.tree = cKDTree(self.points_W) if len(self.points_W) else None

    def __len__(self) -> int:
        return len(self.points_W)


@dataclass(frozen=True)
class IcpResult:
    """The matched pose and how well it fits."""

    pose_WR: np.ndarray  # (3,) [x, y, theta]
    n_iterations: int
    n_matched: int  # pairs inside max_distance_m at the last iteration
    rms_m: float  # RMS of the point-to-line residuals of those pairs [m]
    converged: bool  # the last step was below the tolerances
    information: np.ndarray  # (3, 3) J^T W J + Omega at the result: how firmly each direction is held


def icp(
    points_R,
    target: LineTarget,
    initial_pose_WR,
    *,
    max_iterations: int = 30,
    max_distance_m: float = 0.15,
    sigma_m=None,
    prior_information=None,
    huber_k: float | None = 1.345,
    damping: float = 1e-6,
    tolerance_m: float = 1e-5,
    tolerance_rad: float = 1e-5,
) -> IcpResult:
    """Point-to-line ICP: the pose that puts ``points_R`` (n, 2, robot frame) onto ``target``.

    Starts from ``initial_pose_WR`` (the odometry prior while mapping). Stops when a step
    moves less than ``tolerance_m`` and ``tolerance_rad``, or after ``max_iterations``.
    ``sigma_m`` (n,) is each point's range noise [m] (default 1): residuals are weighted
    by 1 / sigma^2, and with ``huber_k`` down-weighted beyond huber_k sigma (Huber's loss)
    so a few wrong pairs cannot pull the pose. ``prior_information`` (3, 3), the inverse
    covariance of the initial pose, adds the prior term (x - x0)^T Omega (x - x0): directions
    the scan cannot pin (along a corridor) stay where the prior put them.
    """
    points = points_array("points_R", points_R)
    if sigma_m is None:
        sigma = np.ones(points.shape[0])
    else:
        sigma = np.asarray(sigma_m, dtype=float).reshape(-1)
        if sigma.shape != (points.shape[0],) or not np.all(np.isfinite(sigma) & (sigma > 0)):
            raise ConfigError(f"sigma_m must hold one finite value > 0 per point ({points.shape[0]}), got shape {sigma.shape}")
    if huber_k is not None:
        huber_k = positive_float("huber_k", huber_k)
    if prior_information is None:
        omega = np.zeros((3, 3))
    else:
        omega = np.asarray(prior_information, dtype=float)
        if omega.shape != (3, 3) or not np.all(np.isfinite(omega)) or np.any(np.linalg.eigvalsh(0.5 * (omega + omega.T)) < -1e-12):
            raise ConfigError(f"prior_information must be a symmetric positive semi-definite (3, 3) matrix, got {prior_information!r}")
    if not isinstance(target, LineTarget):
        raise ConfigError(f"target must be a turtlelab.mapping.LineTarget, got {type(target).__name__}")
    pose = pose_array("initial_pose_WR", initial_pose_WR).copy()
    pose0 = pose.copy()
    max_distance_m = positive_float("max_distance_m", max_distance_m)
    max_iterations = integer_at_least("max_iterations", max_iterations, 1)
    if len(target) == 0 or points.shape[0] == 0:
        return IcpResult(pose, 0, 0, float("nan"), False, np.zeros((3, 3)))

    converged = False
    iteration = 0
    for iteration in range(1, max_iterations + 1):
        r, J, w = _linearise(points, sigma, pose, target, max_distance_m, huber_k)
        if r.size < 3:
            return IcpResult(pose, iteration, int(r.size), float("nan"), False, np.zeros((3, 3)))
        H = J.T @ (w[:, None] * J) + omega
        deviation = pose - pose0
        deviation[2] = wrap_angle(deviation[2])
        # (J^T W J + Omega + lambda I) dx = -(J^T W r + Omega (x - x0))
        dx = np.linalg.solve(H + damping * max(np.trace(H), 1e-12) * np.eye(3), -(J.T @ (w * r) + omega @ deviation))
        pose += dx
        pose[2] = wrap_angle(pose[2])
        if np.hypot(dx[0], dx[1]) < tolerance_m and abs(dx[2]) < tolerance_rad:
            converged = True
            break

    r, J, w = _linearise(points, sigma, pose, target, max_distance_m, huber_k)  # the fit at the final pose
    rms = float(np.sqrt(np.mean(r**2))) if r.size else float("nan")
    return IcpResult(pose, iteration, int(r.size), rms, converged, J.T @ (w[:, None] * J) + omega)


def _linearise(points_R, sigma_m, pose_WR, target: LineTarget, max_distance_m: float, huber_k):
    """Residuals r (m,), Jacobian J (m, 3) and weights w (m,) of the pairs closer than ``max_distance_m``."""
    p_W = robot_to_world(points_R, pose_WR)
    distance, index = target.tree.query(p_W, distance_upper_bound=max_distance_m)
    matched = np.isfinite(distance)
    px, py = points_R[matched].T
    d = p_W[matched] - target.points_W[index[matched]]
    nx, ny = target.normals_W[index[matched]].T
    # r_i = n_i . (R p_i + t - q_i)
    r = nx * d[:, 0] + ny * d[:, 1]
    c, s = np.cos(pose_WR[2]), np.sin(pose_WR[2])
    # J_i = [n_x, n_y, n_i . (dR/dtheta p_i)],   dR/dtheta p = [-s p_x - c p_y, c p_x - s p_y]
    J = np.empty((r.size, 3))
    J[:, 0], J[:, 1] = nx, ny
    J[:, 2] = nx * (-s * px - c * py) + ny * (c * px - s * py)
    # w_i = 1 / sigma_i^2, times Huber's weight min(1, k / |z_i|) of the normalised residual z_i = r_i / sigma_i
    sigma = sigma_m[matched]
    w = 1.0 / sigma**2
    if huber_k is not None:
        z = np.abs(r) / sigma
        w = w * np.minimum(1.0, huber_k / np.maximum(z, 1e-300))
    return r, J, w
