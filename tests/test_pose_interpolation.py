"""interpolate_pose: against the SE(2) formula, across the +-pi seam, at and beyond the samples."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from turtlelab.errors import ConfigError
from turtlelab.frames import compose, interpolate_pose, relative_pose, wrap_angle
from turtlelab.mapping import OccupancyGrid
from turtlelab.mapping.slam import ScanMatchingSlam
from turtlelab.parking import BayParker

pose = st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-math.pi, math.pi)).map(np.array)


def se2_oracle(p0, p1, f):
    """The motion from p0 to p1 measured in p0's frame, scaled by f: p0 (+) f (p0^-1 (+) p1).

    Its position is p0 + f (p1 - p0) exactly (the rotation in and out of p0's frame cancels)
    and its heading theta0 + f wrap(theta1 - theta0): the same interpolation, written differently.
    """
    return compose(p0, f * relative_pose(p0, p1))


@settings(max_examples=150, deadline=None)
@given(p0=pose, p1=pose, f=st.floats(0.0, 1.0))
def test_matches_the_se2_formulation(p0, p1, f):
    times = [2.0, 2.5]
    got = interpolate_pose(times, [p0, p1], 2.0 + 0.5 * f)
    want = se2_oracle(p0, p1, f)
    np.testing.assert_allclose(got[:2], want[:2], atol=1e-9)
    assert abs(wrap_angle(got[2] - want[2])) < 1e-9
    assert -math.pi < got[2] <= math.pi


def test_the_heading_takes_the_shorter_arc_across_pi():
    # from 170 deg to -170 deg is 20 deg counter-clockwise through 180, not 340 back through 0
    p0, p1 = [0.0, 0.0, math.radians(170)], [1.0, 2.0, math.radians(-170)]
    mid = interpolate_pose([0.0, 1.0], [p0, p1], 0.5)
    np.testing.assert_allclose(mid, [0.5, 1.0, math.pi], atol=1e-12)
    quarter = interpolate_pose([0.0, 1.0], [p0, p1], 0.75)
    assert quarter[2] == pytest.approx(math.radians(-175))


def test_samples_are_reproduced_and_the_ends_are_held():
    times = np.array([0.0, 0.1, 0.3, 0.6])
    poses = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.2], [0.3, 0.1, 0.5], [0.4, 0.4, 1.5]])
    np.testing.assert_allclose(interpolate_pose(times, poses, times), poses, atol=1e-15)
    np.testing.assert_array_equal(interpolate_pose(times, poses, -5.0), poses[0])
    np.testing.assert_array_equal(interpolate_pose(times, poses, 9.0), poses[-1])
    # a vector of times gives one pose each; halfway between samples 2 and 3
    many = interpolate_pose(times, poses, [0.45, 0.2])
    assert many.shape == (2, 3)
    np.testing.assert_allclose(many, [[0.35, 0.25, 1.0], [0.2, 0.05, 0.35]], atol=1e-12)


def test_one_sample_and_repeated_times():
    np.testing.assert_array_equal(interpolate_pose([1.0], [[1.0, 2.0, 3.0]], 7.0), [1.0, 2.0, 3.0])
    # two readings with one stamp: the later one counts
    poses = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]
    np.testing.assert_array_equal(interpolate_pose([0.0, 1.0, 1.0], poses, 1.0), poses[2])


@pytest.mark.parametrize(
    "times, poses, t, message",
    [
        ([], np.zeros((0, 3)), 0.0, r"times_s must be a non-empty \(k,\) array of finite times \[s\], got \[\]"),
        ([0.0, math.nan], np.zeros((2, 3)), 0.0, r"times_s must be a non-empty \(k,\) array of finite times \[s\], got \[0.0, nan\]"),
        ([0.0, 1.0], np.zeros((3, 3)), 0.0, r"poses_WR must be a \(2, 3\) array of finite poses, one per time, got shape \(3, 3\)"),
        ([0.0, 1.0], [[0, 0, 0], [0, math.inf, 0]], 0.0, r"poses_WR must be a \(2, 3\) array of finite poses, one per time, got shape \(2, 3\)"),
        ([1.0, 0.0], np.zeros((2, 3)), 0.5, r"times_s must not decrease, got \[1.0, 0.0\]"),
        ([0.0, 1.0], np.zeros((2, 3)), math.nan, r"t_s must be finite, got nan"),
    ],
)
def test_bad_inputs(times, poses, t, message):
    with pytest.raises(ConfigError, match=f"^{message}$"):
        interpolate_pose(times, poses, t)


def piecewise_oracle(times, poses, t):
    """A loop over the intervals with the SE(2) formula, holding the ends."""
    if t <= times[0]:
        return poses[0]
    for t0, t1, p0, p1 in zip(times[:-1], times[1:], poses[:-1], poses[1:]):
        if t0 <= t <= t1:
            return se2_oracle(p0, p1, (t - t0) / (t1 - t0))
    return poses[-1]


def _history():
    times = np.linspace(0.0, 1.0, 11)
    theta = wrap_angle(3.0 + 0.8 * times)  # crosses +pi at t ~ 0.18
    poses = np.column_stack([np.cos(times), np.sin(2 * times), theta])
    return times, poses


def test_slam_reads_odometry_at_a_scan_stamp_with_it():
    slam = ScanMatchingSlam(OccupancyGrid.covering((0.0, 0.0, 1.0, 1.0)))
    times, poses = _history()
    for t, p in zip(times, poses):
        slam._odometry_history.append((t, p))
    for stamp in (0.0, 0.33, 0.5, 0.97, 1.0, 1.4):
        np.testing.assert_allclose(slam._odometry_at(stamp), piecewise_oracle(times, poses, stamp), atol=1e-12)
    assert slam._odometry_at(-0.1) is None  # older than the history: not guessed


def test_bay_parker_reads_odometry_at_a_scan_stamp_with_it():
    parker = BayParker((1.0, 1.0, 0.0), (0.3, 0.3))
    times, poses = _history()
    for t, p in zip(times, poses):
        parker.history.add(t, p)
    for stamp in (-0.2, 0.0, 0.18, 0.55, 1.0, 3.0):
        np.testing.assert_allclose(parker.history.at(stamp), piecewise_oracle(times, poses, stamp), atol=1e-12)
