"""Lab 03's exercises: the words for hand-written wrong answers, and the drift reference on a real run."""

import math

import numpy as np

from turtlelab.exercises import exercise
from turtlelab.exercises.lab03 import pose_drift_reference
from turtlelab.scenarios import simulate_square


def _square(side_m, start_pose_WR, turn, sign_left=1.0):
    sign = sign_left if turn == "left" else -sign_left
    corners = np.array([[side_m, 0.0], [side_m, sign * side_m], [0.0, sign * side_m], [0.0, 0.0]])
    c, s = math.cos(start_pose_WR[2]), math.sin(start_pose_WR[2])
    return corners @ np.array([[c, -s], [s, c]]).T + np.asarray(start_pose_WR[:2])


def test_a_square_the_wrong_way_round_is_told_which_side_left_is():
    report = exercise("3.1").evaluate(lambda s, p, t: _square(s, p, t, sign_left=-1.0))
    assert report.mistake == "wrong-direction"
    assert "turn='left'" in report.text and "counter-clockwise" in report.text and "(s, +s)" in report.text


def test_corners_left_in_the_start_frame_are_told_to_go_into_the_world():
    report = exercise("3.1").evaluate(lambda s, p, t: _square(s, (0.0, 0.0, 0.0), t))
    assert report.mistake == "robot-frame" and "R_z(θ₀) p_R + t₀" in report.text


def test_an_unwrapped_heading_drift_is_told_to_wrap():
    def pose_drift(odometry, truth):
        d = np.asarray(odometry) - np.asarray(truth)
        return np.column_stack([np.hypot(d[:, 0], d[:, 1]), d[:, 2]])

    text = exercise("3.2").evaluate(pose_drift).text
    assert "expected: [[ 0.     -0.0832]]" in text and "got:      [[0.  6.2]]" in text
    assert "3.1 and -3.1 rad are only 0.083 rad apart" in text


def test_the_drift_reference_is_the_traces_drift_on_a_run():
    trace, _ = simulate_square(seed=4)
    drift = pose_drift_reference(trace.odometry, trace.truth)
    assert drift.shape == (len(trace), 2)
    assert np.allclose(drift[:, 0], trace.drift_m())
    heading = drift[:, 1]
    assert np.all((heading > -math.pi) & (heading <= math.pi))
    assert np.allclose(np.cos(heading), np.cos(trace.odometry[:, 2] - trace.truth[:, 2]))
    assert np.allclose(np.sin(heading), np.sin(trace.odometry[:, 2] - trace.truth[:, 2]))
