"""The report's obstacle offsets (lab 05): the closest point in a field of view, the search box, the offset rules.

These are the report's heuristics for steering past an obstacle seen in the LiDAR scan
(its sections 3.3 and 4.2.1), written in REP 103. The scan type itself is
``turtlelab.readings.Scan``.
"""

from __future__ import annotations

import math

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ._validate import finite_float, instance_of, nonnegative_float, positive_float
from .errors import ConfigError, unknown_name_error
from .readings import Scan

__all__ = ["ClosestPoint", "closest_point", "SearchBox", "Offset", "offset_for", "scan_offset", "OFFSET_RULES"]


# ----- the report's obstacle offsets (its sections 3.3 and 4.2.1) ------------------------------
#
# Frames. Everything below lives in the robot frame R of REP 103 (base_link: origin on the
# wheel axle, x forward, y left), not in the LiDAR's frame: the Burger's LiDAR sits 32 mm
# behind the axle, and ``Scan.points_robot()`` shifts every return by that mount offset.
# The search box starts at the axle, so "in front" means x_R > 0; a return 2 cm behind the
# LiDAR but 1 cm in front of the axle is in front of the robot.
#
# The report's MATLAB code wrote "in front" as x < 0 and limited the field of view to beam
# angles in (-pi, 0); lab 05 shows how its numbers map onto REP 103. Here the field of view
# is the half-plane ahead, bearings in (-pi/2, pi/2) seen from the axle.

OFFSET_RULES = ("constant", "proportional")


class ClosestPoint(NamedTuple):
    """The nearest valid return inside a field of view.

    distance_m: from the frame's origin [m]; point: (x, y) in that frame [m];
    bearing_rad: atan2(y, x); beam: index of the beam in the scan.
    """

    distance_m: float
    point: np.ndarray
    bearing_rad: float
    beam: int

    def __str__(self) -> str:
        x, y = self.point
        return f"beam {self.beam}: {self.distance_m:.3f} m at {math.degrees(self.bearing_rad):+.1f} deg, point ({x:+.3f}, {y:+.3f}) m"


def closest_point(scan: Scan, fov_rad: tuple[float, float] = (-np.pi / 2, np.pi / 2), *, frame: str = "robot") -> ClosestPoint | None:
    """The report's ``closest_point``: the nearest valid return whose bearing lies in ``fov_rad``.

    Invalid beams (0.0, NaN, inf, out of the range window) are skipped. ``frame`` is
    "robot" (the default: distance and bearing seen from the axle, points in base_link) or
    "sensor" (seen from the LiDAR, as its raw beam angles). The field of view is the open
    interval fov_rad[0] < bearing < fov_rad[1], like the report's ``> -pi && < 0``.
    Returns None when no valid return lies in the field of view.
    """
    lo, hi = (finite_float("fov_rad[0]", fov_rad[0]), finite_float("fov_rad[1]", fov_rad[1]))
    if not lo < hi:
        raise ConfigError(f"fov_rad must be (low, high) with low < high, got {fov_rad!r}")
    if frame == "robot":
        points = scan.points_robot()
    elif frame == "sensor":
        points = scan.points_sensor()
    else:
        raise unknown_name_error("frame", frame, ("robot", "sensor"))
    if not len(points):
        return None
    x, y = points.T
    bearing = np.arctan2(y, x)
    inside = (bearing > lo) & (bearing < hi)
    # the nearest point inside: points outside the field of view count as infinitely far
    distance = np.where(inside, np.hypot(x, y), np.inf)
    k = int(np.argmin(distance))
    if not inside[k]:
        return None
    beam = int(np.flatnonzero(scan.valid)[k])  # the k-th valid beam
    return ClosestPoint(float(distance[k]), points[k].copy(), float(bearing[k]), beam)


@dataclass(frozen=True)
class SearchBox:
    """The report's rectangular search space in front of the robot, in the robot frame R.

    A point p_R = (x, y) is inside when  0 < x < th_x_m  and  |y| < th_y_m  (the report's
    th.x and th.y). x is measured from the wheel axle (base_link), not from the LiDAR.
    """

    th_x_m: float = 0.30
    th_y_m: float = 0.20

    def __post_init__(self):
        positive_float("th_x_m", self.th_x_m)
        positive_float("th_y_m", self.th_y_m)

    def contains(self, points_R) -> np.ndarray:
        """True for each point (2,) or (n, 2) of the robot frame inside the box."""
        p = np.asarray(points_R, dtype=float)
        return (p[..., 0] > 0.0) & (p[..., 0] < self.th_x_m) & (np.abs(p[..., 1]) < self.th_y_m)

    def corners(self) -> np.ndarray:
        """(4, 2) corners in the robot frame, counter-clockwise from the rear right."""
        return np.array([[0.0, -self.th_y_m], [self.th_x_m, -self.th_y_m], [self.th_x_m, self.th_y_m], [0.0, self.th_y_m]])


class Offset(NamedTuple):
    """What ``scan_offset`` decided: the sideways shift and why.

    offset_m: shift along the robot's y axis (+ = to the left) to add to the path [m]
    closest: the closest point in the field of view (None if the scan saw nothing there)
    in_box: whether that point lies in the search box; side: "left", "right" or None
    """

    offset_m: float
    closest: ClosestPoint | None
    in_box: bool
    side: str | None


def scan_offset(
    scan: Scan,
    box: SearchBox = SearchBox(),
    *,
    parking_mode: bool = False,
    rule: str = "constant",
    driving_m: float = 0.15,
    parking_m: float = 0.08,
    fov_rad: tuple[float, float] = (-np.pi / 2, np.pi / 2),
) -> Offset:
    """The report's offset function: steer away from the side of the closest obstacle.

    The closest point of the field of view ``fov_rad`` (``closest_point``), judged by
    ``offset_for``; the rules are written there.
    """
    return offset_for(closest_point(scan, fov_rad), box, parking_mode=parking_mode, rule=rule, driving_m=driving_m, parking_m=parking_m)


def offset_for(
    closest: ClosestPoint | None,
    box: SearchBox = SearchBox(),
    *,
    parking_mode: bool = False,
    rule: str = "constant",
    driving_m: float = 0.15,
    parking_m: float = 0.08,
) -> Offset:
    """The offset for a closest point already found (``closest_point``'s answer, or None: nothing seen).

    The closest point c = (c_x, c_y) of the field of view (robot frame) is tested against
    the search box. Outside it, the offset is 0. Inside, the robot shifts away from it:
    an obstacle on the right (c_y < 0) gives a shift to the left (+), and vice versa.

    rule "constant" (the report's code):      offset = -sign(c_y) * d,   d = 0.15 m driving, 0.08 m parking
    rule "proportional" (its section 4.2.1):  offset = -sign(c_y) * (th_y - |c_y|),  halved in parking mode

    The proportional shift is what moves the obstacle just out of the box sideways:
    the report's  const = -(th.y - min.y)  for an obstacle on the left and
    const = +(th.y + min.y)  for one on the right (min.y < 0) are both this formula.
    A point exactly on the centre line (c_y = 0) counts as neither side, as in the report.
    """
    if rule not in OFFSET_RULES:
        raise unknown_name_error("offset rule", rule, OFFSET_RULES)
    instance_of("box", box, SearchBox, "turtlelab.SearchBox")
    driving_m = nonnegative_float("driving_m", driving_m)
    parking_m = nonnegative_float("parking_m", parking_m)
    if closest is None or not bool(box.contains(closest.point)):
        return Offset(0.0, closest, False, None)
    c_y = float(closest.point[1])
    if c_y == 0.0:
        return Offset(0.0, closest, True, None)
    away = -float(np.sign(c_y))  # +1: shift left, away from an obstacle on the right
    side = "left" if c_y > 0 else "right"
    if rule == "constant":
        magnitude = parking_m if parking_mode else driving_m
    else:
        # d = th_y - |c_y|: how far the obstacle sits inside the box's side edge
        magnitude = (box.th_y_m - abs(c_y)) * (0.5 if parking_mode else 1.0)
    return Offset(away * magnitude, closest, True, side)
