import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from turtlelab.frames import compose, inverse, relative_pose, robot_to_world, rotation, world_to_robot, wrap_angle

finite = st.floats(-50, 50, allow_nan=False)
angles = st.floats(-20, 20, allow_nan=False)


@pytest.mark.parametrize(
    "angle, wrapped",
    [(0.0, 0.0), (math.pi, math.pi), (-math.pi, math.pi), (3 * math.pi, math.pi), (2 * math.pi, 0.0), (-0.5, -0.5), (7.0, 7.0 - 2 * math.pi)],
)
def test_wrap_angle_lands_in_half_open_interval(angle, wrapped):
    assert wrap_angle(angle) == pytest.approx(wrapped, abs=1e-12)


@given(angles)
def test_wrap_angle_keeps_direction(angle):
    w = wrap_angle(angle)
    assert -math.pi < w <= math.pi
    assert math.cos(w) == pytest.approx(math.cos(angle), abs=1e-9)
    assert math.sin(w) == pytest.approx(math.sin(angle), abs=1e-9)


def test_wrap_angle_vectorised():
    out = wrap_angle(np.array([0.0, 4.0, -4.0]))
    assert out.shape == (3,)
    np.testing.assert_allclose(out, [0.0, 4.0 - 2 * math.pi, -4.0 + 2 * math.pi])


def test_wrap_angle_of_one_float_is_the_arrays_bit_for_bit():
    angles = np.random.default_rng(0).uniform(-50.0, 50.0, 5000)
    angles[:5] = [math.pi, -math.pi, 0.0, 3 * math.pi, -3 * math.pi]
    np.testing.assert_array_equal([wrap_angle(float(a)) for a in angles], wrap_angle(angles))


def test_world_to_robot_is_the_reports_rotation():
    # the report's MATLAB: rP = [cos q3, sin q3; -sin q3, cos q3] * (iP - iQ)
    pose = np.array([0.4, -0.2, 0.7])
    goal = np.array([1.3, 0.9])
    c, s = math.cos(pose[2]), math.sin(pose[2])
    report = np.array([[c, s], [-s, c]]) @ (goal - pose[:2])
    np.testing.assert_allclose(world_to_robot(goal, pose), report, atol=1e-15)
    np.testing.assert_allclose(rotation(pose[2]).T, [[c, s], [-s, c]])


def test_point_ahead_and_left():
    pose = (1.0, 1.0, math.pi / 2)  # facing +y
    np.testing.assert_allclose(world_to_robot((1.0, 2.0), pose), (1.0, 0.0), atol=1e-12)  # ahead
    np.testing.assert_allclose(world_to_robot((0.0, 1.0), pose), (0.0, 1.0), atol=1e-12)  # left


@given(finite, finite, angles, finite, finite)
def test_round_trip(x, y, theta, px, py):
    pose = (x, y, theta)
    back = robot_to_world(world_to_robot((px, py), pose), pose)
    np.testing.assert_allclose(back, (px, py), atol=1e-9)


def test_many_points_keep_shape():
    points = np.random.default_rng(0).normal(size=(7, 2))
    assert world_to_robot(points, (0.1, 0.2, 0.3)).shape == (7, 2)


@given(finite, finite, angles, finite, finite, angles)
def test_compose_inverse(x, y, t, x2, y2, t2):
    a, b = np.array([x, y, t]), np.array([x2, y2, t2])
    identity = compose(a, inverse(a))
    np.testing.assert_allclose(identity, 0.0, atol=1e-8)
    ab = compose(a, b)
    np.testing.assert_allclose(relative_pose(a, ab)[:2], b[:2], atol=1e-7)
    assert wrap_angle(relative_pose(a, ab)[2] - b[2]) == pytest.approx(0.0, abs=1e-9)
