import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from turtlelab.kinematics import (
    integrate_pose,
    integrate_poses,
    motion_jacobian_control,
    motion_jacobian_state,
    unicycle_to_wheels,
    wheel_speeds_to_angular,
    wheel_speeds_to_linear,
    wheels_to_unicycle,
)
from turtlelab.localisation import numerical_jacobian
from turtlelab.spec import BURGER

speeds = st.floats(-0.3, 0.3, allow_nan=False)
rates = st.floats(-3.0, 3.0, allow_nan=False)


def test_reports_wheel_equations():
    # r phi_r = v + L w ; r phi_l = v - L w, with the Burger's L = 0.080 m
    v_left, v_right = unicycle_to_wheels(0.1, 1.0)
    assert (v_left, v_right) == pytest.approx((0.1 - 0.08, 0.1 + 0.08))
    phi_l, phi_r = wheel_speeds_to_angular(v_left, v_right)
    assert phi_r == pytest.approx((0.1 + 0.08) / 0.033)
    assert wheel_speeds_to_linear(phi_l, phi_r) == pytest.approx((v_left, v_right))


@given(speeds, rates)
def test_wheels_round_trip(v, w):
    assert wheels_to_unicycle(*unicycle_to_wheels(v, w)) == pytest.approx((v, w), abs=1e-12)


def test_straight_line():
    np.testing.assert_allclose(integrate_pose((0, 0, 0), 0.1, 0.0, 1.0), (0.1, 0.0, 0.0), atol=1e-15)


def test_quarter_circle_is_exact():
    # radius R = v / w = 0.5 m; a quarter turn from the origin facing +x ends at (R, R) facing +y
    w = 0.2
    end = integrate_pose((0.0, 0.0, 0.0), 0.1, w, (math.pi / 2) / w)
    np.testing.assert_allclose(end, (0.5, 0.5, math.pi / 2), atol=1e-12)


def test_full_turn_in_place_returns():
    end = integrate_pose((1.0, 2.0, 0.3), 0.0, 2.0, math.pi)  # 2 pi radians
    np.testing.assert_allclose(end, (1.0, 2.0, 0.3), atol=1e-12)


def test_arc_matches_many_small_euler_steps():
    # the exact arc is the limit of Euler integration with vanishing steps
    pose, v, w, duration, n = np.array([0.2, -0.1, 1.0]), 0.15, 0.8, 2.0, 100_000
    dt = duration / n
    headings = pose[2] + w * dt * np.arange(n)
    euler = pose[:2] + v * dt * np.array([np.cos(headings).sum(), np.sin(headings).sum()])
    exact = integrate_pose(pose, v, w, duration)
    np.testing.assert_allclose(exact[:2], euler, atol=1e-5)
    assert exact[2] == pytest.approx(pose[2] + w * duration)


@given(speeds, rates, st.floats(0.001, 0.5))
def test_integrate_poses_equals_repeated_arcs(v, w, dt):
    pose = np.array([0.3, 0.4, 2.9])
    distances = np.array([v * dt, 0.5 * v * dt, -v * dt])
    turns = np.array([w * dt, -w * dt, 0.3 * w * dt])
    batch = integrate_poses(pose, distances, turns)
    p = pose
    for k, (d, dth) in enumerate(zip(distances, turns)):
        p = integrate_pose(p, d / dt, dth / dt, dt)
        np.testing.assert_allclose(batch[k], p, atol=1e-12)


@pytest.mark.parametrize("v, w", [(0.1, 0.0), (0.15, 1.2), (-0.1, -2.0), (0.0, 1.0), (0.2, 1e-8)])
@pytest.mark.parametrize("theta", [0.0, 1.0, -2.5, math.pi])
def test_jacobians_match_numerical_differentiation(v, w, theta):
    pose, dt = np.array([0.5, -0.3, theta]), 0.1
    F = motion_jacobian_state(pose, v, w, dt)
    V = motion_jacobian_control(pose, v, w, dt)
    F_num = numerical_jacobian(lambda x: integrate_pose(x, v, w, dt), pose, angle_rows=(2,))
    V_num = numerical_jacobian(lambda u: integrate_pose(pose, u[0], u[1], dt), [v, w], angle_rows=(2,))
    np.testing.assert_allclose(F, F_num, atol=1e-7)
    np.testing.assert_allclose(V, V_num, atol=1e-7)


def test_burger_numbers():
    assert BURGER.wheel_radius_m == 0.033
    assert 2 * BURGER.half_track_m == pytest.approx(0.160)
    assert BURGER.lidar_offset_R == (-0.032, 0.0)


def test_one_arc_is_the_vectorised_arcs_bit_for_bit():
    # a filter step takes the scalar path of the arc terms; the simulator's arrays the vectorised one
    from turtlelab.kinematics import _arc_terms

    rng = np.random.default_rng(1)
    thetas, dthetas = rng.uniform(-4.0, 4.0, 2000), rng.uniform(-0.5, 0.5, 2000)
    dthetas[:10], dthetas[10:20] = 0.0, 1e-12
    a, b = _arc_terms(thetas, dthetas)
    one_by_one = np.array([_arc_terms(float(t), float(d)) for t, d in zip(thetas, dthetas)])
    np.testing.assert_array_equal(one_by_one, np.column_stack([a, b]))
