"""Lab 06's exercises in detail: 6.1 against the package's own offset, 6.2's words for a failing docking step."""

import math

import numpy as np
import pytest

from turtlelab import LDS01, BURGER, Scan, SearchBox
from turtlelab.docking import Docker, dock_step
from turtlelab.frames import robot_to_world, world_to_robot
from turtlelab.exercises import ExerciseFailed, exercise
from turtlelab.exercises.lab06 import DOCKING_REQUIRED, DOCKING_RUNS, shifted_target
from turtlelab.offsets import scan_offset
from turtlelab.sim.docking import docking_scenario, run_docking


def _scan_with_one_return(point_R):
    """A scan whose only valid return is at ``point_R`` in the robot frame (the rest 0.0, invalid)."""
    sensor = np.asarray(point_R, dtype=float) - np.asarray(BURGER.lidar_offset_R)
    n = 3600  # 0.1 degree beams, so the return lands within 0.3 mm of the point
    angles = -math.pi + 2 * math.pi * np.arange(n) / n
    ranges = np.zeros(n)
    k = int(np.argmin(np.abs(np.angle(np.exp(1j * (angles - math.atan2(sensor[1], sensor[0])))))))
    ranges[k] = float(np.hypot(*sensor))
    return Scan(ranges, -math.pi, 2 * math.pi / n, LDS01.range_min_m, LDS01.range_max_m, 0.0, BURGER.lidar_offset_R)


@pytest.mark.parametrize("parking_mode", [False, True])
@pytest.mark.parametrize("point_R", [(0.2, -0.05), (0.15, 0.12), (0.05, 0.19), (0.35, 0.0), (0.2, 0.3), (-0.1, 0.05)])
def test_6_1_agrees_with_the_packages_proportional_offset(point_R, parking_mode):
    """The oracle: the package's scan_offset (rule "proportional") on a scan, applied as ReportParker applies it."""
    scan = _scan_with_one_return(point_R)
    pose_WR = np.array([0.7, 0.4, 0.6])
    target_W = np.array([1.0, 0.6])
    offset = scan_offset(scan, SearchBox(), parking_mode=parking_mode, rule="proportional")
    expected = target_W + offset.offset_m * np.array([-math.sin(pose_WR[2]), math.cos(pose_WR[2])])
    closest = offset.closest.point if offset.closest is not None else None
    assert np.allclose(shifted_target(target_W, pose_WR, closest, parking_mode), expected, atol=1e-9)


def test_6_2_counts_the_runs_and_tells_each_failure_in_words():
    def axle_in_bay(pose_BR):
        return None if pose_BR[0] > -0.15 else dock_step(pose_BR)

    with pytest.raises(ExerciseFailed) as raised:
        exercise("6.2").check(axle_in_bay)
    text = str(raised.value)
    assert f"succeeded in 0 of {DOCKING_RUNS} runs ({DOCKING_REQUIRED} needed for the points): not right yet." in text
    assert "run 1: stopped with the footprint outside the bay by " in text and "cm (short of the entrance)" in text
    assert f"and {DOCKING_RUNS - 5} more runs: {DOCKING_RUNS - 5} × outside-entrance" in text
    assert "whole footprint must be in" in text and raised.value.report.mistake == "axle-in-bay"


def test_6_2_a_step_that_keeps_the_heading_but_not_the_centre_line_fails_on_the_side_walls():
    def heading_only(pose_BR):
        remaining = -pose_BR[0]
        return None if remaining < 0.005 else (min(max(1.5 * remaining, 0.04), 0.15), -3.0 * pose_BR[2])

    report = exercise("6.2").evaluate(heading_only)
    assert not report.passed and report.mistake == "straight-in", report.text
    assert "collision with the bay's" in report.text and "come back to the bay's centre line" in report.text


def test_6_2_a_step_that_raises_or_answers_nonsense_is_told_so():
    report = exercise("6.2").evaluate(lambda pose_BR: pose_BR[3])
    assert not report.passed and report.done
    assert "raised an error in run 1" in report.text and "input:    pose_BR=[" in report.text and "IndexError" in report.text
    report = exercise("6.2").evaluate(lambda pose_BR: 0.1)
    assert "a step returns (v_mps, w_radps) or None" in report.text


def test_6_2_outside_by_is_measured_on_the_footprint():
    """A step that stops at once leaves the robot where it started: its front 0.25 m (+-3 cm) short of the entrance."""
    result = run_docking(lambda pose_BR: None, 0)
    scenario = docking_scenario(0)
    bay = scenario.world.bays["P"]
    # the footprint's rearmost corner, in the bay frame, lies behind the entrance by the amount told
    corners_B = world_to_robot(robot_to_world(BURGER.footprint, scenario.start_W), bay.pose)
    out_cm = 100 * (-corners_B[:, 0].min() - 0.5 * bay.size_m[0])
    assert result.kind == "outside-entrance" and f"outside the bay by {out_cm:.1f} cm" in result.words


def test_docker_steers_on_the_bay_the_scan_sees():
    """The bay moved in the scenario: the docker's estimate follows the truth, not the map."""
    result = run_docking(dock_step, 3)
    true_bay = result.scenario.world.bays["P"].pose
    nominal = result.scenario.nominal.bays["P"].pose
    assert result.docker.fixes > 3 and result.success
    assert np.hypot(*(result.docker.bay_W[:2] - true_bay[:2])) < 0.01 < np.hypot(*(nominal[:2] - true_bay[:2]))


def test_docker_rejects_a_step_that_is_no_function():
    with pytest.raises(TypeError, match="step must be a function"):
        Docker(0.5, (0, 0, 0), (0.3, 0.3))
