"""Lab 02's exercises: the words for hand-written wrong answers, and the student's P-law in the loop."""

import math

import numpy as np
import pytest

from turtlelab.control import Gains, move_to_controller, p_law_controller
from turtlelab.errors import ConfigError
from turtlelab.exercises import exercise
from turtlelab.exercises.lab02 import p_control_reference
from turtlelab.run import run
from turtlelab.scenarios import MOVE_TO, simulate_move_to
from turtlelab.sim import SimRobot


def _report_p_law(goal_W, pose_WR, k_x, k_theta, v_max_mps, w_max_radps):
    """The report's own law: v = K_x x_R (backs up for a goal behind), both clamped."""
    x, y, theta = pose_WR
    dx, dy = goal_W[0] - x, goal_W[1] - y
    x_R, y_R = math.cos(theta) * dx + math.sin(theta) * dy, -math.sin(theta) * dx + math.cos(theta) * dy
    if math.hypot(x_R, y_R) < 0.02:
        return 0.0, 0.0
    v, w = k_x * x_R, k_theta * math.atan2(y_R, x_R)
    return min(max(v, -v_max_mps), v_max_mps), min(max(w, -w_max_radps), w_max_radps)


def test_clamping_v_but_not_w_is_told_to_clamp_w():
    def p_control(goal_W, pose_WR, k_x, k_theta, v_max_mps, w_max_radps):
        v, w = _report_p_law(goal_W, pose_WR, k_x, k_theta, v_max_mps, 1e9)
        return max(v, 0.0), w

    text = exercise("2.1").evaluate(p_control).text
    assert "(close, far to the left: w saturates, v does not)" in text
    assert "expected: (0.04, 2.5)" in text and "got:      (0.04, 3.315)" in text
    assert "clamp ω too, not only v" in text


def test_the_reports_law_backs_up_and_is_told_so():
    report = exercise("2.1").evaluate(_report_p_law)
    assert report.mistake == "backs-up" and "behind" in report.text and "max(x_R, 0)" in report.text


def test_swapped_wheels_are_told_which_wheel_runs_faster_on_a_left_turn():
    report = exercise("2.2").evaluate(lambda v, w: ((v + 0.08 * w) / 0.033, (v - 0.08 * w) / 0.033))
    assert report.mistake == "left-right-swapped" and "the RIGHT wheel runs faster" in report.text


def test_clipping_each_wheel_is_told_it_changes_the_arc():
    def limit_wheels(v, w, max_wheel):
        left, right = np.clip([v - 0.08 * w, v + 0.08 * w], -max_wheel, max_wheel)
        return (left + right) / 2, (right - left) / 0.16

    report = exercise("2.3").evaluate(limit_wheels)
    assert report.mistake == "clipped-each-wheel" and "SAME factor" in report.text


@pytest.mark.parametrize(("k_x", "k_theta", "seed"), [(0.8, 2.5, 0), (3.0, 0.3, 1), (0.2, 2.5, 2)])
def test_a_right_p_law_drives_the_loop_exactly_as_move_to_does(k_x, k_theta, seed):
    # the robot's drive adds the wheel limit, so the body-clamped law gives move_to's run bit for bit
    ours = simulate_move_to(k_x, k_theta, seed=seed)
    theirs = simulate_move_to(k_x, k_theta, seed=seed, p_law=p_control_reference)
    assert theirs.truth.shape == ours.truth.shape and np.allclose(theirs.truth, ours.truth, atol=1e-12)
    assert [e.kind for e in theirs.events] == [e.kind for e in ours.events]


def test_p_law_controller_ends_on_arrival_like_move_to_controller():
    robot = SimRobot(MOVE_TO.world, start=MOVE_TO.start, seed=3)
    trace = run(robot, p_law_controller(p_control_reference, MOVE_TO.goal_W, Gains()), max_time_s=40.0)
    (arrived,) = trace.events_of("arrived")
    assert arrived.detail["distance_m"] < Gains().tolerance_m and trace.events[-1].kind == "done"
    robot.reset()
    reference = run(robot, move_to_controller(MOVE_TO.goal_W, Gains()), max_time_s=40.0)
    assert len(reference) == len(trace)


def test_p_law_controller_rejects_what_is_not_a_law():
    with pytest.raises(ConfigError, match=r"p_law must be a function \(goal_W, pose_WR, k_x, k_theta, v_max_mps, w_max_radps\) -> \(v, w\), got 0.5"):
        p_law_controller(0.5, (1.0, 0.0))
    control = p_law_controller(lambda *args: (math.nan, 0.0), (1.0, 0.0))
    robot = SimRobot("empty", seed=0)
    with pytest.raises(ConfigError, match="v from p_law must be a finite number, got nan"):
        run(robot, control, max_time_s=1.0)
