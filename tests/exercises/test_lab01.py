"""Lab 01's exercises, on answers a student would write by hand: what the check says to each."""

import math

import numpy as np
import pytest

from turtlelab.exercises import ExerciseFailed, check, exercise
from turtlelab.exercises.lab01 import beam_to_world_reference
from turtlelab.readings import Scan
from turtlelab.spec import BURGER, LDS01


def test_a_transposed_rotation_is_told_which_way_the_columns_go():
    def rot_z(theta_rad):
        c, s = math.cos(theta_rad), math.sin(theta_rad)
        return np.array([[c, s], [-s, c]])  # the rows are the axes: the transpose

    with pytest.raises(ExerciseFailed) as failed:
        check("1.1", rot_z)
    lines = str(failed.value).splitlines()
    assert lines[0] == "✘ Exercise 1.1 (the rotation matrix R_z(θ)): not right yet."
    assert lines[1] == "  input:    theta_rad=0.5236   (30° to the left)"  # the first case it gets wrong; 0 is right
    assert lines[-1] == (
        "  hint:     your matrix is the transpose of R_z(θ): the robot's x axis (cos θ, sin θ) is the FIRST COLUMN, so the top row is [cos θ, -sin θ]."
    )


def test_a_rotation_in_degrees_gets_the_degrees_hint():
    report = exercise("1.1").evaluate(lambda t: np.array([[math.cos(math.radians(t)), -math.sin(math.radians(t))], [math.sin(math.radians(t)), math.cos(math.radians(t))]]))
    assert report.mistake == "degrees" and "already in radians" in report.text


def test_a_beam_without_the_mount_offset_is_told_it_sits_32_mm_behind():
    def beam_to_world(range_m, angle_rad, pose_WR):
        if not (math.isfinite(range_m) and 0.12 <= range_m <= 3.5):
            return np.full(2, np.nan)
        x, y, theta = pose_WR
        return np.array([x + range_m * math.cos(theta + angle_rad), y + range_m * math.sin(theta + angle_rad)])

    report = exercise("1.4").evaluate(beam_to_world)
    assert report.mistake == "no-offset"
    assert "expected: [0.968, 0]" in report.text and "got:      [1, 0]" in report.text
    assert "32 mm BEHIND" in report.text


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # as in Jupyter: inf - inf warns there, it does not raise
def test_a_beam_that_keeps_the_lds01_zero_is_told_to_return_nan():
    def beam_to_world(range_m, angle_rad, pose_WR):  # right, except that it never checks the range
        x, y, theta = pose_WR
        p_R = range_m * np.array([math.cos(angle_rad), math.sin(angle_rad)]) + (-0.032, 0.0)
        c, s = math.cos(theta), math.sin(theta)
        return np.array([c * p_R[0] - s * p_R[1] + x, s * p_R[0] + c * p_R[1] + y])

    report = exercise("1.4").evaluate(beam_to_world)
    assert report.mistake == "invalid-kept"
    assert "range_m=0" in report.text and "the LDS-01 reports 0.0" in report.text and "np.full(2, np.nan)" in report.text


def test_the_beam_reference_is_the_scans_own_geometry():
    # one beam by the reference equals that beam of a whole scan turned into the world by Scan
    rng = np.random.default_rng(0)
    ranges = rng.uniform(0.0, 4.0, LDS01.n_beams)
    scan = Scan(ranges, LDS01.angle_min_rad, LDS01.angle_increment_rad, LDS01.range_min_m, LDS01.range_max_m, 0.0, BURGER.lidar_offset_R)
    pose = (0.7, -0.2, 2.2)
    one_by_one = np.array([beam_to_world_reference(r, a, pose) for r, a in zip(scan.ranges_m, scan.angles_rad)])
    assert np.array_equal(np.isnan(one_by_one[:, 0]), ~scan.valid)
    assert np.allclose(one_by_one[scan.valid], scan.points_world(pose))
