"""Everything that reads a scan, fed the LDS-02's: 240-260 beams a revolution from an angle_min of its own, 0.16-8 m, NaN.

Each component is checked against the geometry of the world the scan was cast in (noise
off, so the world is the oracle): the returns on the walls (lab 01), the closest point (the
report's offsets), the posts' range and bearing (the EKF's landmark measurement), the bay's
pose (the parkers' fix), the occupancy grid's hits and the scan-matching SLAM's poses.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from turtlelab.bay import locate_bay
from turtlelab.frames import robot_to_world, wrap_angle
from turtlelab.localisation import LandmarkMap, detect_landmarks
from turtlelab.localisation.models import landmark_measurement
from turtlelab.mapping import OccupancyGrid, ScanMatchingSlam
from turtlelab.mapping.quality import distance_to_world_m
from turtlelab.offsets import closest_point
from turtlelab.sim import SimNoise, SimRobot
from turtlelab.spec import LDS02
from turtlelab.world import load_world


def lds02_scan(world, start, noise=False, seed=0):
    """A revolution of the LDS-02 from ``start`` (its first complete one), with the pose it was cast from."""
    robot = SimRobot(world, start=start, noise=noise, seed=seed, lidar="lds02")
    robot.sleep(0.2)  # one revolution ends in every 1/6..1/5 s
    scan = robot.scan()
    assert 240 <= len(scan) <= 260 and scan.angle_min_rad > 0.0  # not the LDS-01's 360 from 0
    return scan, robot.true_pose()


def test_every_return_lands_on_a_wall_of_the_world():
    world = load_world("square")
    scan, pose = lds02_scan(world, (0.75, 0.75, 0.3))
    points_W = scan.points_world(pose)
    assert len(points_W) == int(scan.valid.sum()) > 200
    assert np.max(distance_to_world_m(points_W, world)) < 1e-9


def test_the_closest_point_is_the_nearest_surface_of_a_post(tmp_path):
    path = tmp_path / "post.toml"
    path.write_text('name = "post"\narena = [4.0, 4.0]\nstart = { x = 1.0, y = 2.0, heading_deg = 0 }\n[[circle]]\ncenter = [1.6, 2.2]\nradius = 0.05\n')
    world = load_world(str(path))
    start = (1.0, 2.0, 0.0)
    scan, pose = lds02_scan(world, start)
    found = closest_point(scan)  # seen from the axle, bearings in (-pi/2, pi/2)
    nearest_m = math.hypot(0.6, 0.2) - 0.05  # from the axle to the post's surface
    # the beams are 1.4 deg apart: the nearest sampled return is within a few mm of the nearest surface point
    assert found.distance_m == pytest.approx(nearest_m, abs=3e-3)
    assert found.bearing_rad == pytest.approx(math.atan2(0.2, 0.6), abs=math.radians(1.5))
    # the beam it names is the one that sees that point, at angle_min + beam * increment from the LiDAR
    sensor_point = found.point - np.asarray(scan.lidar_offset_R)
    assert math.atan2(sensor_point[1], sensor_point[0]) == pytest.approx(wrap_angle(scan.angles_rad[found.beam]), abs=1e-9)


@pytest.mark.parametrize("heading_rad", [0.0, math.atan2(-0.45, -0.45), 1.3])
def test_posts_are_found_at_the_range_and_bearing_the_ekf_predicts(heading_rad):
    world = load_world("square")
    landmarks = LandmarkMap.from_world(world)
    # heading 0: no post straddles the first beam; atan2(-.45, -.45): the post at (0.3, 0.3) lies straight ahead,
    # split between the last beams of the revolution and the first
    scan, pose = lds02_scan(world, (0.75, 0.75, heading_rad))
    detections = detect_landmarks(scan)
    expected = np.array([landmark_measurement(pose, p, scan.lidar_offset_R) for p in landmarks.positions_W])
    seen = expected[:, 0] < 2.5  # the posts within 2.5 m: a whole post returns at least two LDS-02 beams there
    assert len(detections) == int(seen.sum()), f"expected {int(seen.sum())} posts, found {len(detections)}"
    for z in detections.z:
        gap = np.hypot(expected[:, 0] - z[0], expected[:, 0] * np.abs(wrap_angle(expected[:, 1] - z[1])))
        j = int(np.argmin(gap))
        assert z[0] == pytest.approx(expected[j, 0], abs=0.01)
        assert wrap_angle(z[1] - expected[j, 1]) == pytest.approx(0.0, abs=0.01)


@pytest.mark.parametrize("start", [(2.25, 0.95, 0.0), (2.0, 1.2, -0.5)])
def test_the_bay_is_fixed_from_an_lds02_scan(start):
    world = load_world("parking")
    truth = world.bays["P"].pose
    scan, pose = lds02_scan(world, start)
    guess = truth + [0.06, -0.05, 0.1]  # the map off by 6 cm, 5 cm and 6 degrees
    fix = locate_bay(scan.points_world(pose), guess, world.bays["P"].size_m, gate_m=0.02)
    assert fix is not None
    np.testing.assert_allclose(fix.pose, truth, atol=3e-3)
    assert fix.rms_m < 1e-3


def test_the_occupancy_grid_marks_the_walls_and_clears_the_room():
    world = load_world("square")
    scan, pose = lds02_scan(world, (0.75, 0.75, 0.3))
    grid = OccupancyGrid.covering(world.bounds)
    stats = grid.update(scan, pose)
    assert stats.n_beams == int(scan.valid.sum())
    occupied_W = grid.cell_centers()[grid.occupied()]
    assert len(occupied_W) > 50
    # each occupied cell holds a return, so lies within half a cell diagonal of a surface
    assert np.max(distance_to_world_m(occupied_W, world)) <= grid.resolution_m * math.sqrt(0.5) + 1e-9
    # the cell of the LiDAR itself was crossed by beams: once per scan, towards free (l_free < 0)
    sensor_W = robot_to_world(np.asarray(scan.lidar_offset_R), pose)
    ix, iy = grid.cell_of(sensor_W[None, :])
    assert grid.log_odds[int(iy[0]), int(ix[0])] == pytest.approx(grid.sensor.l_free)


def test_scan_matching_slam_follows_the_truth_with_lds02_scans():
    world = load_world("square")
    robot = SimRobot(world, seed=3, lidar="lds02", noise=SimNoise(wheel_slip=0.15, gyro_bias_radps=0.01))
    slam = ScanMatchingSlam(OccupancyGrid.covering(world.bounds), lidar=LDS02)
    last = None
    odometry_error, slam_error = [], []
    for k in range(60):
        robot.drive(0.12, 0.35 if 20 <= k < 35 else 0.0)
        robot.sleep(0.1)
        scan = robot.scan()
        if scan.stamp_s == last:
            continue
        last = scan.stamp_s
        odometry = robot.odometry().pose
        pose = slam.update(scan, odometry)
        truth = robot.true_pose()
        odometry_error.append(math.hypot(*(odometry[:2] - truth[:2])))
        slam_error.append(math.hypot(*(pose[:2] - truth[:2])))
    assert len(slam.steps) >= 25  # one update per LDS-02 revolution, 5-6 a second
    assert max(slam_error) < 0.03 and slam_error[-1] < odometry_error[-1]


@pytest.mark.parametrize("method", ["report", "bay"])
def test_both_parkers_park_with_the_lds02(method):
    from turtlelab.sim.parking import run_parking

    trace, outcome, _ = run_parking(method, seed=1, lidar="lds02")
    assert outcome.success, outcome
    assert not [e for e in trace.events if e.kind == "collision"]


# ----- the noise model is the robot's LiDAR's --------------------------------------------------------
@pytest.mark.parametrize("lidar", ["lds01", "lds02"])
def test_the_parkers_the_docker_and_slam_take_the_robots_lidar(lidar):
    from turtlelab import run
    from turtlelab.docking import Docker, dock_step
    from turtlelab.parking import BayParker
    from turtlelab.spec import LIDARS

    world = load_world("parking")
    bay = world.bays["P"]
    spec = LIDARS[lidar]
    parker, docker = BayParker(bay.pose, bay.size_m), Docker(dock_step, bay.pose, bay.size_m)
    slam = ScanMatchingSlam(OccupancyGrid.covering(world.bounds))
    for controller, estimator in ((parker, None), (docker, None), (lambda obs: (0.0, 0.0), slam)):
        run(SimRobot(world, seed=0, lidar=lidar), controller, max_time_s=0.5, estimator=estimator)
    assert parker.lidar is spec and parker.fixes.lidar is spec  # the fixes' gate: 3 sigma of this LiDAR at the range
    assert docker.lidar is spec and slam.lidar is spec
    assert slam.steps  # SLAM matched scans of this robot


def test_a_lidar_given_wins_over_the_robots():
    from turtlelab import run
    from turtlelab.parking import BayParker
    from turtlelab.spec import LDS01

    world = load_world("parking")
    parker = BayParker(world.bays["P"].pose, world.bays["P"].size_m, lidar=LDS01)
    run(SimRobot(world, seed=0, lidar="lds02"), parker, max_time_s=0.3)
    assert parker.lidar is LDS01 and parker.fixes.lidar is LDS01
