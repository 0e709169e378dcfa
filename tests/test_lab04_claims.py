"""Lab 04's claims hold for every seed a student might set, not only for the lab's own.

Each seed runs exactly the lab's scenario (``look_around`` on the start mark, then
``square_course``, and the one-lap run that the tuning panel and section 7 filter again)
and checks the lab's thresholds.
"""

from __future__ import annotations

import numpy as np
import pytest

import turtlelab
from turtlelab.localisation import CourseErrors, EkfNoise, chi2_bounds, look_around, nees, share_inside, square_course

pytestmark = pytest.mark.slow  # a lab's cells over many seeds: the suite runs them, the other interpreters skip them

SEEDS = range(20)
ROOM = turtlelab.load_world("square")
BAND = chi2_bounds(3, 0.95)
_RUNS: dict[int, tuple] = {}


def _lab_run(seed: int):
    """Sections 3 and 4 of the lab with SEED = seed: the start scans, then two laps with the EKF."""
    if seed not in _RUNS:
        robot = turtlelab.connect("sim", world="square", seed=seed)
        start = look_around(robot, ROOM, scans=5)
        trace, ekf = square_course(robot, ROOM, laps=2)
        _RUNS[seed] = (start, trace, ekf)
    return _RUNS[seed]


_LAPS: dict[int, tuple] = {}


def _lap(seed: int):
    """Section 6's lap: one lap on a fresh simulated robot, the filter riding along (the panel and section 7 rerun it)."""
    if seed not in _LAPS:
        _LAPS[seed] = square_course(turtlelab.connect("sim", world="square", seed=seed), ROOM, laps=1)
    return _LAPS[seed]


def _share_in_band(seed: int, noise: EkfNoise) -> float:
    """Section 6: the lap filtered with ``noise``, as the panel does; the NEES's share inside the band."""
    trace, lap_ekf = _lap(seed)
    ekf = lap_ekf.rerun(noise)
    return share_inside(nees(trace.truth[:-1], ekf.history.x, ekf.history.P), BAND)


@pytest.mark.parametrize("seed", SEEDS)
def test_the_labs_claims_hold_for_the_seed(seed):
    start, trace, ekf = _lab_run(seed)
    # section 3: every post is found within 10 cm in one of the five start scans
    assert start.found(0.1).any(axis=0).all(), f"seed {seed}: posts found per scan {start.found(0.1).sum(axis=1)}"
    # section 4: the corners, the RMS, the largest error, the heading's band
    assert [e.detail["label"] for e in trace.events_of("waypoint_reached")] == list("ABCD") * 2
    errors = CourseErrors.of(trace, ekf)
    assert errors.ekf_rms_m < 0.01 and errors.ekf_rms_m < errors.odometry_rms_m, (seed, errors.ekf_rms_m, errors.odometry_rms_m)
    assert errors.ekf_m.max() < 0.025, (seed, errors.ekf_m.max())
    sigma_theta = ekf.history.sigma[:, 2]
    w_sent = trace.sent[:-1, 1]
    turning, straight = np.abs(w_sent) > 0.5, (np.abs(w_sent) < 0.05) & (trace.sent[:-1, 0] > 0.05)
    assert sigma_theta[turning].mean() > 1.5 * sigma_theta[straight].mean()
    updated = np.flatnonzero(ekf.history.n_landmarks[1:] > 0) + 1
    assert np.mean(sigma_theta[updated] < sigma_theta[updated - 1]) > 0.95
    # section 5: most steps inside the NEES band
    inside = share_inside(nees(trace.truth[:-1], ekf.history.x, ekf.history.P), BAND)
    assert inside > 0.75, (seed, inside)


@pytest.mark.parametrize("seed", SEEDS)
def test_a_far_too_small_R_is_overconfident_for_the_seed(seed):
    defaults = EkfNoise()
    tuned, overconfident = _share_in_band(seed, defaults), _share_in_band(seed, EkfNoise(range_sigma_m=0.003))
    assert overconfident < 0.75 * tuned, (seed, tuned, overconfident)


def test_odometry_drifts_more_over_the_second_lap_for_most_seeds():
    """The lab's words: "with most seeds it is off by far more over the second lap than over the first"."""
    grows = []
    for seed in SEEDS:
        _, trace, ekf = _lab_run(seed)
        odometry = CourseErrors.of(trace, ekf).odometry_m
        half = len(odometry) // 2
        grows.append(odometry[half:].mean() > 1.5 * odometry[:half].mean())
    assert np.mean(grows) >= 0.75, f"odometry's error grew by half over lap 2 for only {np.mean(grows):.0%} of the seeds"


def _commands_lap(seed: int, noise: EkfNoise) -> tuple[float, float, float]:
    """Section 7: section 6's lap predicted from its commands; (NEES share in the band, share above it, RMS [m])."""
    trace, lap_ekf = _lap(seed)
    ekf = lap_ekf.rerun(noise, motion="command")
    values = nees(trace.truth[:-1], ekf.history.x, ekf.history.P)
    rms_m = float(np.sqrt(np.mean(np.sum((ekf.history.x[:, :2] - trace.truth[:-1, :2]) ** 2, axis=1))))
    return share_inside(values, BAND), float(np.mean(values > BAND[1])), rms_m


@pytest.mark.parametrize("seed", SEEDS)
def test_on_commands_odometrys_q_is_overconfident_and_for_commands_consistent_for_the_seed(seed):
    """Section 7's claims, as the lab checks them for its SEED (it pinned seed 4 before: the old bounds failed on 8 of 30)."""
    odometry_in, odometry_above, _ = _commands_lap(seed, EkfNoise())
    commands_in, commands_above, rms_m = _commands_lap(seed, EkfNoise.for_commands())
    assert commands_in > 0.8 and rms_m < 0.01, (seed, commands_in, rms_m)
    assert odometry_above > max(0.025, commands_above) and odometry_in < commands_in, (seed, odometry_above, commands_above, odometry_in, commands_in)
