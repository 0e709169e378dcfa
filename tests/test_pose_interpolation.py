"""interpolate_pose: against the SE(2) formula, across the +-pi seam, at and beyond the samples; PoseHistory, and the SLAM and the parker placing a scan at its stamp."""

from __future__ import annotations

import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from turtlelab.errors import ConfigError
from turtlelab.frames import PoseHistory, compose, interpolate_pose, relative_pose, wrap_angle
from turtlelab.mapping import OccupancyGrid
from turtlelab.mapping.slam import ScanMatchingSlam
from turtlelab.parking import BayParker
from turtlelab.readings import Odometry, Scan
from turtlelab.sim import SimRobot
from turtlelab.world import load_world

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


def test_a_pose_history_reads_the_pose_between_its_readings():
    times, poses = _history()
    history = PoseHistory(maxlen=32)
    assert len(history) == 0 and history.first_s == math.inf
    for t, p in zip(times, poses):
        history.append(t, p)
    assert len(history) == 11 and history.first_s == 0.0
    for stamp in (-0.2, 0.0, 0.18, 0.33, 0.55, 0.97, 1.0, 3.0):
        np.testing.assert_allclose(history.at(stamp), piecewise_oracle(times, poses, stamp), atol=1e-12)
    # a full history forgets its oldest readings: 4 kept of 11
    short = PoseHistory(maxlen=4)
    for t, p in zip(times, poses):
        short.append(t, p)
    assert len(short) == 4 and short.first_s == times[-4]
    np.testing.assert_allclose(short.at(0.0), poses[-4], atol=1e-15)


def _scan(stamp_s):
    """Eight beams of 0.5 m, stamped at ``stamp_s``."""
    return Scan(np.full(8, 0.5), 0.0, 2 * math.pi / 8, 0.12, 3.5, stamp_s)


def test_slam_places_each_scan_at_the_odometry_of_its_stamp():
    slam = ScanMatchingSlam(OccupancyGrid.covering((0.0, 0.0, 1.0, 1.0)), match=False)
    times, poses = _history()
    # the scan an observation carries, by the index of its odometry reading: it lags the odometry
    scans = {0: -0.1, 1: 0.0, 4: 0.33, 6: 0.5, 10: 0.97}
    scan = None
    for k, (t, p) in enumerate(zip(times, poses)):
        scan = _scan(scans[k]) if k in scans else scan  # between new revolutions, the last one again
        slam(SimpleNamespace(odometry=Odometry(t, p, 0.0, 0.0), scan=scan))
    slam(SimpleNamespace(odometry=Odometry(1.0, poses[-1], 0.0, 0.0), scan=_scan(1.4)))  # a scan newer than the odometry
    # the scan at -0.1 s, older than any odometry, is not placed by a guess; each other one once
    assert [s.stamp_s for s in slam.steps] == [0.0, 0.33, 0.5, 0.97, 1.4]
    for step in slam.steps:
        np.testing.assert_allclose(step.odometry_pose, piecewise_oracle(times, poses, step.stamp_s), atol=1e-12)


def test_bay_parker_places_a_scan_at_the_pose_it_was_taken_from():
    world = load_world("parking")
    bay = world.bays["P"]
    pose_then = np.array([2.25, 0.95, 0.0])
    robot = SimRobot(world, start=pose_then, noise=False, seed=0)
    scan_then = replace(robot.scan(), stamp_s=0.0)  # the revolution taken at pose_then, at t = 0
    pose_now = pose_then + [0.06, -0.04, 0.08]  # where odometry says the robot is when the scan arrives
    blind = Scan(np.zeros(8), 0.0, 2 * math.pi / 8, 0.12, 3.5, -1.0)  # every beam invalid: nothing to map
    parker = BayParker(bay.pose, bay.size_m)
    for t, pose, scan in [(0.0, pose_then, blind), (0.1, pose_now, scan_then)]:
        obs = SimpleNamespace(t_s=t, pose=pose, scan=scan, odometry=Odometry(t, pose, 0.0, 0.0))
        assert parker(obs) == (0.0, 0.0)  # still looking
    # placed at pose_then the scan shows the bay where it is; at pose_now it would be 7 cm and 5 degrees off
    assert len(parker.fixes.history) == 1
    np.testing.assert_allclose(parker.fixes.history[0][1], bay.pose, atol=2e-3)
    np.testing.assert_allclose(parker.odometry_history.at(0.05), piecewise_oracle([0.0, 0.1], [pose_then, pose_now], 0.05), atol=1e-12)


def test_a_pose_history_reads_interpolate_poses_bits():
    # its reading between two poses is plain floats: interpolate_pose's very operations, so its bits
    rng = np.random.default_rng(0)
    for trial in range(300):
        n = int(rng.integers(2, 6))
        times = np.sort(rng.uniform(0.0, 1.0, n))
        if trial % 7 == 0:
            times[1] = times[0]  # two poses at one time: the later one counts
        poses = np.column_stack([rng.uniform(-2.0, 2.0, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
        history = PoseHistory(maxlen=8)
        for t, p in zip(times, poses):
            history.append(t, p)
        for t in [*rng.uniform(-0.2, 1.2, 5), *times]:
            i = int(np.searchsorted(times, t, side="right"))
            expected = poses[-1] if i == n else interpolate_pose(times[max(i - 1, 0) : i + 1], poses[max(i - 1, 0) : i + 1], t)
            assert history.at(float(t)).view(np.uint64).tolist() == np.asarray(expected).view(np.uint64).tolist()


def test_a_pose_history_refuses_what_it_could_not_interpolate():
    history = PoseHistory(maxlen=4)
    history.append(1.0, (0.0, 0.0, 0.0))
    with pytest.raises(ConfigError, match=r"t_s must be finite and not before the last pose's 1.0 s, got 0.5"):
        history.append(0.5, (0.0, 0.0, 0.0))
    with pytest.raises(ConfigError, match=r"t_s must be finite .* got nan"):
        history.append(math.nan, (0.0, 0.0, 0.0))
    with pytest.raises(ConfigError, match=r"pose_WR must be a pose \[x, y, theta\] of 3 finite numbers, got \(0.0, nan, 0.0\)"):
        history.append(2.0, (0.0, math.nan, 0.0))
    with pytest.raises(ConfigError, match=r"pose_WR must be a pose"):
        history.append(2.0, (0.0, 0.0))
    assert len(history) == 1 and history.newest_s == 1.0
