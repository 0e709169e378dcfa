"""Distances in the plane: from points to segments, polylines and circle rims.

One vectorised implementation serves the simulator's clearance, the map quality check, the
parking path divergence and the labs. Shapes are plain arrays, so nothing here knows about
worlds or backends:

    segments  (S, 2, 2)  rows [[a_x, a_y], [b_x, b_y]], the segment a -> b
    circles   (C, 3)     rows [c_x, c_y, r]

The nearest point of the segment a + s (b - a), s in [0, 1], to a point p is at

    s* = clip((p - a).(b - a) / |b - a|^2, 0, 1),       d = |p - a - s* (b - a)|

(a segment of zero length is its point a), and the distance from p to the rim of a circle
(c, r) is  d = | |p - c| - r |,  the same from inside as from outside.
"""

from __future__ import annotations

import numpy as np

from .errors import ConfigError

__all__ = ["segment_distances_m", "distance_to_shapes_m", "polyline_segments", "polyline_distance_m"]

# points x segments handled at once by distance_to_shapes_m: bounds its scratch arrays to a few MB
_PAIRS_PER_CHUNK = 1 << 18
_TINY = np.finfo(float).tiny


def _points(name: str, value) -> np.ndarray:
    points = np.asarray(value, dtype=float)
    if points.ndim == 0 or points.shape[-1] != 2:
        raise ConfigError(f"{name} must be a point (2,) or an array (..., 2) of points, got shape {points.shape}")
    return points


def _segments(value) -> np.ndarray:
    if value is None:
        return np.zeros((0, 2, 2))
    segments = np.asarray(value, dtype=float)
    if segments.size == 0:
        return np.zeros((0, 2, 2))
    if segments.ndim != 3 or segments.shape[1:] != (2, 2):
        raise ConfigError(f"segments must be an (S, 2, 2) array of [[a_x, a_y], [b_x, b_y]] rows, got shape {segments.shape}")
    return segments


def _circles(value) -> np.ndarray:
    if value is None:
        return np.zeros((0, 3))
    circles = np.asarray(value, dtype=float)
    if circles.size == 0:
        return np.zeros((0, 3))
    if circles.ndim != 2 or circles.shape[1] != 3:
        raise ConfigError(f"circles must be a (C, 3) array of [c_x, c_y, r] rows, got shape {circles.shape}")
    return circles


def _segment_distances(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """(n, S) distances for points (n, 2) and segments (S, 2, 2), already checked."""
    a_x, a_y = segments[:, 0, 0], segments[:, 0, 1]
    e_x, e_y = segments[:, 1, 0] - a_x, segments[:, 1, 1] - a_y  # e = b - a
    # |e|^2, kept above zero: a segment of zero length has (p - a).e = 0, so s* = 0
    length2 = np.maximum(e_x * e_x + e_y * e_y, _TINY)
    d_x = points[:, 0:1] - a_x  # p - a, (n, S)
    d_y = points[:, 1:2] - a_y
    # s* = clip((p - a).e / |e|^2, 0, 1)
    s = (d_x * e_x + d_y * e_y) / length2
    np.clip(s, 0.0, 1.0, out=s)
    # d = |p - a - s* e|
    return np.hypot(d_x - s * e_x, d_y - s * e_y)


def segment_distances_m(points, segments) -> np.ndarray:
    """(..., S) distance [m] from each point (..., 2) to each segment (S, 2, 2).

    See the module docstring for the formula. ``points`` may be a single (2,) point, which
    gives an (S,) result.
    """
    points = _points("points", points)
    segments = _segments(segments)
    flat = points.reshape(-1, 2)
    return _segment_distances(flat, segments).reshape(*points.shape[:-1], len(segments))


def distance_to_shapes_m(points, segments=None, circles=None) -> np.ndarray:
    """(...) distance [m] from each point (..., 2) to the nearest segment or circle rim; inf if none.

    segments: (S, 2, 2) or None; circles: (C, 3) rows [c_x, c_y, r] or None. Large inputs
    are handled in chunks of points, so memory stays small however many points there are.
    """
    points = _points("points", points)
    segments, circles = _segments(segments), _circles(circles)
    flat = points.reshape(-1, 2)
    chunk = max(1, _PAIRS_PER_CHUNK // max(1, len(segments) + len(circles)))
    if len(flat) <= chunk:  # one chunk (a single point, the simulator's clearance): no scratch array
        return _nearest_shape(flat, segments, circles).reshape(points.shape[:-1])
    nearest = np.empty(len(flat))
    for start in range(0, len(flat), chunk):
        nearest[start : start + chunk] = _nearest_shape(flat[start : start + chunk], segments, circles)
    return nearest.reshape(points.shape[:-1])


def _nearest_shape(points: np.ndarray, segments: np.ndarray, circles: np.ndarray) -> np.ndarray:
    """(n,) distance from each point (n, 2) to the nearest segment or circle rim, inf if none; already checked."""
    nearest = _segment_distances(points, segments).min(axis=1) if len(segments) else np.full(len(points), np.inf)
    if len(circles):
        # d = | |p - c| - r |
        rim = np.abs(np.hypot(points[:, 0:1] - circles[:, 0], points[:, 1:2] - circles[:, 1]) - circles[:, 2])
        np.minimum(nearest, rim.min(axis=1), out=nearest)
    return nearest


def polyline_segments(vertices, *, closed: bool = False) -> np.ndarray:
    """(k - 1, 2, 2) segments joining consecutive vertices (k, 2); (k, 2, 2) with ``closed``,
    which adds the segment from the last vertex back to the first."""
    vertices = np.asarray(vertices, dtype=float)
    if vertices.ndim != 2 or vertices.shape[1] != 2 or len(vertices) < 2:
        raise ConfigError(f"vertices must be a (k, 2) array of k >= 2 points, got shape {vertices.shape}")
    ends = np.roll(vertices, -1, axis=0) if closed else vertices[1:]
    starts = vertices if closed else vertices[:-1]
    return np.stack([starts, ends], axis=1)


def polyline_distance_m(points, vertices, *, closed: bool = False) -> np.ndarray:
    """(...) distance [m] from each point (..., 2) to the polyline through ``vertices`` (k, 2)."""
    return distance_to_shapes_m(points, polyline_segments(vertices, closed=closed))
