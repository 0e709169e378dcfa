"""move_to: the report's P-controller, checked by hand-derived values and in closed loop."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from turtlelab import LAB_LIMITS, ConfigError, Gains, Limits, move_to, run, wheels_to_unicycle
from turtlelab.control import move_to_controller
from turtlelab.sim import SimRobot

# A pose facing +y: R_z(pi/2) maps a robot-frame point (x_R, y_R) to the world offset (-y_R, x_R).
POSE = (1.0, 2.0, math.pi / 2)
SMALL = Gains(k_x=0.1, k_theta=0.5)  # small enough that nothing below saturates


def world_point(x_R, y_R):
    return (POSE[0] - y_R, POSE[1] + x_R)


@pytest.mark.parametrize(
    "x_R, y_R",
    [(0.3, 0.2), (-0.3, 0.2), (-0.3, -0.2), (0.3, -0.2), (0.4, 0.0), (0.0, 0.4), (0.0, -0.4)],
    ids=["front-left", "behind-left", "behind-right", "front-right", "ahead", "left", "right"],
)
def test_every_quadrant_matches_the_report_equations(x_R, y_R):
    step = move_to(world_point(x_R, y_R), POSE, SMALL)
    theta_e = math.atan2(y_R, x_R)
    assert not step.arrived
    assert step.distance_m == pytest.approx(math.hypot(x_R, y_R))
    assert step.heading_error_rad == pytest.approx(theta_e)
    # v = K_x max(x_R, 0): a goal behind is turned to, never backed away from
    assert step.v_mps == pytest.approx(SMALL.k_x * max(x_R, 0.0), abs=1e-12)
    # w = K_theta theta_e, turning toward the goal's side
    assert step.w_radps == pytest.approx(SMALL.k_theta * theta_e)
    assert math.copysign(1.0, step.w_radps) == math.copysign(1.0, y_R) or y_R == 0.0


def test_goal_straight_behind_turns_in_place_at_full_rate():
    step = move_to(world_point(-1.0, 0.0), POSE)
    assert step.v_mps == 0.0
    assert abs(step.heading_error_rad) == pytest.approx(math.pi)
    assert abs(step.w_radps) == pytest.approx(LAB_LIMITS.max_angular_radps)


@pytest.mark.parametrize("offset_m", [0.0, 0.005, 0.0199])
def test_goal_at_the_current_position_has_arrived_with_a_zero_command(offset_m):
    step = move_to(world_point(0.0, offset_m), POSE)
    assert step.arrived
    assert (step.v_mps, step.w_radps) == (0.0, 0.0)
    assert step.distance_m == pytest.approx(offset_m)


def test_just_outside_the_tolerance_still_drives():
    step = move_to(world_point(0.0201, 0.0), POSE)
    assert not step.arrived and step.v_mps > 0.0


def test_saturation_ahead_and_to_the_side():
    far_ahead = move_to(world_point(5.0, 0.0), POSE)
    assert (far_ahead.v_mps, far_ahead.w_radps) == pytest.approx((LAB_LIMITS.max_linear_mps, 0.0))
    beside = move_to(world_point(0.0, 5.0), POSE)  # theta_e = pi/2, x_R = 0
    assert beside.v_mps == pytest.approx(0.0, abs=1e-12)
    assert beside.w_radps == pytest.approx(LAB_LIMITS.max_angular_radps)


def test_saturated_command_keeps_its_curvature_and_the_wheel_limit():
    gains = Gains(k_x=2.0, k_theta=6.0)
    x_R, y_R = 0.06, 0.05
    step = move_to(world_point(x_R, y_R), POSE, gains)
    v_raw, w_raw = gains.k_x * x_R, gains.k_theta * math.atan2(y_R, x_R)
    assert LAB_LIMITS.allows(step.v_mps, step.w_radps)
    left, right = step.wheels_mps
    assert max(abs(left), abs(right)) == pytest.approx(LAB_LIMITS.max_wheel_mps)
    # clamped by |w| <= 2.5 first, then both scaled to the wheel limit
    w_body = min(w_raw, LAB_LIMITS.max_angular_radps)
    assert step.w_radps / step.v_mps == pytest.approx(w_body / v_raw)


def test_custom_limits_are_respected():
    limits = Limits(max_linear_mps=0.05, max_angular_radps=0.5)
    step = move_to(world_point(1.0, 0.5), POSE, limits=limits)
    assert step.v_mps <= 0.05 + 1e-12 and abs(step.w_radps) <= 0.5 + 1e-12
    assert limits.allows(step.v_mps, step.w_radps)


def test_wheel_speeds_round_trip_and_angular_speeds():
    step = move_to(world_point(0.3, 0.2), POSE, SMALL)
    left, right = step.wheels_mps
    # r phi_r = v + L w, r phi_l = v - L w with L = 0.080 m
    assert right - left == pytest.approx(2 * 0.080 * step.w_radps)
    assert wheels_to_unicycle(left, right, 0.080) == pytest.approx((step.v_mps, step.w_radps))
    assert step.wheels_radps == pytest.approx((left / 0.033, right / 0.033))


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"k_x": -0.1}, "k_x"),
        ({"k_theta": -1.0}, "k_theta"),
        ({"k_x": math.nan}, "k_x"),
        ({"k_theta": math.inf}, "k_theta"),
        ({"k_x": "fast"}, "k_x"),
        ({"tolerance_m": 0.0}, "tolerance_m"),
        ({"tolerance_m": -0.02}, "tolerance_m"),
    ],
)
def test_invalid_gains_are_config_errors_naming_the_gain(kwargs, name):
    with pytest.raises(ConfigError, match=name):
        Gains(**kwargs)


def test_gains_are_stored_as_floats_and_zero_is_allowed():
    gains = Gains(np.float32(1.5), 0)
    assert gains.k_x == 1.5 and isinstance(gains.k_x, float)
    step = move_to(world_point(0.3, 0.2), POSE, gains)
    assert step.w_radps == 0.0  # K_theta = 0: no turn at all
    assert step.v_mps == pytest.approx(LAB_LIMITS.max_linear_mps)  # 1.5 * 0.3 m = 0.45 m/s, clamped


@pytest.mark.parametrize(
    "args, match",
    [
        (((1.0,), POSE), "goal_W"),
        (((1.0, math.nan), POSE), "goal_W"),
        (((1.0, 1.0), (0.0, 0.0)), "pose_WR"),
        (((1.0, 1.0), POSE, {"k_x": 1}), "gains"),
        (((1.0, 1.0), POSE, Gains(), (0.16, 2.5)), "limits"),
    ],
)
def test_bad_arguments_are_config_errors(args, match):
    with pytest.raises(ConfigError, match=match):
        move_to(*args)


# ----- closed loop in the noiseless simulator -------------------------------------------------
def closed_loop(goal_offset_R, heading=0.0, gains=Gains()):
    robot = SimRobot("empty", start=(2.0, 2.0, heading), noise=False)
    x_R, y_R = goal_offset_R
    c, s = math.cos(heading), math.sin(heading)
    goal = (2.0 + c * x_R - s * y_R, 2.0 + s * x_R + c * y_R)
    trace = run(robot, move_to_controller(goal, gains), dt_s=0.1, max_time_s=40.0)
    return robot, goal, trace


def path_length_m(trace):
    return float(np.sum(np.hypot(*np.diff(trace.truth[:, :2], axis=0).T)))


def test_closed_loop_straight_behind_turns_once_then_drives_straight():
    robot, goal, trace = closed_loop((-1.0, 0.0))
    assert trace.events_of("arrived") and not trace.collided
    assert np.hypot(*(robot.true_pose()[:2] - goal)) < 0.02
    v, w = trace.sent.T
    assert np.all(v >= 0.0)  # never backs up
    turning = w[np.abs(w) > 1e-9]
    assert np.all(np.sign(turning) == np.sign(turning[0]))  # one turn direction: no oscillation
    assert path_length_m(trace) < 1.0 + 0.03  # no detour: the turn ends in an arc of a few cm
    assert abs(abs(robot.true_pose()[2]) - math.pi) < 0.15  # about face, give or take the arc


@pytest.mark.parametrize("goal_R", [(1.0, 0.6), (-0.8, 0.7), (-0.9, -0.5), (0.7, -1.0), (0.0, 1.0)])
def test_closed_loop_reaches_goals_in_every_quadrant(goal_R):
    robot, goal, trace = closed_loop(goal_R, heading=0.7)
    distance = math.hypot(*goal_R)
    assert trace.events_of("arrived") and not trace.collided
    assert np.hypot(*(robot.true_pose()[:2] - goal)) < 0.02
    assert np.all(trace.sent[:, 0] >= 0.0)
    assert path_length_m(trace) < 1.15 * distance


def test_closed_loop_goal_at_the_start_does_not_move():
    robot, goal, trace = closed_loop((0.01, 0.0))
    assert len(trace) == 1  # only the final row: the controller was done at once
    assert np.allclose(robot.true_pose(), (2.0, 2.0, 0.0))


@settings(max_examples=15, deadline=None)
@given(
    angle=st.floats(-math.pi, math.pi),
    distance=st.floats(0.05, 1.5),
    k_x=st.floats(0.3, 1.5),
    ratio=st.floats(1.2, 5.0),
)
def test_closed_loop_converges_for_k_theta_above_k_x(angle, distance, k_x, ratio):
    gains = Gains(k_x=k_x, k_theta=ratio * k_x)
    robot, goal, trace = closed_loop((distance * math.cos(angle), distance * math.sin(angle)), gains=gains)
    assert trace.events_of("arrived"), trace.events
    assert np.hypot(*(robot.true_pose()[:2] - goal)) < 0.02
    assert np.all(trace.sent[:, 0] >= 0.0)
