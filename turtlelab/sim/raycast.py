"""Exact, vectorised ray casting against line segments and circles.

A ray o + t d (|d| = 1, t >= 0) meets the segment p + u e (0 <= u <= 1) where
    o + t d = p + u e   =>   t = (q x e) / (d x e),   u = (q x d) / (d x e),   q = p - o,
with a x b = a_x b_y - a_y b_x. It meets the circle |x - c| = r where
    t^2 + 2 (f.d) t + |f|^2 - r^2 = 0,   f = o - c,
taking the nearest root t >= 0.

Two ways to pair rays with segments, both exact and giving the same bits:

- dense: every (segment, ray) pair is one entry of an (S, n) array;
- broad phase: a segment seen from o covers an arc of directions [alpha, alpha + width]
  (width < pi unless the segment passes through o). Only the rays inside that arc, widened
  by a margin far larger than the rounding of the angles, can hit it, so only those pairs are
  built (a flat list, about n pairs per wall instead of n per segment) and intersected with the
  same formula. Pairs left out are misses in the dense test too, so the nearest hit of every
  ray is bit for bit the dense one.

``cast_rays`` takes the dense way for few segments, where building the pairs costs more than
it saves (the switch-over was measured with ``benchmarks/bench_raycast.py``).
"""

from __future__ import annotations

import numpy as np

from ..errors import unknown_name_error

__all__ = ["cast_rays", "WorldRays"]

_METHODS = ("auto", "dense", "broad")
# Below this many (segment, ray) pairs the dense arrays are faster than building the pairs of
# the broad phase (benchmarks/bench_raycast.py: 360 rays, the parking world and crowded copies).
_BROAD_PHASE_MIN_PAIRS = 20 * 360

_TWO_PI = 2.0 * np.pi
_EPS = np.finfo(float).eps
# Directions are widened by this much on each side of a segment's arc [rad]. The angles that
# decide a hit carry rounding errors of a few ulp of the coordinates over the distance; the
# margin is 1e-9 rad plus a generous multiple of that bound, so no pair the dense test counts
# as a hit is ever left out (a wider margin only adds pairs that miss).
_MARGIN_ABS_RAD = 1e-9
_MARGIN_ULPS = 64.0


def cast_rays(origin_W, angles_W, segments: np.ndarray, circles: np.ndarray, *, method: str = "auto") -> np.ndarray:
    """Distance [m] from ``origin_W`` (2,) along each world-frame angle (n,) to the nearest hit.

    ``segments`` is (S, 2, 2), ``circles`` is (C, 3) rows [cx, cy, r]. Rays that hit nothing
    get +inf, a ray that starts on a shape +0.0 (whatever the sign of zero the formulas give it:
    the minimum of 0.0 and -0.0 depends on their order). The angles may come in any order,
    unevenly spaced, repeated or outside (-pi, pi].

    ``method`` pairs rays with segments: ``"dense"`` tests every pair, ``"broad"`` only the
    rays inside each segment's arc, ``"auto"`` (the default) the faster of the two for S x n
    pairs. All three return the same bits.

    The dense arrays are laid out (shape, ray): each row holds one shape against every ray, so
    the nearest hit is an element-wise minimum down the rows. A pair that is parallel
    (d x e = 0) gives u = +-inf or NaN and fails 0 <= u <= 1; a ray that misses a circle gives
    a NaN root and fails t >= 0; neither needs a test of its own.
    """
    if method not in _METHODS:
        raise unknown_name_error("ray-casting method", method, _METHODS)
    ox, oy = float(origin_W[0]), float(origin_W[1])
    angles = np.asarray(angles_W, dtype=float)
    dx, dy = np.cos(angles), np.sin(angles)  # (n,) unit directions d
    nearest = np.full(angles.shape, np.inf)

    with np.errstate(divide="ignore", invalid="ignore"):
        if len(segments):
            broad = method == "broad" or (method == "auto" and len(segments) * angles.size >= _BROAD_PHASE_MIN_PAIRS)
            found = _segments_broad_phase(ox, oy, angles, dx, dy, segments) if broad and angles.ndim == 1 else None
            nearest = _segments_dense(ox, oy, dx, dy, segments) if found is None else found

        if len(circles):
            fx, fy = ox - circles[:, 0:1], oy - circles[:, 1:2]  # f = o - c, (C, 1)
            b = fx * dx + fy * dy  # f . d, (C, n)
            c = fx * fx + fy * fy - circles[:, 2:3] ** 2  # |f|^2 - r^2, (C, 1)
            root = np.sqrt(b * b - c)  # NaN where the ray's line misses the circle
            t_near = -b - root
            t = np.where(t_near >= 0.0, t_near, -b + root)  # from inside a circle, the far root
            nearest = np.minimum(nearest, np.where(t >= 0.0, t, np.inf).min(axis=0))

    return nearest + 0.0  # -0.0 + 0.0 is +0.0


class WorldRays:
    """``cast_rays`` for one world's shapes, with what depends on the shapes alone computed once.

    The simulator casts a scan every 0.2 s from a new origin against the same shapes; this
    keeps each shape's coordinates as ready (S, 1) and (C, 1) columns and runs the dense or
    broad test of ``cast_rays`` with its very formulas, so it returns the same bits.
    """

    def __init__(self, segments: np.ndarray, circles: np.ndarray):
        self.segments = np.asarray(segments, dtype=float)
        self.circles = np.asarray(circles, dtype=float)
        start, edge = self.segments[:, 0], self.segments[:, 1] - self.segments[:, 0]  # p and e, (S, 2)
        self._px, self._py = start[:, 0:1].copy(), start[:, 1:2].copy()
        self._ex, self._ey = edge[:, 0:1].copy(), edge[:, 1:2].copy()
        self._cx, self._cy = self.circles[:, 0:1].copy(), self.circles[:, 1:2].copy()
        self._r2 = self.circles[:, 2:3] ** 2

    def __call__(self, origin_W, angles_W) -> np.ndarray:
        """Distance [m] from ``origin_W`` along each angle (n,) to the nearest hit, +inf for none: ``cast_rays``."""
        ox, oy = float(origin_W[0]), float(origin_W[1])
        angles = np.asarray(angles_W, dtype=float)
        if len(self.segments) * angles.size >= _BROAD_PHASE_MIN_PAIRS or angles.ndim != 1:
            return cast_rays(origin_W, angles, self.segments, self.circles)
        dx, dy = np.cos(angles), np.sin(angles)  # (n,) unit directions d
        with np.errstate(divide="ignore", invalid="ignore"):
            nearest = self._segments(ox, oy, dx, dy) if len(self.segments) else np.full(angles.shape, np.inf)
            if len(self.circles):
                np.minimum(nearest, self._circles(ox, oy, dx, dy), out=nearest)
        nearest += 0.0  # a ray that starts on a shape: +0.0, as cast_rays gives it
        return nearest

    def _segments(self, ox, oy, dx, dy) -> np.ndarray:
        """``_segments_dense``: q = p - o, t = (q x e) / (d x e), u = (q x d) / (d x e), in place."""
        qx, qy, ex, ey = self._px - ox, self._py - oy, self._ex, self._ey
        denom = ey * dx
        denom -= ex * dy  # d x e, (S, n)
        t = qx * ey - qy * ex  # q x e, (S, 1)
        t = t / denom
        u = qx * dy
        u -= qy * dx
        u /= denom
        hit = t >= 0.0
        hit &= u >= 0.0
        hit &= u <= 1.0
        return np.where(hit, t, np.inf).min(axis=0)  # (a reduction with where= is several times slower)

    def _circles(self, ox, oy, dx, dy) -> np.ndarray:
        """The nearest root t >= 0 of  t^2 + 2 (f.d) t + |f|^2 - r^2 = 0,  f = o - c, per ray."""
        fx, fy = ox - self._cx, oy - self._cy  # (C, 1)
        b = fx * dx
        b += fy * dy  # f . d, (C, n)
        c = fx * fx + fy * fy - self._r2
        root = np.sqrt(b * b - c)  # NaN where the ray's line misses the circle
        t_near = -b - root
        t = np.where(t_near >= 0.0, t_near, -b + root)  # from inside a circle, the far root
        return np.where(t >= 0.0, t, np.inf).min(axis=0)


def _segments_dense(ox, oy, dx, dy, segments) -> np.ndarray:
    """Nearest segment hit of each ray, testing every (segment, ray) pair in an (S, n) array."""
    q = segments[:, 0] - (ox, oy)  # q = p - o, (S, 2)
    e = segments[:, 1] - segments[:, 0]
    qx, qy, ex, ey = q[:, 0:1], q[:, 1:2], e[:, 0:1], e[:, 1:2]  # (S, 1) columns
    denom = ey * dx - ex * dy  # d x e, (S, n)
    t = (qx * ey - qy * ex) / denom  # t = (q x e) / (d x e)
    u = (qx * dy - qy * dx) / denom  # u = (q x d) / (d x e)
    hit = (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
    return np.where(hit, t, np.inf).min(axis=0)


def _segments_broad_phase(ox, oy, angles, dx, dy, segments) -> np.ndarray | None:
    """Nearest segment hit of each ray, testing only the rays inside each segment's arc.

    Returns None where the broad phase does not apply (no rays, non-finite angles): use the dense
    test then.
    """
    n = angles.size
    if n == 0:
        return None
    # --- the rays sorted by direction: ``key`` ascending within one turn, ray ``order[i]`` at key[i]
    if n > 1 and angles[-1] - angles[0] < _TWO_PI and (angles[1:] >= angles[:-1]).all():
        order, key = np.arange(n), angles  # the simulator's scan: already in order, nothing to sort
        largest_angle = max(abs(float(angles[0])), abs(float(angles[-1])))
    else:
        largest_angle = float(np.abs(angles).max())
        if not np.isfinite(largest_angle):
            return None
        wrapped = angles - _TWO_PI * np.floor(angles / _TWO_PI)  # into [0, 2 pi]
        order = np.argsort(wrapped, kind="stable")
        key = wrapped[order]
    key_first = float(key[0])

    q = segments[:, 0] - (ox, oy)  # q = p - o, the first end point seen from o, (S, 2)
    e = segments[:, 1] - segments[:, 0]
    qx, qy, ex, ey = q[:, 0], q[:, 1], e[:, 0], e[:, 1]
    sx, sy = qx + ex, qy + ey  # s = q + e, the second end point seen from o

    # --- each segment's arc of directions [lo, lo + width] seen from o ---------------------------
    cross = qx * sy - qy * sx  # q x s; |q x s| = |e| * (distance from o to the segment's line)
    turn = np.arctan2(cross, qx * sx + qy * sy)  # signed angle from q to s, in [-pi, pi]
    width = np.abs(turn)
    # rounding moves the angles deciding a hit by a few ulp of the coordinates over the distance
    # to the segment, at least the distance to its line |q x s| / |e|; widen each arc by far more
    scale = 2.0 * (abs(ox) + abs(oy) + float(np.abs(segments).max()))
    margin_min = _MARGIN_ABS_RAD + _MARGIN_ULPS * _EPS * largest_angle
    margin = margin_min + (_MARGIN_ULPS * _EPS * scale) * np.hypot(ex, ey) / np.abs(cross)
    width = width + 2.0 * margin
    lo = np.arctan2(qy, qx) + np.minimum(turn, 0.0) - margin  # the clockwise end, widened
    lo = key_first + np.mod(lo - key_first, _TWO_PI)  # the same direction, within the turn of key
    # an arc of pi or more (o on or next to the segment's line, or a NaN): every ray
    every_ray = ~(width < np.pi)

    # --- the rays inside each arc: key unrolled twice, as an arc may run past the last ray -------
    key_twice = np.concatenate((key, key + _TWO_PI))
    # (a ray exactly at an arc's widened end is left out: it is a margin away from the arc)
    first, stop = np.searchsorted(key_twice, np.concatenate((lo, lo + width))).reshape(2, -1)
    first[every_ray], stop[every_ray] = 0, n
    count = stop - first

    # --- the (segment, ray) pairs: segment j's rays sit at unrolled positions first_j .. first_j +
    # count_j - 1; flat position k of segment j (offset_j = count_0 + ... + count_{j-1}) is at
    # unrolled position first_j + k - offset_j, which is ray (that position mod n) of ``order``
    offset = np.cumsum(count) - count
    position = np.arange(offset[-1] + count[-1]) + np.repeat(first - offset, count)
    ray = order.take(position, mode="wrap")
    pair = np.repeat(np.arange(len(segments)), count)  # the segment of each pair
    qx, qy, ex, ey, num_t = qx[pair], qy[pair], ex[pair], ey[pair], (qx * ey - qy * ex)[pair]
    dx, dy = dx[ray], dy[ray]

    # --- the same intersection as the dense test, pair by pair: the same bits ------------------
    denom = ey * dx - ex * dy  # d x e
    t = num_t / denom  # t = (q x e) / (d x e)
    u = (qx * dy - qy * dx) / denom  # u = (q x d) / (d x e)
    hit = (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
    nearest = np.full(n, np.inf)
    np.minimum.at(nearest, ray, np.where(hit, t, np.inf))  # the nearest hit of each ray
    return nearest
