"""The LiDAR scan type and the geometry of its beams.

Beam i points at ``angle_min_rad + i * angle_increment_rad`` in the sensor frame,
counter-clockwise from forward (REP 103). Code never assumes 360 beams or index = degree.
Invalid returns arrive differently per driver (LDS-01: 0.0, LDS-02: NaN, Gazebo: inf);
``Scan.valid`` marks every one of them, whatever the raw value, and helpers skip them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ._validate import finite_float, instance_of, nonnegative_float, point_array, positive_float
from .errors import ConfigError, unknown_name_error
from .frames import robot_to_world

__all__ = ["Scan", "ClosestPoint", "closest_point", "SearchBox", "Offset", "scan_offset"]


@dataclass(frozen=True)
class Scan:
    """One full LiDAR revolution.

    ranges_m: (n,) raw ranges as the driver reported them [m] (invalid ones kept as they came)
    angle_min_rad, angle_increment_rad: beam i at angle_min + i * increment in the sensor frame
    range_min_m, range_max_m: the sensor's valid window [m], finite with 0 <= min < max
    stamp_s: time of the revolution [s]
    sensor_offset_m: (x, y) of the sensor in the robot frame (the Burger's LiDAR sits 32 mm behind the axle)
    """

    ranges_m: np.ndarray
    angle_min_rad: float
    angle_increment_rad: float
    range_min_m: float
    range_max_m: float
    stamp_s: float
    sensor_offset_m: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self):
        ranges = np.array(self.ranges_m, dtype=float).reshape(-1)
        if ranges.size == 0:
            raise ConfigError("ranges_m must hold at least one beam, got an empty array")
        try:
            increment = float(self.angle_increment_rad)
        except (TypeError, ValueError):
            increment = math.nan
        if not (math.isfinite(increment) and increment != 0.0):
            raise ConfigError(f"angle_increment_rad must be finite and non-zero, got {self.angle_increment_rad!r}")
        # a NaN or inverted range window would silently mark every beam invalid
        range_min_m = nonnegative_float("range_min_m", self.range_min_m)
        range_max_m = finite_float("range_max_m", self.range_max_m)
        if not range_max_m > range_min_m:
            raise ConfigError(f"range_max_m must exceed range_min_m = {self.range_min_m!r}, got {self.range_max_m!r}")
        checked = {
            "angle_min_rad": finite_float("angle_min_rad", self.angle_min_rad),
            "angle_increment_rad": increment,
            "range_min_m": range_min_m,
            "range_max_m": range_max_m,
            "stamp_s": finite_float("stamp_s", self.stamp_s),
            "sensor_offset_m": tuple(point_array("sensor_offset_m", self.sensor_offset_m).tolist()),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)
        ranges.setflags(write=False)
        object.__setattr__(self, "ranges_m", ranges)

    def __len__(self) -> int:
        return self.ranges_m.size

    @property
    def angles_rad(self) -> np.ndarray:
        """(n,) beam angles in the sensor frame [rad]."""
        return self.angle_min_rad + self.angle_increment_rad * np.arange(self.ranges_m.size)

    @property
    def valid(self) -> np.ndarray:
        """(n,) True where the beam returned a range inside [range_min, range_max]."""
        r = self.ranges_m
        with np.errstate(invalid="ignore"):
            return np.isfinite(r) & (r >= self.range_min_m) & (r <= self.range_max_m)

    def points_sensor(self) -> np.ndarray:
        """(k, 2) valid returns as points in the sensor frame [m]."""
        ok = self.valid
        r, a = self.ranges_m[ok], self.angles_rad[ok]
        return np.column_stack([r * np.cos(a), r * np.sin(a)])

    def points_robot(self) -> np.ndarray:
        """(k, 2) valid returns in the robot frame [m] (sensor points shifted by the mount offset)."""
        return self.points_sensor() + np.asarray(self.sensor_offset_m, dtype=float)

    def points_world(self, pose_WR) -> np.ndarray:
        """(k, 2) valid returns in the world frame, seen from the robot pose ``pose_WR`` [m]."""
        return robot_to_world(self.points_robot(), pose_WR)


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
    beams = np.flatnonzero(scan.valid)
    bearing = np.arctan2(points[:, 1], points[:, 0])
    inside = (bearing > lo) & (bearing < hi)
    if not inside.any():
        return None
    distance = np.hypot(points[:, 0], points[:, 1])
    k = np.flatnonzero(inside)[np.argmin(distance[inside])]
    return ClosestPoint(float(distance[k]), points[k].copy(), float(bearing[k]), int(beams[k]))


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
    closest = closest_point(scan, fov_rad)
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
