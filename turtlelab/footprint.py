"""Does the robot's footprint touch anything? Exact tests in the robot frame.

The footprint is the rectangle [x_min, x_max] x [y_min, y_max] of the robot frame. Each
segment is brought into the robot frame and clipped against the rectangle (Liang-Barsky):
for the segment a + s (b - a), s in [0, 1], it touches the rectangle when the entering
parameter max over the p_k < 0 of q_k / p_k does not exceed the leaving parameter min over
the p_k > 0 of q_k / p_k. A circle touches when the rectangle's nearest point to its centre
is closer than its radius.
"""

from __future__ import annotations

import numpy as np

from .frames import world_to_robot
from .geometry import _TINY, distance_to_shapes_m, segment_distances_m
from .spec import RobotSpec

__all__ = ["footprint_collides", "footprints_touch", "footprint_rectangle", "clearance_m", "footprint_clearance_m", "footprint_clearances_m"]


def footprint_rectangle(spec: RobotSpec) -> tuple[float, float, float, float]:
    """(x_min, y_min, x_max, y_max) of the footprint in the robot frame [m]."""
    f = spec.footprint
    return (*f.min(axis=0), *f.max(axis=0))


def footprint_collides(world, pose_WR, spec: RobotSpec) -> bool:
    """True when the footprint at ``pose_WR`` touches a segment or circle of ``world``."""
    x_min, y_min, x_max, y_max = footprint_rectangle(spec)
    if len(world.segments):
        a = world_to_robot(world.segments[:, 0], pose_WR)
        b = world_to_robot(world.segments[:, 1], pose_WR)
        d = b - a
        p = np.stack([-d[:, 0], d[:, 0], -d[:, 1], d[:, 1]], axis=1)  # (S, 4)
        q = np.stack([a[:, 0] - x_min, x_max - a[:, 0], a[:, 1] - y_min, y_max - a[:, 1]], axis=1)
        parallel_outside = np.any((p == 0.0) & (q < 0.0), axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = q / p
        s_enter = np.max(np.where(p < 0.0, ratio, 0.0), axis=1, initial=0.0)
        s_leave = np.min(np.where(p > 0.0, ratio, 1.0), axis=1, initial=1.0)
        if np.any(~parallel_outside & (s_enter <= s_leave)):
            return True
    if len(world.circle_array):
        centers = world_to_robot(world.circle_array[:, :2], pose_WR)
        nearest = np.clip(centers, (x_min, y_min), (x_max, y_max))
        if np.any(np.hypot(*(centers - nearest).T) <= world.circle_array[:, 2]):
            return True
    return False


def footprints_touch(world, poses_WR, spec: RobotSpec, margin_m=0.0) -> np.ndarray:
    """(n,) True where the footprint at each of the (n, 3) poses touches a segment or circle of ``world``.

    ``margin_m`` (a number or one per pose) grows the rectangle by that much on every side,
    or shrinks it when negative: a margin of -1 mm asks "does anything reach more than 1 mm
    into the footprint?". The same Liang-Barsky and nearest-point tests as
    :func:`footprint_collides`, for all poses at once.
    """
    poses = np.asarray(poses_WR, dtype=float).reshape(-1, 3)
    margin = np.broadcast_to(np.asarray(margin_m, dtype=float), (len(poses),))[:, None]  # (n, 1)
    x_min, y_min, x_max, y_max = footprint_rectangle(spec)
    x_min, y_min, x_max, y_max = x_min - margin, y_min - margin, x_max + margin, y_max + margin
    c, s = np.cos(poses[:, 2:3]), np.sin(poses[:, 2:3])  # (n, 1)

    def to_robot(points_W):  # (k, 2) world points -> robot-frame x and y, each (n, k)
        dx, dy = points_W[:, 0] - poses[:, 0:1], points_W[:, 1] - poses[:, 1:2]
        return c * dx + s * dy, -s * dx + c * dy

    touching = np.zeros(len(poses), dtype=bool)
    if len(world.segments):
        ax, ay = to_robot(world.segments[:, 0])
        bx, by = to_robot(world.segments[:, 1])
        dx, dy = bx - ax, by - ay
        p = np.stack([-dx, dx, -dy, dy], axis=-1)  # (n, S, 4)
        q = np.stack([ax - x_min, x_max - ax, ay - y_min, y_max - ay], axis=-1)
        parallel_outside = np.any((p == 0.0) & (q < 0.0), axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = q / p
        s_enter = np.max(np.where(p < 0.0, ratio, 0.0), axis=-1, initial=0.0)
        s_leave = np.min(np.where(p > 0.0, ratio, 1.0), axis=-1, initial=1.0)
        touching |= np.any(~parallel_outside & (s_enter <= s_leave), axis=1)
    if len(world.circle_array):
        cx, cy = to_robot(world.circle_array[:, :2])
        gap_x = cx - np.clip(cx, x_min, x_max)
        gap_y = cy - np.clip(cy, y_min, y_max)
        touching |= np.any(np.hypot(gap_x, gap_y) <= world.circle_array[:, 2], axis=1)
    return touching


def clearance_m(world, point_W) -> float:
    """Distance [m] from a world point to the nearest segment or circle edge (inf if none)."""
    return float(distance_to_shapes_m(point_W, world.segments, world.circle_array))


def _point_rectangle_distance(points, x_min, y_min, x_max, y_max) -> np.ndarray:
    """(n,) distance from each point (n, 2) to the axis-aligned rectangle (0 inside)."""
    # per axis, the excess beyond the nearer edge:  max(x_min - x, 0, x - x_max)
    dx = np.maximum(np.maximum(x_min - points[:, 0], points[:, 0] - x_max), 0.0)
    dy = np.maximum(np.maximum(y_min - points[:, 1], points[:, 1] - y_max), 0.0)
    return np.hypot(dx, dy)


def footprint_clearance_m(world, pose_WR, spec: RobotSpec) -> float:
    """Gap [m] between the footprint at ``pose_WR`` and the nearest shape of ``world``; 0 if touching.

    Two convex shapes that do not touch are closest at a vertex of one of them, so for a
    segment the gap is  min(endpoint -> rectangle, rectangle corner -> segment); for a
    circle it is  (centre -> rectangle) - radius.  inf for an empty world.
    """
    if footprint_collides(world, pose_WR, spec):
        return 0.0
    x_min, y_min, x_max, y_max = rect = footprint_rectangle(spec)
    best = np.inf
    if len(world.segments):
        a = world_to_robot(world.segments[:, 0], pose_WR)
        b = world_to_robot(world.segments[:, 1], pose_WR)
        corners = np.array([[x_min, y_min], [x_max, y_min], [x_max, y_max], [x_min, y_max]])
        ends = np.concatenate([a, b])
        best = min(best, float(_point_rectangle_distance(ends, *rect).min()), float(segment_distances_m(corners, np.stack([a, b], axis=1)).min()))
    if len(world.circle_array):
        centers = world_to_robot(world.circle_array[:, :2], pose_WR)
        best = min(best, float(np.min(_point_rectangle_distance(centers, *rect) - world.circle_array[:, 2])))
    return max(best, 0.0)


def footprint_clearances_m(world, poses_WR, spec: RobotSpec) -> np.ndarray:
    """(n,) ``footprint_clearance_m`` at each of the (n, 3) poses, all at once and with the same bits.

    The same vertex distances with the poses down the rows: each segment's end points and each
    circle's centre in every robot frame are (n, S) and (n, C) arrays, the footprint's corners
    against every segment an (n, 4, S) one.
    """
    poses = np.asarray(poses_WR, dtype=float).reshape(-1, 3)
    x_min, y_min, x_max, y_max = footprint_rectangle(spec)
    c, s = np.cos(poses[:, 2:3]), np.sin(poses[:, 2:3])  # (n, 1)

    def to_robot(points_W):  # (k, 2) world points -> robot-frame x and y, each (n, k): p_R = R^T (p_W - t)
        dx, dy = points_W[:, 0] - poses[:, 0:1], points_W[:, 1] - poses[:, 1:2]
        return c * dx + s * dy, -s * dx + c * dy

    def outside(px, py):  # distance to the rectangle, 0 inside: hypot(max(x_min - x, 0, x - x_max), ...)
        return np.hypot(np.maximum(np.maximum(x_min - px, px - x_max), 0.0), np.maximum(np.maximum(y_min - py, py - y_max), 0.0))

    best = np.full(len(poses), np.inf)
    if len(world.segments):
        ax, ay = to_robot(world.segments[:, 0])
        bx, by = to_robot(world.segments[:, 1])
        np.minimum(best, np.minimum(outside(ax, ay).min(axis=1), outside(bx, by).min(axis=1)), out=best)
        # each corner k to each segment a + s e:  |k - a - s* e|,  s* = clip((k - a).e / |e|^2, 0, 1)
        ex, ey = (bx - ax)[:, None, :], (by - ay)[:, None, :]  # (n, 1, S)
        length2 = np.maximum(ex * ex + ey * ey, _TINY)
        corners = np.array([[x_min, y_min], [x_max, y_min], [x_max, y_max], [x_min, y_max]])
        kx, ky = corners[:, 0:1] - ax[:, None, :], corners[:, 1:2] - ay[:, None, :]  # k - a, (n, 4, S)
        along = np.clip((kx * ex + ky * ey) / length2, 0.0, 1.0)
        np.minimum(best, np.hypot(kx - along * ex, ky - along * ey).min(axis=(1, 2)), out=best)
    if len(world.circle_array):
        cx, cy = to_robot(world.circle_array[:, :2])
        np.minimum(best, (outside(cx, cy) - world.circle_array[:, 2]).min(axis=1), out=best)
    best = np.maximum(best, 0.0)
    best[footprints_touch(world, poses, spec)] = 0.0
    return best
