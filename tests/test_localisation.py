"""EKF localisation: models against numerical differentiation, detection against exact
ray casting, association, one filter step against the textbook equations, seeded runs."""

from __future__ import annotations

import math
import statistics
import warnings

import numpy as np
import pytest

import turtlelab
from turtlelab import ConfigError, Scan
from turtlelab.frames import wrap_angle
from turtlelab.localisation import (
    Ekf,
    EkfNoise,
    LandmarkMap,
    arc_from_poses,
    associate,
    chi2_bounds,
    chi2_quantile,
    detect_landmarks,
    landmark_jacobian,
    landmark_measurement,
    motion_jacobians,
    motion_model,
    nees,
    numerical_jacobian,
    residual_range_bearing,
    share_inside,
    yaw_jacobian,
    yaw_measurement,
)
from turtlelab.localisation._filterpy import FILTERPY_VERSION, filterpy_supports_numpy
from turtlelab.sim.raycast import cast_rays
from turtlelab.spec import LDS01

RNG_SEED = 20240504


def random_cases(n, seed=RNG_SEED):
    rng = np.random.default_rng(seed)
    poses = np.column_stack([rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(-np.pi, np.pi, n)])
    d = rng.uniform(-0.05, 0.05, n)
    dtheta = rng.uniform(-0.4, 0.4, n)
    dtheta[:3] = [0.0, 1e-9, -3e-7]  # straight and nearly straight steps: the series branch
    return poses, d, dtheta


# ----- models and Jacobians -----------------------------------------------------------------------


@pytest.mark.parametrize("k", range(12))
def test_motion_jacobians_match_numerical_differentiation(k):
    poses, d, dtheta = random_cases(12)
    pose, u = poses[k], np.array([d[k], dtheta[k]])
    F, V = motion_jacobians(pose, *u)
    F_num = numerical_jacobian(lambda x: motion_model(x, *u), pose, angle_rows=(2,))
    V_num = numerical_jacobian(lambda uu: motion_model(pose, *uu), u, angle_rows=(2,))
    np.testing.assert_allclose(F, F_num, atol=1e-7)
    np.testing.assert_allclose(V, V_num, atol=1e-7)


@pytest.mark.parametrize("offset", [(0.0, 0.0), (-0.032, 0.0), (0.05, -0.02)])
@pytest.mark.parametrize("k", range(6))
def test_landmark_jacobian_matches_numerical_differentiation(offset, k):
    rng = np.random.default_rng(k)
    pose = np.array([rng.uniform(0, 2), rng.uniform(0, 2), rng.uniform(-np.pi, np.pi)])
    landmark = pose[:2] + rng.uniform(0.3, 2.0) * np.array([np.cos(k), np.sin(k)])
    H = landmark_jacobian(pose, landmark, offset)
    H_num = numerical_jacobian(lambda x: landmark_measurement(x, landmark, offset), pose, angle_rows=(1,))
    np.testing.assert_allclose(H, H_num, atol=1e-6)


def test_landmark_measurement_is_the_geometry_of_the_sensor():
    # robot at (1, 1) facing +y, sensor 0.1 m behind it at (1, 0.9); post at (1, 2.9): 2 m straight ahead
    z = landmark_measurement([1.0, 1.0, np.pi / 2], [1.0, 2.9], (-0.1, 0.0))
    np.testing.assert_allclose(z, [2.0, 0.0], atol=1e-12)
    # post to the robot's left (world -x): bearing +90 degrees
    z = landmark_measurement([1.0, 1.0, np.pi / 2], [-0.5, 1.0], (0.0, 0.0))
    np.testing.assert_allclose(z, [1.5, np.pi / 2], atol=1e-12)


def test_yaw_model_and_jacobian():
    pose = np.array([0.3, -0.2, 3.1])
    H_num = numerical_jacobian(lambda x: yaw_measurement(x, -0.2), pose, angle_rows=(0,))
    np.testing.assert_allclose(yaw_jacobian(pose, -0.2), H_num, atol=1e-8)
    assert yaw_measurement(pose, -0.2)[0] == pytest.approx(wrap_angle(3.3))


@pytest.mark.parametrize("k", range(12))
def test_arc_from_poses_inverts_the_motion_model(k):
    poses, d, dtheta = random_cases(12, seed=7)
    after = motion_model(poses[k], d[k], dtheta[k])
    np.testing.assert_allclose(arc_from_poses(poses[k], after), (d[k], dtheta[k]), atol=1e-12)


def test_arc_from_poses_does_not_depend_on_the_odometry_frame():
    before, after = np.array([0.2, 0.1, 0.3]), motion_model([0.2, 0.1, 0.3], 0.04, 0.2)
    shift = np.array([5.0, -3.0, 2.0])  # the same motion seen in another frame
    moved = [turtlelab.compose(shift, p) for p in (before, after)]
    np.testing.assert_allclose(arc_from_poses(*moved), arc_from_poses(before, after), atol=1e-12)


# ----- landmark detection on exact scans -------------------------------------------------------------


def exact_scan(sensor_pose_W, circles, segments=np.zeros((0, 2, 2)), lidar=LDS01, dropouts=()):
    """A noise-free LDS-01 scan cast exactly (turtlelab.sim.raycast) from the sensor's pose."""
    ranges = cast_rays(sensor_pose_W[:2], sensor_pose_W[2] + lidar.beam_angles_rad, segments, np.asarray(circles, float).reshape(-1, 3))
    ranges = np.where((ranges >= lidar.range_min_m) & (ranges <= lidar.range_max_m), ranges, lidar.invalid_value)
    ranges[list(dropouts)] = lidar.invalid_value
    return Scan(ranges, lidar.angle_min_rad, lidar.angle_increment_rad, lidar.range_min_m, lidar.range_max_m, 0.0)


def expected_z(sensor_pose_W, centre):
    return landmark_measurement(sensor_pose_W, centre)


@pytest.mark.parametrize("distance", [0.4, 1.0, 2.0, 2.8])
@pytest.mark.parametrize("bearing_deg", [0.0, 37.3, -120.6, 179.5])
def test_a_post_is_found_where_it_stands(distance, bearing_deg):
    sensor = np.array([1.0, 1.0, 0.4])
    b = math.radians(bearing_deg)
    centre = sensor[:2] + distance * np.array([np.cos(sensor[2] + b), np.sin(sensor[2] + b)])
    det = detect_landmarks(exact_scan(sensor, [[*centre, 0.05]]), 0.05)
    assert len(det) == 1
    # a 2-3 beam cluster pins the range to about 1 % (the LDS-01 itself: +-5 % beyond 0.5 m)
    assert det.ranges_m[0] == pytest.approx(distance, abs=0.01 * max(distance, 0.5))
    # the bearing is known to within half a beam of the 1-degree LiDAR
    assert abs(wrap_angle(det.bearings_rad[0] - b)) <= 0.5 * LDS01.angle_increment_rad + 1e-9


def test_a_far_post_that_only_one_beam_hits_needs_min_points_1():
    sensor = np.array([0.0, 0.0, 0.0])
    scan = exact_scan(sensor, [[3.3, 0.0, 0.05]])
    assert np.sum(scan.valid) == 1
    assert len(detect_landmarks(scan)) == 0
    det = detect_landmarks(scan, min_points=1)
    assert len(det) == 1 and det.ranges_m[0] == pytest.approx(3.3, abs=1e-9)


def test_a_post_straddling_the_first_beam_is_found_once():
    sensor = np.array([0.0, 0.0, 0.0])
    det = detect_landmarks(exact_scan(sensor, [[1.0, 0.003, 0.05]]), 0.05)
    assert len(det) == 1
    assert abs(det.bearings_rad[0] - 0.003) < 0.01


def test_walls_and_the_wall_behind_a_post_are_not_posts():
    walls = np.array([[[-2, -2], [2, -2]], [[2, -2], [2, 2]], [[2, 2], [-2, 2]], [[-2, 2], [-2, -2]]], dtype=float)
    sensor = np.array([0.0, 0.0, 0.0])
    assert len(detect_landmarks(exact_scan(sensor, [], walls), 0.05)) == 0
    # a post in front of a wall: the wall pieces on either side are behind it, and not posts
    det = detect_landmarks(exact_scan(sensor, [[1.0, 0.5, 0.05]], walls), 0.05)
    assert len(det) == 1
    np.testing.assert_allclose(det.centres_sensor[0], [1.0, 0.5], atol=0.01)
    # a big circle (a 0.3 m drum) is too wide to be a post
    assert len(detect_landmarks(exact_scan(sensor, [[1.0, 0.5, 0.3]], walls), 0.05)) == 0


def test_invalid_beams_split_clusters_without_inventing_posts():
    sensor = np.array([0.0, 0.0, 0.0])
    scan = exact_scan(sensor, [[1.5, 0.0, 0.05], [0.0, -1.2, 0.05]], dropouts=range(100, 200))
    det = detect_landmarks(scan, 0.05)
    assert len(det) == 2
    np.testing.assert_allclose(np.sort(det.ranges_m), [1.2, 1.5], atol=0.005)


def test_an_all_invalid_scan_finds_nothing():
    scan = Scan(np.zeros(360), 0.0, math.radians(1), 0.12, 3.5, 0.0)
    assert len(detect_landmarks(scan)) == 0


# ----- association ---------------------------------------------------------------------------------------


def square_map():
    return LandmarkMap.from_world(turtlelab.load_world("square"))


def test_association_pairs_each_detection_with_its_landmark_and_rejects_clutter():
    landmarks = square_map()
    pose = np.array([1.2, 1.0, 0.7])
    offset = (-0.032, 0.0)
    z_true = np.array([landmark_measurement(pose, p, offset) for p in landmarks.positions_W])
    order = [2, 0, 3, 1]
    z = np.vstack([z_true[order], [[0.9, 0.1]]])  # plus one clutter return
    from turtlelab.localisation import Detections

    detections = Detections(z[:, 0], z[:, 1], np.full(len(z), 3))
    P = np.diag([0.02, 0.02, 0.01]) ** 2
    noise = EkfNoise()
    matches = associate(pose, P, detections, landmarks, noise.R_landmark, chi2_quantile(0.99, 2), offset)
    assert sorted((m.detection, m.landmark) for m in matches) == [(0, 2), (1, 0), (2, 3), (3, 1)]
    assert all(m.distance2 < 1e-12 for m in matches)
    # with the pose 0.5 m off and a confident filter, nothing falls inside the gate
    far = associate(pose + [0.5, 0.0, 0.0], P, detections, landmarks, noise.R_landmark, 9.21, offset)
    assert far == []


def test_association_takes_each_landmark_once():
    landmarks = LandmarkMap(np.array([[2.0, 0.0]]), 0.05)
    from turtlelab.localisation import Detections

    detections = Detections(np.array([2.01, 1.99]), np.array([0.0, 0.001]), np.array([3, 3]))
    matches = associate([0, 0, 0], np.eye(3) * 1e-4, detections, landmarks, EkfNoise().R_landmark, 9.21)
    assert len(matches) == 1 and matches[0].landmark == 0


# ----- one filter step against the textbook equations -------------------------------------------------------


def test_predict_and_update_match_the_ekf_equations_written_out():
    noise = EkfNoise()
    start = np.array([0.5, 0.4, 0.3])
    ekf = Ekf(start, square_map(), noise)
    landmark, offset = np.array([2.2, 0.35]), (-0.032, 0.0)

    ekf.predict(0.05, 0.1, 0.1)
    ekf.update_landmark([1.75, -0.35], landmark, offset)

    # the same step by hand
    x, P = start.copy(), np.diag(np.square(noise.initial_sigma))
    F, V = motion_jacobians(x, 0.05, 0.1)
    x = motion_model(x, 0.05, 0.1)
    P = F @ P @ F.T + V @ noise.motion_covariance(0.05, 0.1, 0.1) @ V.T
    H = landmark_jacobian(x, landmark, offset)
    y = np.array([1.75, -0.35]) - landmark_measurement(x, landmark, offset)
    y[1] = wrap_angle(y[1])
    S = H @ P @ H.T + noise.R_landmark
    K = P @ H.T @ np.linalg.inv(S)
    x = x + K @ y
    P = (np.eye(3) - K @ H) @ P

    np.testing.assert_allclose(ekf.x, x, atol=1e-12)
    np.testing.assert_allclose(ekf.P, P, atol=1e-12)


def test_bearing_residual_is_wrapped_across_pi():
    # a post straight behind: predicted bearing close to +pi, measured close to -pi
    ekf = Ekf([0.0, 0.0, 0.0], LandmarkMap(np.array([[-2.0, 0.001]]), 0.05))
    before = ekf.x
    ekf.update_landmark([2.0, -math.pi + 0.001], [-2.0, 0.001])
    assert np.all(np.abs(ekf.x - before) < 0.01)  # unwrapped, the 2 pi residual would throw it off


def test_imu_yaw_offset_is_fixed_by_the_first_reading():
    ekf = Ekf([0.0, 0.0, 1.0], None, EkfNoise(initial_sigma=(0.02, 0.02, 0.1), yaw_sigma_rad=0.1), use_imu=True)
    ekf.update_yaw(0.2)  # the IMU's own frame: offset 0.8 rad
    np.testing.assert_allclose(ekf.x, [0.0, 0.0, 1.0])
    ekf.update_yaw(0.3)  # it reads 0.1 rad more: equal variances meet halfway
    assert ekf.x[2] == pytest.approx(1.05, abs=1e-9)
    assert ekf.P[2, 2] == pytest.approx(0.005, rel=1e-9)


# ----- seeded runs on the square course -----------------------------------------------------------------------


def run_square(seed, laps=2, motion="odometry", noise=None, use_imu=False):
    robot = turtlelab.connect(world="square", seed=seed)
    world = robot.world
    noise = noise if noise is not None else (EkfNoise() if motion == "odometry" else EkfNoise.for_commands())
    ekf = Ekf(world.start_pose, LandmarkMap.from_world(world), noise, motion=motion, use_imu=use_imu)
    corners = [world.goals[name].position_W for name in "ABCD"] * laps
    follower = turtlelab.WaypointFollower(corners, labels="ABCD" * laps)
    trace = turtlelab.run(robot, follower, estimator=ekf, max_time_s=follower.max_time_s)
    return trace, ekf


def rms_position_error(poses, truth):
    return float(np.sqrt(np.mean(np.sum((poses[:, :2] - truth[:, :2]) ** 2, axis=1))))


@pytest.fixture(scope="module")
def square_run():
    return run_square(seed=3)


def test_the_ekf_beats_odometry_on_the_square(square_run):
    trace, ekf = square_run
    assert [e.detail["label"] for e in trace.events_of("waypoint_reached")] == list("ABCD") * 2
    truth = trace.truth[:-1]
    ekf_rms = rms_position_error(trace.estimate[:-1], truth)
    odo_rms = rms_position_error(trace.odometry[:-1], truth)
    assert ekf_rms < 0.3 * odo_rms
    assert ekf_rms < 0.01
    np.testing.assert_array_equal(ekf.history.x, trace.estimate[:-1])
    # every second step brings a new scan (5 Hz LiDAR, 10 Hz loop), and nearly every scan sees posts
    used = ekf.history.n_landmarks
    assert np.mean(used > 0) == pytest.approx(0.5, abs=0.03)
    assert np.mean(used[used > 0] >= 2) > 0.95


def test_the_ekf_is_consistent_on_the_square(square_run):
    trace, ekf = square_run
    values = nees(trace.truth[:-1], ekf.history.x, ekf.history.P)
    assert share_inside(values, chi2_bounds(3, 0.95)) > 0.85


def test_commanded_velocities_and_imu_also_localise():
    trace, ekf = run_square(seed=5, laps=1, motion="command", use_imu=False)
    truth = trace.truth[:-1]
    assert rms_position_error(trace.estimate[:-1], truth) < 0.01
    assert share_inside(nees(truth, ekf.history.x, ekf.history.P), chi2_bounds(3, 0.95)) > 0.85


def test_an_imu_run_keeps_the_heading():
    trace, ekf = run_square(seed=1, laps=1, motion="command", use_imu=True)
    error = np.abs(wrap_angle(trace.estimate[:-1, 2] - trace.truth[:-1, 2]))
    assert error.max() < 0.05


def test_without_landmarks_the_filter_follows_odometry_and_grows_uncertain():
    robot = turtlelab.connect(world="square", seed=2)
    ekf = Ekf(robot.world.start_pose, None)
    trace = turtlelab.run(robot, turtlelab.move_to_controller(robot.world.goals["A"].position_W), estimator=ekf)
    # odometry integrates 10 ms sub-steps; the filter takes each 0.1 s increment as one arc
    np.testing.assert_allclose(trace.estimate[:-1], trace.odometry[:-1], atol=5e-4)
    sigma = ekf.history.sigma
    assert sigma[-1, 0] > sigma[0, 0]


# ----- consistency tools -----------------------------------------------------------------------------------------


@pytest.mark.parametrize("p", [0.025, 0.5, 0.95, 0.99])
def test_chi2_quantiles_match_closed_forms(p):
    # 2 dof: F(x) = 1 - exp(-x/2);  1 dof: the square of a standard normal
    assert chi2_quantile(p, 2) == pytest.approx(-2.0 * math.log(1.0 - p), rel=1e-9)
    assert chi2_quantile(p, 1) == pytest.approx(statistics.NormalDist().inv_cdf(0.5 + p / 2) ** 2, rel=1e-9)
    # 3 dof: F(x) = erf(sqrt(x/2)) - sqrt(2x/pi) exp(-x/2)
    x = chi2_quantile(p, 3)
    assert math.erf(math.sqrt(x / 2)) - math.sqrt(2 * x / math.pi) * math.exp(-x / 2) == pytest.approx(p, abs=1e-9)


def test_nees_of_a_known_error():
    P = np.diag([0.04, 0.01, 0.25])
    values = nees([[0.2, 0.1, 0.5]], [[0.0, 0.0, 0.0]], [P])
    assert values[0] == pytest.approx(0.2**2 / 0.04 + 0.1**2 / 0.01 + 0.5**2 / 0.25)
    # the heading error is wrapped: 2 pi - 0.1 is an error of 0.1
    assert nees([[0, 0, math.pi - 0.05]], [[0, 0, -math.pi + 0.05]], [P])[0] == pytest.approx(0.01 / 0.25)


# ----- filterpy under numpy 2 -------------------------------------------------------------------------------------


def test_installed_filterpy_works_with_installed_numpy():
    assert filterpy_supports_numpy()
    assert not filterpy_supports_numpy("1.4.5", "2.0.0")
    assert filterpy_supports_numpy("1.4.5", "1.26.4")
    assert int(FILTERPY_VERSION.split(".")[0]) >= 2 or int(np.__version__.split(".")[0]) < 2
    from filterpy.stats import logpdf, multivariate_gaussian

    # filterpy 1.4.5 raised "Unable to avoid copy" here under numpy 2 (np.array(copy=False) on a list)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # the function itself is deprecated
        density = multivariate_gaussian([1.0, 2.0], [1.0, 2.0], [[1.0, 0.0], [0.0, 1.0]])
    assert density == pytest.approx(1.0 / (2.0 * math.pi))
    assert logpdf([1.0, 2.0], [1.0, 2.0], np.eye(2)) == pytest.approx(-math.log(2.0 * math.pi))


def test_filterpy_mahalanobis_is_fresh_after_an_update():
    # filterpy 1.4.5 never set SI in update(), so mahalanobis read zeros; the EKF's own update, on filterpy's filter
    from filterpy.kalman import ExtendedKalmanFilter

    f = ExtendedKalmanFilter(dim_x=3, dim_z=2)
    f.x, f.P = np.zeros(3), np.diag(np.square(EkfNoise().initial_sigma))
    args = (np.array([2.0, 0.0]), (0.0, 0.0))
    f.update(np.array([2.1, 0.05]), landmark_jacobian, landmark_measurement, R=EkfNoise().R_landmark, args=args, hx_args=args, residual=residual_range_bearing)
    assert f.mahalanobis == pytest.approx(math.sqrt(f.y @ np.linalg.inv(f.S) @ f.y), rel=1e-12)
    assert f.mahalanobis > 0.5
    ekf = Ekf([0.0, 0.0, 0.0], None)  # the same update through the EKF: the same posterior
    ekf.update_landmark([2.1, 0.05], [2.0, 0.0])
    np.testing.assert_allclose(ekf.x, f.x, atol=1e-15)
    np.testing.assert_allclose(ekf.P, f.P, atol=1e-15)


# ----- bad inputs -----------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: Ekf([0, 0, 0], None, motion="odom"), "unknown motion source 'odom'.*Did you mean 'odometry'"),
        (lambda: Ekf([0, 0], None), r"start_pose must be a pose \[x, y, theta\]"),
        (lambda: Ekf([0, 0, 0], [[1, 2]]), "landmarks must be a LandmarkMap"),
        (lambda: Ekf([0, 0, 0], None, noise={"range_sigma_m": 0.1}), "noise must be an EkfNoise"),
        (lambda: Ekf([0, 0, 0], None, use_imu="yes"), "use_imu must be True or False"),
        (lambda: EkfNoise(range_sigma_m=0.0), "range_sigma_m must be > 0, got 0.0"),
        (lambda: EkfNoise(distance_fraction=-0.1), "distance_fraction must be >= 0, got -0.1"),
        (lambda: EkfNoise(gate_probability=1.0), r"gate_probability must lie in \(0, 1\), got 1.0"),
        (lambda: EkfNoise(initial_sigma=(0.1, 0.1)), "initial_sigma must be 3 finite numbers > 0"),
        (lambda: LandmarkMap(np.zeros((3, 3)), 0.05), r"positions_W must be an \(n, 2\) array"),
        (lambda: LandmarkMap(np.zeros((2, 2)), -0.05), "radii_m must be finite and > 0"),
        (lambda: LandmarkMap.from_world(turtlelab.load_world("empty")), "world 'empty' has no circle"),
        (lambda: detect_landmarks(np.ones(360)), "scan must be a turtlelab.Scan, got ndarray"),
        (lambda: detect_landmarks(exact_scan(np.zeros(3), []), radius_m=-1), "radius_m must be > 0, got -1"),
        (lambda: detect_landmarks(exact_scan(np.zeros(3), []), min_points=0), "min_points must be an integer >= 1, got 0"),
        (lambda: chi2_quantile(0.95, 0), "dof must be an integer >= 1, got 0"),
        (lambda: chi2_quantile(1.5, 3), r"probability must lie in \(0, 1\), got 1.5"),
        (lambda: nees(np.zeros((2, 3)), np.zeros((3, 3)), np.tile(np.eye(3), (2, 1, 1))), "one row per step, got 2, 3 and 2"),
        (lambda: Ekf([0, 0, 0], None).predict(math.nan, 0.0), "d_m must be a finite number, got nan"),
        (lambda: Ekf([0, 0, 0], None).predict_command(0.1, 0.0, -0.1), "dt_s must be >= 0, got -0.1"),
    ],
)
def test_bad_inputs_raise_config_errors_that_name_the_argument(make, message):
    with pytest.raises(ConfigError, match=message):
        make()


# ----- figures --------------------------------------------------------------------------------------------------


def test_covariance_ellipse_axes_follow_the_eigenvectors():
    from turtlelab.plotting import covariance_ellipse

    c, s = math.cos(0.6), math.sin(0.6)
    R = np.array([[c, -s], [s, c]])
    ellipse = covariance_ellipse([1.0, 2.0], R @ np.diag([0.09, 0.01]) @ R.T, probability=0.95)
    k = math.sqrt(-2.0 * math.log(0.05))  # sqrt(chi2_2(0.95))
    assert ellipse.width == pytest.approx(2 * 0.3 * k) and ellipse.height == pytest.approx(2 * 0.1 * k)
    assert math.radians(ellipse.angle) % math.pi == pytest.approx(0.6)


def test_ellipse_outlines_lie_on_the_probability_contour():
    from turtlelab.plotting.ekf import ellipse_outlines

    c, s = math.cos(0.6), math.sin(0.6)
    R = np.array([[c, -s], [s, c]])
    covariances = np.stack([R @ np.diag([0.09, 0.01]) @ R.T, np.diag([0.04, 0.16])])
    means = np.array([[1.0, 2.0], [-0.5, 0.0]])
    outlines = ellipse_outlines(means, covariances, probability=0.95, points=20)
    assert outlines.shape == (2 * 21, 2) and np.isnan(outlines[20]).all() and np.isnan(outlines[41]).all()
    for k in range(2):  # every point p: (p - mu)^T P^-1 (p - mu) = chi2_2(0.95) = -2 ln 0.05
        e = outlines[21 * k : 21 * k + 20] - means[k]
        np.testing.assert_allclose(np.einsum("ni,ij,nj->n", e, np.linalg.inv(covariances[k]), e), -2.0 * math.log(0.05))
    # the first outline's extent along its major axis is the patch's width
    assert np.ptp(outlines[:20] @ R[:, 0]) == pytest.approx(2 * 0.3 * math.sqrt(-2.0 * math.log(0.05)), rel=0.02)


def test_localisation_figures_draw(square_run):
    from matplotlib.figure import Figure

    from turtlelab.plotting import plot_errors, plot_localisation, plot_nees

    trace, ekf = square_run
    figure = Figure()
    ax = plot_localisation(trace, ekf.history, figure.add_subplot(3, 2, 1))
    from matplotlib.patches import Ellipse

    n_ellipses = sum(type(p) is Ellipse for p in ax.patches)  # the posts are Circles, a subclass
    assert n_ellipses == pytest.approx(trace.duration_s / 2.0, abs=2)
    plot_errors(trace, ekf.history, [figure.add_subplot(3, 2, i) for i in (2, 4, 6)])
    nees_ax = plot_nees(trace, ekf.history, figure.add_subplot(3, 2, 3))
    assert len(nees_ax.lines) == 3


def test_rerun_with_the_same_noise_is_the_filter_bit_for_bit(square_run):
    trace, ekf = square_run
    assert len(ekf.inputs) == len(ekf.history)
    again = ekf.rerun()
    np.testing.assert_array_equal(again.history.x, ekf.history.x)
    np.testing.assert_array_equal(again.history.P, ekf.history.P)
    np.testing.assert_array_equal(again.history.n_landmarks, ekf.history.n_landmarks)


def test_rerun_with_other_noise_is_a_fresh_filter_on_the_same_run():
    # the oracle: the whole lap simulated again with the other noise (the robot steers by odometry)
    trace, ekf = run_square(seed=5, laps=1)
    tight = EkfNoise(range_sigma_m=0.003)
    _, direct = run_square(seed=5, laps=1, noise=tight)
    rerun = ekf.rerun(tight)
    np.testing.assert_allclose(rerun.history.x, direct.history.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(rerun.history.P, direct.history.P, rtol=0, atol=1e-15)
    assert not np.allclose(rerun.history.P, ekf.history.P)  # the noise mattered


def test_rerun_from_the_commands_is_a_command_filter_on_the_same_run():
    # the oracle: the lap simulated again with a filter that predicts from the commands
    trace, ekf = run_square(seed=5, laps=1)
    noise = EkfNoise.for_commands()
    direct_trace, direct = run_square(seed=5, laps=1, motion="command", noise=noise)
    np.testing.assert_array_equal(direct_trace.truth, trace.truth)  # the robot's run does not depend on its filter
    rerun = ekf.rerun(noise, motion="command")
    assert rerun.motion == "command"
    np.testing.assert_array_equal(rerun.history.x, direct.history.x)
    np.testing.assert_array_equal(rerun.history.P, direct.history.P)
    # and back: the odometry filter of the same run, bit for bit
    again = rerun.rerun(EkfNoise(), motion="odometry")
    np.testing.assert_array_equal(again.history.x, ekf.history.x)
    with pytest.raises(ConfigError, match="motion"):
        ekf.rerun(motion="wheels")


def test_ekf_tuning_figure_refreshes_in_place():
    from turtlelab.plotting import draw_ekf_tuning, new_figure

    trace, ekf = run_square(seed=5, laps=1)
    figure = new_figure((11, 4.6))
    refresh = draw_ekf_tuning((trace, ekf), figure)
    ax_path, ax_nees = figure.axes
    (estimate,) = [line for line in ax_path.lines if line.get_label() == "EKF estimate"]
    np.testing.assert_array_equal(estimate.get_xydata(), ekf.history.x[:, :2])
    before = ax_nees.get_title()
    other = ekf.rerun(EkfNoise(range_sigma_m=0.003))
    changed = refresh((trace, other))
    assert estimate in changed and ax_nees.title in changed
    np.testing.assert_array_equal(estimate.get_xydata(), other.history.x[:, :2])
    assert ax_nees.get_title() != before and "in the band" in before
    (outlines,) = [line for line in ax_path.lines if "ellipse" in line.get_label()]
    assert outlines in changed
    n_ellipses = int(np.isnan(outlines.get_xydata()[:, 0]).sum())  # one NaN row closes each outline
    assert n_ellipses == pytest.approx(trace.duration_s / 2.0, abs=2)  # replaced, not added to
