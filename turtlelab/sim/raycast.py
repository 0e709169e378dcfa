"""Exact, vectorised ray casting against line segments and circles.

A ray o + t d (|d| = 1, t >= 0) meets the segment p + u e (0 <= u <= 1) where
    o + t d = p + u e   =>   t = (q x e) / (d x e),   u = (q x d) / (d x e),   q = p - o,
with a x b = a_x b_y - a_y b_x. It meets the circle |x - c| = r where
    t^2 + 2 (f.d) t + |f|^2 - r^2 = 0,   f = o - c,
taking the nearest root t >= 0. Every (ray, shape) pair is one entry of an (n, S) array.
"""

from __future__ import annotations

import numpy as np

__all__ = ["cast_rays"]


def cast_rays(origin_W, angles_W, segments: np.ndarray, circles: np.ndarray) -> np.ndarray:
    """Distance [m] from ``origin_W`` (2,) along each world-frame angle (n,) to the nearest hit.

    ``segments`` is (S, 2, 2), ``circles`` is (C, 3) rows [cx, cy, r]. Rays that hit nothing
    get +inf.
    """
    ox, oy = float(origin_W[0]), float(origin_W[1])
    dx = np.cos(angles_W)[:, None]
    dy = np.sin(angles_W)[:, None]
    nearest = np.full(dx.shape[0], np.inf)

    if len(segments):
        px, py = segments[:, 0, 0] - ox, segments[:, 0, 1] - oy  # q = p - o
        ex, ey = segments[:, 1, 0] - segments[:, 0, 0], segments[:, 1, 1] - segments[:, 0, 1]
        denom = dx * ey - dy * ex  # d x e, (n, S)
        t_num = px * ey - py * ex  # q x e, (S,) - the same for every ray
        u_num = px * dy - py * dx  # q x d, (n, S)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = t_num / denom
            u = u_num / denom
        hit = (denom != 0.0) & (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
        nearest = np.minimum(nearest, np.where(hit, t, np.inf).min(axis=1))

    if len(circles):
        fx, fy = ox - circles[:, 0], oy - circles[:, 1]
        b = fx * dx + fy * dy  # f . d, (n, C)
        c = fx * fx + fy * fy - circles[:, 2] ** 2  # |f|^2 - r^2, (C,)
        disc = b * b - c
        with np.errstate(invalid="ignore"):
            root = np.sqrt(disc)
        t_near, t_far = -b - root, -b + root
        t = np.where(t_near >= 0.0, t_near, t_far)  # from inside a circle, the far root
        hit = (disc >= 0.0) & (t >= 0.0)
        nearest = np.minimum(nearest, np.where(hit, t, np.inf).min(axis=1))

    return nearest
