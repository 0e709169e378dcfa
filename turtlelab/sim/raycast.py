"""Exact, vectorised ray casting against line segments and circles.

A ray o + t d (|d| = 1, t >= 0) meets the segment p + u e (0 <= u <= 1) where
    o + t d = p + u e   =>   t = (q x e) / (d x e),   u = (q x d) / (d x e),   q = p - o,
with a x b = a_x b_y - a_y b_x. It meets the circle |x - c| = r where
    t^2 + 2 (f.d) t + |f|^2 - r^2 = 0,   f = o - c,
taking the nearest root t >= 0. Every (shape, ray) pair is one entry of an (S, n) array.
"""

from __future__ import annotations

import numpy as np

__all__ = ["cast_rays"]


def cast_rays(origin_W, angles_W, segments: np.ndarray, circles: np.ndarray) -> np.ndarray:
    """Distance [m] from ``origin_W`` (2,) along each world-frame angle (n,) to the nearest hit.

    ``segments`` is (S, 2, 2), ``circles`` is (C, 3) rows [cx, cy, r]. Rays that hit nothing
    get +inf.

    The arrays are laid out (shape, ray): each row holds one shape against every ray, so the
    nearest hit is an element-wise minimum down the rows. A pair that is parallel (d x e = 0)
    gives u = +-inf or NaN and fails 0 <= u <= 1; a ray that misses a circle gives a NaN
    root and fails t >= 0; neither needs a test of its own.
    """
    ox, oy = float(origin_W[0]), float(origin_W[1])
    angles = np.asarray(angles_W, dtype=float)
    dx, dy = np.cos(angles), np.sin(angles)  # (n,) unit directions d
    nearest = np.full(angles.shape, np.inf)

    with np.errstate(divide="ignore", invalid="ignore"):
        if len(segments):
            q = segments[:, 0] - (ox, oy)  # q = p - o, (S, 2)
            e = segments[:, 1] - segments[:, 0]
            qx, qy, ex, ey = q[:, 0:1], q[:, 1:2], e[:, 0:1], e[:, 1:2]  # (S, 1) columns
            denom = ey * dx - ex * dy  # d x e, (S, n)
            t = (qx * ey - qy * ex) / denom  # t = (q x e) / (d x e)
            u = (qx * dy - qy * dx) / denom  # u = (q x d) / (d x e)
            hit = (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
            nearest = np.where(hit, t, np.inf).min(axis=0)

        if len(circles):
            fx, fy = ox - circles[:, 0:1], oy - circles[:, 1:2]  # f = o - c, (C, 1)
            b = fx * dx + fy * dy  # f . d, (C, n)
            c = fx * fx + fy * fy - circles[:, 2:3] ** 2  # |f|^2 - r^2, (C, 1)
            root = np.sqrt(b * b - c)  # NaN where the ray's line misses the circle
            t_near = -b - root
            t = np.where(t_near >= 0.0, t_near, -b + root)  # from inside a circle, the far root
            nearest = np.minimum(nearest, np.where(t >= 0.0, t, np.inf).min(axis=0))

    return nearest
