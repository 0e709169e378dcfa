"""Lab 05's exercises: the hand-written scans show what their labels say, and a student's typical wrong answer reads well."""

import math

import numpy as np
import pytest

from turtlelab import SearchBox, scan_offset
from turtlelab.exercises import ExerciseFailed, check, exercise
from turtlelab.offsets import ClosestPoint, OFFSET_RULES, closest_point, offset_for


def _case(exercise_id, label_start):
    return next(case for case in exercise(exercise_id).cases if case.label.startswith(label_start))


def test_the_scans_show_what_their_labels_say():
    behind = _case("5.1", "the nearest return is behind").args[0]
    assert closest_point(behind, (-math.pi, math.pi)).beam in range(178, 183) and closest_point(behind).beam in range(28, 33)
    beside = _case("5.1", "a post beside the axle").args[0]
    assert closest_point(beside).beam == 80 and closest_point(beside, frame="sensor").beam == 84
    backwards = _case("5.1", "720 beams from -pi").args[0]
    assert math.degrees(backwards.angles_rad[closest_point(backwards).beam]) == pytest.approx(30.0)
    for label in ("nothing valid ahead", "every beam invalid"):
        assert closest_point(_case("5.1", label).args[0]) is None


def _closest_report_literally(scan):
    # the report's loop, word for word: beams with angles in (-pi, 0), ranges ~= 0, points moved to the axle
    best = None
    for i, (r, a) in enumerate(zip(scan.ranges_m, scan.angles_rad)):
        a = math.atan2(math.sin(a), math.cos(a))
        if -math.pi < a < 0 and r != 0 and scan.range_min_m <= r <= scan.range_max_m:
            point = np.array([r * math.cos(a), r * math.sin(a)]) + scan.lidar_offset_R
            distance = math.hypot(*point)
            if best is None or distance < best.distance_m:
                best = ClosestPoint(distance, point, math.atan2(point[1], point[0]), i)
    return best


def test_the_reports_window_taken_literally_is_told_it_looks_to_the_right():
    with pytest.raises(ExerciseFailed) as failed:
        check("5.1", _closest_report_literally)
    text = str(failed.value)
    assert "(a post ahead on the left (beams 15-20 at 0.30 m))" in text
    assert text.splitlines()[-1] == (
        "  hint:     the report's `Angles > -pi && < 0` keeps the robot's right half in REP 103 (its frame put the view there); "
        "the view ahead is -pi/2 < bearing < pi/2."
    )


def test_a_plain_tuple_is_as_good_as_a_closest_point():
    def as_tuple(scan):
        found = closest_point(scan)
        return None if found is None else (found.distance_m, found.point, found.bearing_rad, found.beam)

    assert exercise("5.1").evaluate(as_tuple).passed


def test_the_report_sign_mistake_on_the_right_gets_its_hint():
    def report_lines_mixed_up(point_R, box, parking_mode=False):  # -(th.y - min.y) on the left, +(th.y - min.y) on the right
        if point_R is None or not box.contains(point_R) or point_R[1] == 0:
            return 0.0
        d = (box.th_y_m - point_R[1]) * (0.5 if parking_mode else 1.0)
        return -d if point_R[1] > 0 else +d

    report = exercise("5.4").evaluate(report_lines_mixed_up)
    assert report.mistake == "right side th_y + |c_y|" and "(an obstacle ahead on the right)" in report.text


@pytest.mark.parametrize("rule", OFFSET_RULES)
@pytest.mark.parametrize("parking_mode", [False, True])
def test_scan_offset_is_offset_for_of_the_closest_point(rule, parking_mode):
    for case in exercise("5.1").cases:
        scan = case.args[0]
        box = SearchBox(2.5, 1.0)  # a box large enough to hold the scans' posts
        via_scan = scan_offset(scan, box, rule=rule, parking_mode=parking_mode)
        via_point = offset_for(closest_point(scan), box, rule=rule, parking_mode=parking_mode)
        assert (via_scan.offset_m, via_scan.in_box, via_scan.side) == (via_point.offset_m, via_point.in_box, via_point.side), case.label
