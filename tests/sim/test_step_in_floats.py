"""The simulator's step and the bay's coarse search in plain floats and blocks give numpy's bits.

``SimRobot._advance`` integrates its ten arcs, sums and noise in plain floats, and
``_best_hypothesis`` scores its hypotheses in blocks, in place; each is checked here
against the array expression it replaced, bit for bit (``test_seeded_digest.py`` checks
whole runs against the package before the speed work).
"""

from __future__ import annotations

import numpy as np
import pytest

from turtlelab.bay import _best_hypothesis, _hypotheses, _nearest_wall, _scores, _to_bay, _well_inside
from turtlelab.kinematics import integrate_poses
from turtlelab.sim import SimRobot
from turtlelab.sim.robot import _GYRO_OWED_MAX, _arcs, _Normals, _sum


def bits(values) -> np.ndarray:
    return np.asarray(values, dtype=float).view(np.uint64)


@pytest.mark.parametrize("n", [*range(1, 40), 127, 128, 129, 300])
def test_sum_is_numpys_sum(n):
    rng = np.random.default_rng(n)
    for _ in range(50):
        values = rng.normal(size=n) * 10.0 ** rng.uniform(-4, 4, size=n)  # magnitudes apart: rounding shows
        assert bits(_sum(values.tolist())) == bits(np.sum(values)), values


def test_normals_taken_a_few_at_a_time_are_the_generators_draws():
    # what the step took before: normal(0, s, size) of the generator, 20 and 10 at a time
    sigma = 0.05
    before = np.random.default_rng(7)
    drawn = np.concatenate([before.normal(0.0, sigma, size=k) for k in [20, 20, 10, 20, 4000, 20, 3, 20] * 3])
    normals = _Normals(np.random.default_rng(7), block=64)
    taken = [0.0 + sigma * z for k in [20, 20, 10, 20, 4000, 20, 3, 20] * 3 for z in normals.take(k)]
    np.testing.assert_array_equal(bits(taken), bits(drawn))


def test_arcs_are_integrate_poses_and_the_last_alone_is_the_last():
    rng = np.random.default_rng(3)
    for _ in range(200):
        start = [*rng.uniform(-3.0, 3.0, 2), rng.uniform(-np.pi, np.pi)]
        n = int(rng.integers(1, 25))
        distances, turns = rng.uniform(-0.002, 0.002, n), rng.uniform(-0.03, 0.03, n)
        turns[rng.uniform(size=n) < 0.2] = 0.0  # straight steps: the sinc's 0 / 0
        every = _arcs(start, distances.tolist(), turns.tolist(), 1.0)  # v * 1.0 is v: these very arcs
        np.testing.assert_array_equal(bits(every), bits(integrate_poses(np.array(start), distances, turns)))
        assert bits(_arcs(start, distances.tolist(), turns.tolist(), 1.0, every=False)).tolist() == bits(every[-1]).tolist()
        h = 0.01  # the step's own products: arcs at speeds for h are integrate_poses of v h and w h
        speeds, rates = (distances / h).tolist(), (turns / h).tolist()
        expected = integrate_poses(np.array(start), np.array(speeds) * h, np.array(rates) * h)
        np.testing.assert_array_equal(bits(_arcs(start, speeds, rates, h)), bits(expected))


def test_the_imu_yaw_read_late_is_the_yaw_read_every_step():
    # the gyro's steps are added to the IMU's yaw when it is read: read every sleep or once after
    # more sleeps than wait at most, the yaw is the same sum, bit for bit
    every, late = SimRobot("parking", seed=3), SimRobot("parking", seed=3)
    yaws = []
    for k in range(_GYRO_OWED_MAX + 7):
        for robot in (every, late):
            robot.drive(0.0, 0.3 * np.sin(0.01 * k))  # turning in place, both ways
            robot.sleep(0.1)
        yaws.append(every.imu().yaw_rad)
    assert late.imu().yaw_rad == yaws[-1] and len(set(yaws)) > 100


def best_hypothesis_as_it_was(points, hypotheses, size_m, gate_m):
    """The coarse search before the blocks: every hypothesis at once, through _to_bay and _nearest_wall."""
    qx, qy = _to_bay(points, hypotheses)
    half_depth, half_width = 0.5 * size_m[0], 0.5 * size_m[1]
    residual, _ = _nearest_wall(qx, qy, half_depth, half_width)
    score = np.clip(1.0 - (residual / gate_m) ** 2, 0.0, None).sum(axis=1)
    score -= np.count_nonzero(_well_inside(qx, qy, half_depth, half_width, gate_m), axis=1)
    return score


@pytest.mark.parametrize("n_points", [1, 9, 40, 360])
def test_coarse_search_scores_are_the_plain_ones(n_points):
    rng = np.random.default_rng(n_points)
    guess = np.array([1.2, 0.8, 0.4])
    size = (0.3, 0.28)
    # half the points on the bay's walls and past their ends (noisy, in its frame B), half anywhere around it
    n_wall = n_points // 2
    along = rng.uniform(-0.5, 0.5, n_wall) * (size[1] + 0.1)
    q_B = np.column_stack([np.full(n_wall, 0.5 * size[0]), along])
    side = rng.uniform(size=n_wall) < 0.6  # these on a side wall instead, y = +-w/2
    q_B[side] = np.column_stack([along[side] * size[0] / size[1], np.sign(along[side]) * 0.5 * size[1]])
    q_B += rng.normal(0.0, 0.01, q_B.shape)
    c, s = np.cos(guess[2]), np.sin(guess[2])
    on_walls = guess[:2] + q_B @ np.array([[c, s], [-s, c]])  # p_W = t + R q_B
    points = np.concatenate([on_walls, guess[:2] + rng.uniform(-0.4, 0.4, (n_points - n_wall, 2))])
    hypotheses = _hypotheses(guess, 0.18, 0.20, 0.045, 0.05)
    for gate in (0.02, 0.06):
        blocks = np.concatenate([_scores(points, hypotheses[k : k + 50], size, gate) for k in range(0, len(hypotheses), 50)])
        np.testing.assert_array_equal(bits(blocks), bits(best_hypothesis_as_it_was(points, hypotheses, size, gate)))
        expected = hypotheses[int(np.argmax(best_hypothesis_as_it_was(points, hypotheses, size, gate)))]
        np.testing.assert_array_equal(_best_hypothesis(points, hypotheses, size, gate), expected)
