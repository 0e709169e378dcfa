"""Landmarks: the known posts of a map, finding them in a scan, and telling which is which.

Detection works on what any LiDAR driver provides (a ``Scan``):

1. Split the valid returns into clusters of neighbouring beams: a new cluster starts where
   a beam is missing or the range jumps by more than max(``max_jump_m``, ``jump_fraction`` * range).
2. Keep the clusters that look like a post: no wider than the post's diameter (plus a
   tolerance) and standing in front of what is beside them (a wall cut short by an
   occluding post is *behind* its neighbour, so it is dropped).
3. Estimate each post's centre from its beams, knowing its radius r (``_post_centre``),
   and report it as range and bearing from the sensor.

Association is nearest neighbour with a Mahalanobis gate: detection k and landmark j are
paired when the innovation y = z_k - h_j(x) has  y^T S^-1 y < gate,  S = H P H^T + R,
taking the closest pairs first, each landmark and each detection at most once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .._validate import integer_at_least, nonnegative_float, points_array, positive_float
from ..errors import ConfigError
from ..frames import wrap_angle
from ..readings import Scan
from .models import range_bearing_model

__all__ = ["LandmarkMap", "Detections", "detect_landmarks", "Match", "associate"]


@dataclass(frozen=True)
class LandmarkMap:
    """Known landmarks: ``positions_W`` (m, 2) post centres [m] and ``radii_m`` (m,)."""

    positions_W: np.ndarray
    radii_m: np.ndarray

    def __post_init__(self):
        positions = points_array("positions_W", self.positions_W)
        radii = np.broadcast_to(np.array(self.radii_m, dtype=float), (positions.shape[0],)).copy()
        if not np.all(np.isfinite(radii) & (radii > 0.0)):
            raise ConfigError(f"radii_m must be finite and > 0, got {self.radii_m!r}")
        for array in (positions, radii):
            array.setflags(write=False)
        object.__setattr__(self, "positions_W", positions)
        object.__setattr__(self, "radii_m", radii)

    @classmethod
    def from_world(cls, world, max_radius_m: float = 0.15) -> LandmarkMap:
        """The circles of a world no larger than ``max_radius_m``: its posts."""
        circles = [c for c in world.circles if c.radius_m <= max_radius_m]
        if not circles:
            raise ConfigError(f"world {world.name!r} has no circle of radius <= {max_radius_m} m to use as a landmark")
        return cls(np.array([c.center_W for c in circles]), np.array([c.radius_m for c in circles]))

    def __len__(self) -> int:
        return self.positions_W.shape[0]


@dataclass(frozen=True)
class Detections:
    """Posts found in one scan, in the sensor frame: ``ranges_m`` (k,), ``bearings_rad`` (k,), ``n_points`` (k,)."""

    ranges_m: np.ndarray
    bearings_rad: np.ndarray
    n_points: np.ndarray

    def __len__(self) -> int:
        return self.ranges_m.size

    @cached_property
    def z(self) -> np.ndarray:
        """(k, 2) measurements [range, bearing], read-only (made once: a filter reads them at every update)."""
        z = np.column_stack([self.ranges_m, self.bearings_rad])
        z.setflags(write=False)
        return z

    @property
    def centres_sensor(self) -> np.ndarray:
        """(k, 2) post centres in the sensor frame [m]."""
        return np.column_stack([self.ranges_m * np.cos(self.bearings_rad), self.ranges_m * np.sin(self.bearings_rad)])


def _clusters(ranges: np.ndarray, valid: np.ndarray, max_jump_m: float, jump_fraction: float, wraps: bool) -> list[np.ndarray]:
    """Runs of neighbouring valid beams whose ranges step by at most max(max_jump_m, jump_fraction * range)."""
    n = ranges.size
    idx = np.flatnonzero(valid)
    if idx.size == 0:
        return []
    # a break between consecutive valid beams: a missing beam or a range jump
    # the allowed step grows with the range, as the LiDAR's noise does (+-5 % beyond 0.5 m on the LDS-01)
    allowed = np.maximum(max_jump_m, jump_fraction * np.minimum(ranges[idx][1:], ranges[idx][:-1]))
    breaks = (np.diff(idx) > 1) | (np.abs(np.diff(ranges[idx])) > allowed)
    runs = np.split(idx, np.flatnonzero(breaks) + 1)
    # a full revolution closes on itself: the last run continues into the first
    if wraps and len(runs) > 1 and runs[0][0] == 0 and runs[-1][-1] == n - 1:
        if abs(ranges[0] - ranges[n - 1]) <= max(max_jump_m, jump_fraction * min(ranges[0], ranges[n - 1])):
            runs = [np.concatenate([runs[-1], runs[0]])] + runs[1:-1]
    return runs


def _post_centre(ranges_m: np.ndarray, angles_rad: np.ndarray, radius_m: float) -> tuple[float, float]:
    """Range and bearing of the centre of a post of radius r from the beams that hit it.

    The centre's bearing b is the mean of the beams' bearings. A beam at offset
    phi_i = angle_i - b passes the centre at the miss distance u_i = D sin(phi_i) and meets
    the surface at  range_i = D cos(phi_i) - sqrt(r^2 - u_i^2),  so each beam gives
        D_i = (range_i + sqrt(r^2 - u_i^2)) / cos(phi_i),   u_i ~ range_i sin(phi_i),
    and D is their mean. Every step is linear in the ranges, so range noise averages out
    without the bias a nonlinear circle fit picks up from a handful of noisy points.
    """
    # the mean bearing, taken on the unit circle so a cluster across +-pi averages correctly
    bearing = float(np.arctan2(np.sin(angles_rad).mean(), np.cos(angles_rad).mean()))
    phi = angles_rad - bearing
    miss = np.minimum(np.abs(ranges_m * np.sin(phi)), radius_m)
    distances = (ranges_m + np.sqrt(radius_m**2 - miss**2)) / np.cos(phi)
    return float(distances.mean()), wrap_angle(bearing)


def detect_landmarks(
    scan: Scan,
    radius_m: float = 0.05,
    *,
    max_jump_m: float = 0.10,
    jump_fraction: float = 0.10,
    width_tolerance_m: float = 0.04,
    min_points: int = 2,
) -> Detections:
    """Posts of radius ``radius_m`` in ``scan``: centres as range [m] and bearing [rad] from the sensor.

    A cluster counts as a post when the chord between its end points is at most
    2 r + ``width_tolerance_m``, the beams beside it (if valid) are farther away, and it
    holds at least ``min_points`` beams and half of the 2 asin(r / range) / increment beams
    a whole post at its range would return (fewer: a fragment of a wall, cut by noise).
    """
    if not isinstance(scan, Scan):
        raise ConfigError(f"scan must be a turtlelab.Scan, got {type(scan).__name__}")
    radius_m = positive_float("radius_m", radius_m)
    max_jump_m = positive_float("max_jump_m", max_jump_m)
    jump_fraction = nonnegative_float("jump_fraction", jump_fraction)
    width_tolerance_m = positive_float("width_tolerance_m", width_tolerance_m)
    min_points = integer_at_least("min_points", min_points, 1)

    ranges = scan.ranges_m
    valid = scan.valid
    angles = scan.angles_rad
    n = ranges.size
    wraps = abs(abs(n * scan.angle_increment_rad) - 2.0 * np.pi) < 0.5 * abs(scan.angle_increment_rad)

    found_r, found_b, found_n = [], [], []
    for run in _clusters(ranges, valid, max_jump_m, jump_fraction, wraps):
        r, a = ranges[run], angles[run]
        expected_beams = 2.0 * np.arcsin(min(1.0, radius_m / r.min())) / abs(scan.angle_increment_rad)
        if run.size < max(min_points, 0.5 * expected_beams):
            continue
        # the chord between its end points, in the sensor frame
        (r_first, r_last), (a_first, a_last) = r[[0, -1]].tolist(), a[[0, -1]].tolist()
        chord_m = math.hypot(r_last * math.cos(a_last) - r_first * math.cos(a_first), r_last * math.sin(a_last) - r_first * math.sin(a_first))
        if chord_m > 2.0 * radius_m + width_tolerance_m:
            continue
        # foreground: each neighbouring beam is missing, invalid, or farther than the cluster's edge
        in_front = True
        for edge, neighbour in ((run[0], run[0] - 1), (run[-1], run[-1] + 1)):
            if not wraps and not 0 <= neighbour < n:
                continue
            neighbour %= n
            if valid[neighbour] and ranges[neighbour] < ranges[edge]:
                in_front = False
        if not in_front:
            continue
        distance, bearing = _post_centre(r, a, radius_m)
        found_r.append(distance)
        found_b.append(bearing)
        found_n.append(run.size)
    return Detections(np.array(found_r), np.array(found_b), np.array(found_n, dtype=int))


@dataclass(frozen=True)
class Match:
    """Detection ``detection`` paired with landmark ``landmark``; ``distance2`` is y^T S^-1 y."""

    detection: int
    landmark: int
    distance2: float


def associate(
    pose,
    covariance: np.ndarray,
    detections: Detections,
    landmarks: LandmarkMap,
    R: np.ndarray,
    gate: float,
    lidar_offset_R=(0.0, 0.0),
    *,
    predicted: tuple[np.ndarray, np.ndarray] | None = None,
) -> list[Match]:
    """Nearest-neighbour pairs of detections and landmarks inside the Mahalanobis gate.

    For every pair: y = z_k - h_j(x) (bearing wrapped), S = H_j P H_j^T + R, d^2 = y^T S^-1 y.
    Pairs with d^2 < ``gate`` are taken closest first; each detection and landmark once.
    ``predicted``: (h (m, 2), H (m, 2, 3)) of every landmark at ``pose``, when the caller has
    them already (the filter's update uses the same ones).
    """
    gate = positive_float("gate", gate)
    if len(detections) == 0:
        return []
    # every landmark j at once: h_j (m, 2), H_j (m, 2, 3), S_j = H_j P H_j^T + R (m, 2, 2)
    if predicted is None:
        predicted = range_bearing_model(pose, landmarks.positions_W, lidar_offset_R)
    h, H = predicted
    S = (H @ covariance @ H.transpose(0, 2, 1) + R).tolist()  # (m, 2, 2), symmetric
    z = detections.z.tolist()
    # pair by pair in Python floats (a scan has a handful of detections, a map a handful of posts):
    # y = [r_k - r_j, wrap(b_k - b_j)] as residual_range_bearing forms it, and with
    # S_j = [[a, b], [b, c]],  S_j^-1 = [[c, -b], [-b, a]] / (a c - b^2)
    candidates = []
    for j, ((r_j, b_j), ((a, b), (_, c))) in enumerate(zip(h.tolist(), S)):
        det = a * c - b * b
        for k, (r_k, b_k) in enumerate(z):
            y_r, y_b = r_k - r_j, wrap_angle(b_k - b_j)
            d2 = (c * y_r * y_r - 2.0 * b * y_r * y_b + a * y_b * y_b) / det  # y^T S_j^-1 y
            if d2 < gate:
                candidates.append((d2, k, j))
    matches, used_k, used_j = [], set(), set()
    for d2, k, j in sorted(candidates):
        if k not in used_k and j not in used_j:
            matches.append(Match(k, j, d2))
            used_k.add(k)
            used_j.add(j)
    return matches
