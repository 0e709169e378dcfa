"""Lab 05's exercises: the report's obstacle offsets, written by the student in REP 103.

5.1  the closest valid return in the 180 deg view ahead, seen from the axle   (offsets.closest_point)
5.2  is a point in the search box?                                           (SearchBox.contains)
5.3  the report's constant offset                                            (offsets.offset_for, rule "constant")
5.4  the proportional offset of the report's discussion                      (offsets.offset_for, rule "proportional")

The scans of 5.1 are written beam by beam (a round room 2 m away, and a few beams set to
what a post, a reflection or a driver's invalid value would give), so each case shows one
thing: a post ahead or behind, 0.0 / NaN / inf beams, a return inside the robot, a scan
that does not start at beam 0 = forward.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..frames import wrap_angle
from ..offsets import ClosestPoint, SearchBox, closest_point, offset_for
from ..readings import Scan
from ..spec import BURGER, LDS01
from ._core import Case, Exercise, Mistake, same_answer

__all__ = ["EXERCISES"]

LIDAR_OFFSET_R = tuple(BURGER.lidar_offset_R)  # (-0.032, 0.0): the LiDAR in the robot frame [m]


@dataclass(frozen=True, repr=False)
class _CaseScan(Scan):
    """A Scan that says in a few words what it holds, for the check's report."""

    summary: str = ""

    def __repr__(self) -> str:
        return f"<{len(self)} beams, {self.summary}>"


def _scan(beams: dict[int, float], *, n: int = 360, angle_min_rad: float = 0.0, background_m: float = 2.0) -> Scan:
    """A scan of ``n`` beams over a full turn: every beam reads ``background_m`` except those in ``beams``."""
    ranges = np.full(n, background_m)
    for index, value in beams.items():
        ranges[index % n] = value
    start = "beam 0 forward" if angle_min_rad == 0.0 else f"beam 0 at {math.degrees(angle_min_rad):+.0f} deg"
    summary = f"{start}, {360 / n:g} deg apart, {background_m:g} m all round but"
    return _CaseScan(ranges, angle_min_rad, 2.0 * math.pi / n, LDS01.range_min_m, LDS01.range_max_m, 0.0, LIDAR_OFFSET_R, summary)


def _post(first: int, last: int, range_m: float) -> dict[int, float]:
    """Beams ``first`` .. ``last`` (inclusive, may wrap past 0) reading ``range_m``: a post, seen flat."""
    return {i: range_m for i in range(first, last + 1)}


# ----- 5.1 the closest point ahead -----------------------------------------------------------


def _closest_ahead(scan):
    return closest_point(scan)


def _closest_from(scan, keep, fov=(-math.pi / 2, math.pi / 2), *, from_sensor=False, fov_from_beam=False):
    """The closest of the beams ``keep`` whose bearing lies in ``fov``: the pieces of the mistakes below."""
    ranges, angles = scan.ranges_m, scan.angles_rad
    with np.errstate(invalid="ignore"):  # inf * cos(90 deg) is NaN: the mistakes keep such beams
        points_S = np.column_stack([ranges * np.cos(angles), ranges * np.sin(angles)])
        points = points_S if from_sensor else points_S + np.asarray(scan.lidar_offset_R)
        bearing = wrap_angle(angles) if fov_from_beam else np.arctan2(points[:, 1], points[:, 0])
        candidates = np.flatnonzero(keep & (bearing > fov[0]) & (bearing < fov[1]))
        distance = np.hypot(points[:, 0], points[:, 1])
    if candidates.size == 0:
        return None
    k = int(candidates[np.argmin(distance[candidates])])  # np.argmin picks a NaN if there is one
    return ClosestPoint(float(distance[k]), points[k].copy(), float(np.arctan2(points[k, 1], points[k, 0])), k)


def _cp_report_window(scan):
    return _closest_from(scan, scan.valid, (-math.pi, 0.0), fov_from_beam=True)


def _cp_sensor_frame(scan):
    return _closest_from(scan, scan.valid, from_sensor=True)


def _cp_fov_from_beam(scan):
    return _closest_from(scan, scan.valid, fov_from_beam=True)


def _cp_not_zero(scan):
    return _closest_from(scan, scan.ranges_m != 0.0)


def _cp_whole_turn(scan):
    return _closest_from(scan, scan.valid, (-math.pi - 1.0, math.pi + 1.0))


def _same_closest(expected, got) -> bool:
    """Both None, or the same (distance, point, bearing) and the same beam index."""
    if expected is None or got is None:
        return expected is None and got is None
    try:
        distance, point, bearing, beam = got
    except (TypeError, ValueError):
        return False
    return (
        same_answer(expected.distance_m, distance)
        and same_answer(expected.point, point)
        and same_answer(expected.bearing_rad, bearing)
        and isinstance(beam, (int, np.integer))
        and int(beam) == expected.beam
    )


CLOSEST_POINT = Exercise(
    "5.1",
    "the closest point in the 180 deg view ahead",
    reference=_closest_ahead,
    cases=[
        Case((_scan(_post(15, 20, 0.30)),), "a post ahead on the left (beams 15-20 at 0.30 m)"),
        Case((_scan(_post(340, 345, 0.25)),), "a post ahead on the right (beams 340-345 at 0.25 m)"),
        Case((_scan({**_post(178, 182, 0.20), **_post(28, 32, 0.80)}),), "the nearest return is behind the robot (0.20 m at beam 180)"),
        Case((_scan({**_post(-10, 10, 0.0), **_post(48, 52, 0.60)}),), "LDS-01: beams 350-10 read 0.0 (no return)"),
        Case((_scan({**_post(-5, 5, math.nan), **_post(300, 303, 0.9)}),), "LDS-02: beams 355-5 read NaN (no return)"),
        Case((_scan({**_post(90, 270, math.inf), **_post(60, 62, 1.1)}),), "Gazebo: the rear half reads inf"),
        Case((_scan({10: 0.05, **_post(20, 22, 0.40)}),), "beam 10 reads 0.05 m, below range_min: a reflection off the robot"),
        Case((_scan({84: 0.25, 80: 0.26}),), "a post beside the axle: its nearest beam (84) is behind the axle, beam 80 is ahead"),
        Case((_scan(_post(-2, 2, 0.50)),), "a post straight ahead, on the centre line"),
        Case((_scan({**_post(360 + 60, 360 + 63, 0.35)}, n=720, angle_min_rad=-math.pi),), "720 beams from -pi: beam 0 looks backwards"),
        Case((_scan({**_post(-89, 89, 0.0), 180: 0.3}),), "nothing valid ahead: None"),
        Case((_scan(_post(0, 359, math.nan)),), "every beam invalid: None"),
    ],
    arg_names=("scan",),
    mistakes=[
        Mistake(
            "report's window",
            "the report's `Angles > -pi && < 0` keeps the robot's right half in REP 103 (its frame put the view there); "
            "the view ahead is -pi/2 < bearing < pi/2.",
            _cp_report_window,
        ),
        Mistake(
            "offset forgotten",
            "the LiDAR sits 32 mm behind the axle: add scan.lidar_offset_R to each point (sensor -> robot frame), "
            "then measure distance and bearing from the axle.",
            _cp_sensor_frame,
        ),
        Mistake(
            "view from the LiDAR",
            "the points are right, but the view is judged from the LiDAR's beam angle: take the bearing atan2(y_R, x_R) "
            "of the point in the robot frame, so a return just behind the axle is out of the view.",
            _cp_fov_from_beam,
        ),
        Mistake(
            "invalid beams kept",
            "skip every invalid beam: 0.0 (LDS-01), NaN (LDS-02), inf (Gazebo) and anything outside "
            "[scan.range_min_m, scan.range_max_m] (scan.valid marks them all); the report's `~= 0` catches only the first.",
            _cp_not_zero,
        ),
        Mistake(
            "no field of view",
            "you searched the whole turn: keep only the 180 deg ahead, -pi/2 < bearing < pi/2, so obstacles behind do not count.",
            _cp_whole_turn,
        ),
    ],
    compare=_same_closest,
    points=3,
)


# ----- 5.2 the search box --------------------------------------------------------------------


def _in_box(point_R, box):
    return bool(box.contains(point_R))


def _box_report_frame(point_R, box):
    x, y = point_R
    return bool(-box.th_x_m < x < 0.0 and abs(y) < box.th_y_m)


def _box_half_width(point_R, box):
    x, y = point_R
    return bool(0.0 < x < box.th_x_m and abs(y) < box.th_y_m / 2)


def _box_one_sided(point_R, box):
    x, y = point_R
    return bool(0.0 < x < box.th_x_m and y < box.th_y_m)


def _box_from_lidar(point_R, box):
    x, y = point_R
    x_S = x - LIDAR_OFFSET_R[0]  # the point seen from the LiDAR
    return bool(0.0 < x_S < box.th_x_m and abs(y) < box.th_y_m)


def _box_swapped(point_R, box):
    x, y = point_R
    return bool(0.0 < x < box.th_y_m and abs(y) < box.th_x_m)


def _box_closed(point_R, box):
    x, y = point_R
    return bool(0.0 <= x <= box.th_x_m and abs(y) <= box.th_y_m)


_BOX = SearchBox(0.30, 0.20)
_NARROW = SearchBox(0.50, 0.10)
SEARCH_BOX = Exercise(
    "5.2",
    "is a point in the search box?",
    reference=_in_box,
    cases=[
        Case((np.array([0.20, 0.08]), _BOX), "ahead on the left"),
        Case((np.array([0.20, -0.08]), _BOX), "ahead on the right"),
        Case((np.array([0.25, 0.15]), _BOX), "ahead, near the left edge"),
        Case((np.array([0.45, 0.0]), _BOX), "too far ahead"),
        Case((np.array([-0.20, 0.05]), _BOX), "behind the axle"),
        Case((np.array([0.20, -0.30]), _BOX), "beside the box, on the right"),
        Case((np.array([0.20, 0.30]), _BOX), "beside the box, on the left"),
        Case((np.array([0.0, 0.05]), _BOX), "exactly on the axle's line x = 0 (an open box: outside)"),
        Case((np.array([0.30, 0.05]), _BOX), "exactly on the far edge x = th_x"),
        Case((np.array([0.10, -0.20]), _BOX), "exactly on the side edge |y| = th_y"),
        Case((np.array([0.29, 0.0]), _BOX), "just inside the far edge"),
        Case((np.array([-0.02, 0.0]), _BOX), "2 cm behind the axle, 12 mm in front of the LiDAR"),
        Case((np.array([0.40, 0.05]), _NARROW), "a deep, narrow box: ahead"),
        Case((np.array([0.10, 0.12]), _NARROW), "a deep, narrow box: beside it"),
    ],
    arg_names=("point_R", "box"),
    mistakes=[
        Mistake(
            "report's frame",
            "the report's `min.x < 0 && min.x > -th.x` is in its own frame, where x < 0 is ahead; in REP 103 ahead is "
            "0 < x < th_x_m.",
            _box_report_frame,
        ),
        Mistake("half width", "th_y_m is the half width: the box is 2 th_y_m wide, |y| < th_y_m.", _box_half_width),
        Mistake("one-sided y", "test |y| < th_y_m: a point far to the right has y < th_y_m too.", _box_one_sided),
        Mistake(
            "box from the LiDAR",
            "the point is already in the robot frame, and the box starts at the axle (x = 0), not at the LiDAR.",
            _box_from_lidar,
        ),
        Mistake("th_x and th_y swapped", "th_x_m is the depth (along x, ahead) and th_y_m the half width (along y).", _box_swapped),
        Mistake("edges inside", "the report's tests are strict (<, >): a point exactly on an edge is outside the box.", _box_closed),
    ],
    points=2,
)


# ----- 5.3 and 5.4 the offsets ---------------------------------------------------------------


def _as_closest(point_R) -> ClosestPoint | None:
    if point_R is None:
        return None
    point = np.asarray(point_R, dtype=float)
    return ClosestPoint(float(np.hypot(*point)), point, float(np.arctan2(point[1], point[0])), -1)


def _constant_offset(point_R, box, parking_mode=False):
    return offset_for(_as_closest(point_R), box, parking_mode=parking_mode, rule="constant").offset_m


def _proportional_offset(point_R, box, parking_mode=False):
    return offset_for(_as_closest(point_R), box, parking_mode=parking_mode, rule="proportional").offset_m


def _signed(point_R, box, magnitude, *, toward=False, check_box=True, centre_counts=False):
    """-sign(c_y) * magnitude inside the box (0 outside), with one piece changed for a mistake."""
    if point_R is None:
        return 0.0
    x, y = point_R
    if check_box and not (0.0 < x < box.th_x_m and abs(y) < box.th_y_m):
        return 0.0
    if y == 0.0 and not centre_counts:
        return 0.0
    away = -1.0 if y > 0 else 1.0
    return (-away if toward else away) * magnitude


def _offset_cases(parking_label: str) -> list[Case]:
    return [
        Case((np.array([0.20, 0.08]), _BOX), "an obstacle ahead on the left"),
        Case((np.array([0.20, -0.08]), _BOX), "an obstacle ahead on the right"),
        Case((np.array([0.20, 0.17]), _BOX), "on the left, near the box's edge"),
        Case((np.array([0.15, -0.02]), _BOX), "on the right, near the centre line"),
        Case((np.array([0.20, 0.08]), _BOX, True), f"on the left, parking mode ({parking_label})"),
        Case((np.array([0.20, -0.12]), _BOX, True), f"on the right, parking mode ({parking_label})"),
        Case((np.array([0.45, 0.05]), _BOX), "too far ahead: outside the box"),
        Case((np.array([-0.10, 0.05]), _BOX), "behind the axle"),
        Case((np.array([0.20, 0.25]), _BOX), "beside the box"),
        Case((np.array([0.20, 0.0]), _BOX), "exactly on the centre line: neither of the report's branches"),
        Case((None, _BOX), "nothing seen ahead (point_R is None)"),
        Case((np.array([0.40, -0.05]), _NARROW), "a deep, narrow box"),
    ]


CONSTANT_OFFSET = Exercise(
    "5.3",
    "the report's constant offset",
    reference=_constant_offset,
    cases=_offset_cases("0.08 m"),
    arg_names=("point_R", "box", "parking_mode"),
    mistakes=[
        Mistake(
            "toward the obstacle",
            "shift away from the obstacle: one on the left (c_y > 0) gives a negative offset (to the right), as the report's const = -(0.15).",
            lambda p, box, parking_mode=False: _signed(p, box, 0.08 if parking_mode else 0.15, toward=True),
        ),
        Mistake(
            "box not checked",
            "only an obstacle inside the search box shifts the path: outside it the offset is 0.",
            lambda p, box, parking_mode=False: _signed(p, box, 0.08 if parking_mode else 0.15, check_box=False),
        ),
        Mistake(
            "parking mode ignored",
            "in parking mode the report shifts by 0.08 m, not 0.15 m.",
            lambda p, box, parking_mode=False: _signed(p, box, 0.15),
        ),
        Mistake(
            "constants swapped",
            "0.15 m while driving, 0.08 m in parking mode: you have them the other way round.",
            lambda p, box, parking_mode=False: _signed(p, box, 0.15 if parking_mode else 0.08),
        ),
        Mistake(
            "centre line shifted",
            "an obstacle exactly on the centre line (c_y = 0) fires neither of the report's branches (min.y > 0, min.y < 0): the offset is 0.",
            lambda p, box, parking_mode=False: _signed(p, box, 0.08 if parking_mode else 0.15, centre_counts=True),
        ),
    ],
    points=2,
)


def _proportional(p, box, parking_mode=False, **changes):
    if p is None:
        return 0.0
    inside_m = box.th_y_m - abs(p[1])
    return _signed(p, box, inside_m * (0.5 if parking_mode else 1.0), **changes)


def _prop_distance_from_centre(p, box, parking_mode=False):
    return 0.0 if p is None else _signed(p, box, abs(p[1]) * (0.5 if parking_mode else 1.0))


def _prop_right_side_sign(p, box, parking_mode=False):
    # the report's left line, -(th.y - min.y), mirrored by flipping only the sign: th_y - c_y on both sides
    return 0.0 if p is None else _signed(p, box, (box.th_y_m - p[1]) * (0.5 if parking_mode else 1.0))


PROPORTIONAL_OFFSET = Exercise(
    "5.4",
    "the proportional offset",
    reference=_proportional_offset,
    cases=_offset_cases("halved"),
    arg_names=("point_R", "box", "parking_mode"),
    mistakes=[
        Mistake(
            "distance from the centre line",
            "the shift is how far the obstacle sits inside the box's side edge, th_y - |c_y|, not its distance |c_y| from the centre line.",
            _prop_distance_from_centre,
        ),
        Mistake(
            "right side th_y + |c_y|",
            "for an obstacle on the right (c_y < 0) the report's +(th.y + min.y) is th_y - |c_y|: the same size as on the left, not th_y + |c_y|.",
            _prop_right_side_sign,
        ),
        Mistake(
            "toward the obstacle",
            "shift away from the obstacle: on the left (c_y > 0) the offset is -(th_y - c_y), to the right.",
            lambda p, box, parking_mode=False: _proportional(p, box, parking_mode, toward=True),
        ),
        Mistake("not halved", "in parking mode the report halves the shift: (th_y - |c_y|) / 2.", lambda p, box, parking_mode=False: _proportional(p, box)),
        Mistake(
            "box not checked",
            "only an obstacle inside the search box shifts the path: outside it the offset is 0 (and th_y - |c_y| would turn negative beside the box).",
            lambda p, box, parking_mode=False: _proportional(p, box, parking_mode, check_box=False),
        ),
        Mistake(
            "the constant rule",
            "that is the constant rule of 5.3: here the shift grows as the obstacle moves in from the edge, th_y - |c_y|.",
            lambda p, box, parking_mode=False: _signed(p, box, 0.08 if parking_mode else 0.15),
        ),
    ],
    points=2,
)


EXERCISES = [CLOSEST_POINT, SEARCH_BOX, CONSTANT_OFFSET, PROPORTIONAL_OFFSET]
