"""Lab 04's exercises: the cases say what their labels say, and a student's typical wrong answer reads well."""

import numpy as np
import pytest

from turtlelab.exercises import ExerciseFailed, check, exercise
from turtlelab.frames import wrap_angle
from turtlelab.localisation import landmark_jacobian, landmark_measurement, motion_model, numerical_jacobian


@pytest.mark.parametrize("case", exercise("4.1").cases, ids=lambda case: case.label)
def test_the_reference_F_is_the_numerical_jacobian_of_the_arc(case):
    pose, d, dtheta = case.args
    F_num = numerical_jacobian(lambda x: motion_model(x, d, dtheta), pose, angle_rows=(2,))
    np.testing.assert_allclose(exercise("4.1").reference(*case.args), F_num, atol=1e-7)


@pytest.mark.parametrize("case", exercise("4.2").cases, ids=lambda case: case.label)
def test_the_reference_H_is_the_numerical_jacobian_of_h(case):
    pose, post, offset = case.args
    _, H = exercise("4.2").reference(*case.args)
    np.testing.assert_allclose(H, numerical_jacobian(lambda x: landmark_measurement(x, post, offset), pose, angle_rows=(1,)), atol=1e-6)


def test_the_wrap_cases_do_cross_pi():
    labels = {case.label: case for case in exercise("4.3").cases}
    x, P, z, post, R = labels["a post behind: z and h(x) on either side of +-pi"].args
    h = landmark_measurement(x, post, (-0.032, 0.0))
    assert abs(z[1] - h[1]) > np.pi and abs(wrap_angle(z[1] - h[1])) < 0.1  # unwrapped it looks like a turn of 2 pi
    case = labels["the update turns theta across +pi"]
    x_new, _ = exercise("4.3").reference(*case.args)
    assert case.args[0][2] > 3.1 and x_new[2] < -3.1


def _update_forgetting_the_wrap(x, P, z, post_W, R, lidar_offset_R=(-0.032, 0.0)):
    # a student's own update: every step right but the bearing of the innovation
    H = landmark_jacobian(x, post_W, lidar_offset_R)
    y = z - landmark_measurement(x, post_W, lidar_offset_R)
    K = P @ H.T @ np.linalg.inv(H @ P @ H.T + R)
    x_new = x + K @ y
    x_new[2] = wrap_angle(x_new[2])
    return x_new, (np.eye(3) - K @ H) @ P


def test_an_unwrapped_innovation_is_shown_the_post_behind_and_told_to_wrap():
    with pytest.raises(ExerciseFailed) as failed:
        check("4.3", _update_forgetting_the_wrap)
    lines = str(failed.value).splitlines()
    assert lines[0] == "✘ Exercise 4.3 (one EKF update with a post's range and bearing): not right yet."
    assert lines[1].startswith("  input:    x=[0, 0, 0]") and "(a post behind: z and h(x) on either side of +-pi)" in str(failed.value)
    assert lines[-1] == (
        "  hint:     wrap the bearing of the innovation, y[1] = wrap_angle(z[1] - h[1]): a post seen at +179 deg and "
        "predicted at -179 deg is 2 deg off, not 358."
    )


def test_a_jacobian_that_divides_by_dtheta_is_told_about_the_straight_step():
    def divides(pose, d_m, dtheta_rad):  # the v/w form: right while turning, 0/0 driving straight
        theta = pose[2]
        k = d_m / dtheta_rad
        return np.array([[1, 0, k * (np.cos(theta + dtheta_rad) - np.cos(theta))], [0, 1, k * (np.sin(theta + dtheta_rad) - np.sin(theta))], [0, 0, 1]])

    report = exercise("4.1").evaluate(divides)
    assert report.mistake == "divides by dtheta" and "(dtheta = 0: a straight step)" in report.text
    assert "got:      ZeroDivisionError: float division by zero" in report.text and "hint:     with dtheta = 0 (driving straight)" in report.text


def test_an_error_no_mistake_explains_gets_the_general_hint():
    report = exercise("4.1").evaluate(lambda pose, d_m, dtheta_rad: pose["x"])
    assert report.mistake is None and "your function raised an error on this input" in report.text


def test_the_nees_cases_wrap_the_heading():
    case = next(c for c in exercise("4.4").cases if "+-pi" in c.label)
    x_true, x_est, P = case.args
    e = np.array([x_true[0] - x_est[0], 0.0, wrap_angle(x_true[2] - x_est[2])])
    assert exercise("4.4").reference(*case.args) == pytest.approx(e @ np.linalg.solve(P, e))
