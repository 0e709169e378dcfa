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

    text = exercise("3.3").evaluate(pose_drift).text
    assert "expected: [[0, -0.08319]]" in text and "got:      [[0, 6.2]]" in text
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


def _to_lines(points, corners, closed=True):
    """Distance to each edge's infinite line (no clamping), over the edges of the square."""
    a = np.asarray(corners, dtype=float)
    b = np.roll(a, -1, axis=0) if closed else a[1:]
    a = a if closed else a[:-1]
    out = []
    for p in np.asarray(points, dtype=float):
        d = [abs((b_i - a_i)[0] * (p - a_i)[1] - (b_i - a_i)[1] * (p - a_i)[0]) / np.hypot(*(b_i - a_i)) for a_i, b_i in zip(a, b)]
        out.append(min(d))
    return np.array(out)


def test_distances_to_infinite_lines_are_told_that_an_edge_ends_at_its_corners():
    report = exercise("3.2").evaluate(_to_lines)
    assert report.mistake == "infinite-lines"
    assert "(outside, beyond the corners: the nearest point is a corner)" in report.text and "clip(" in report.text


def test_a_square_left_open_is_told_about_the_edge_back_to_the_first_corner():
    def distance_to_square(points, corners):
        p = np.asarray(points, dtype=float)[:, None, :]
        a, b = np.asarray(corners[:-1], dtype=float), np.asarray(corners[1:], dtype=float)
        f = np.clip(np.sum((p - a) * (b - a), axis=-1) / np.sum((b - a) ** 2, axis=-1), 0, 1)
        return np.linalg.norm(p - (a + f[..., None] * (b - a)), axis=-1).min(axis=1)

    report = exercise("3.2").evaluate(distance_to_square)
    assert report.mistake == "not-closed" and "the edge from the last corner (the start) back to the first" in report.text
