"""Tests of turtlelab.mapping: grid updates on analytic scans, ICP against a known transform,
the map file round trip, SLAM against odometry on a seeded run, and bad inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest

import turtlelab
from turtlelab import ConfigError, Scan, compose
from turtlelab.mapping import (
    LineTarget,
    OccupancyGrid,
    ScanMatchingSlam,
    SensorModel,
    icp,
    load_map,
    map_quality,
    odometry_map,
    save_map,
    traverse_cells,
)
from turtlelab.sim import SimNoise


def scan_of(ranges_m, n=None, offset=(0.0, 0.0)):
    ranges = np.asarray(ranges_m, dtype=float)
    return Scan(ranges, 0.0, 2 * math.pi / ranges.size, 0.12, 3.5, 0.0, offset)


# ----- exact traversal ---------------------------------------------------------------------------
def _segment_meets_cell(s, e, ix, iy, eps=1e-9):
    """Liang-Barsky: does the segment s-e meet the unit square [ix, ix+1] x [iy, iy+1]?"""
    t0, t1 = 0.0, 1.0
    d = e - s
    for p, q in ((-d[0], s[0] - ix), (d[0], ix + 1 - s[0]), (-d[1], s[1] - iy), (d[1], iy + 1 - s[1])):
        if abs(p) < 1e-15:
            if q < -eps:
                return False
        else:
            t = q / p
            if p < 0:
                t0 = max(t0, t)
            else:
                t1 = min(t1, t)
    return t0 <= t1 + eps


def test_traversal_visits_exactly_the_cells_a_segment_meets():
    rng = np.random.default_rng(0)
    start = rng.uniform(-5, 5, size=(200, 2))
    end = rng.uniform(-5, 5, size=(200, 2))
    beam, ix, iy = traverse_cells(start, end)
    for b in range(200):
        cx, cy = ix[beam == b], iy[beam == b]
        s, e = start[b], end[b]
        # as many cells as grid lines crossed, plus one
        expected = abs(math.floor(e[0]) - math.floor(s[0])) + abs(math.floor(e[1]) - math.floor(s[1])) + 1
        assert cx.size == expected
        assert (cx[0], cy[0]) == (math.floor(s[0]), math.floor(s[1]))
        assert (cx[-1], cy[-1]) == (math.floor(e[0]), math.floor(e[1]))
        # 4-connected, and every cell really meets the segment (the analytic oracle)
        assert np.all(np.abs(np.diff(cx)) + np.abs(np.diff(cy)) == 1)
        assert all(_segment_meets_cell(s, e, x, y) for x, y in zip(cx, cy))


# ----- the grid update -----------------------------------------------------------------------------
def test_axis_beams_clear_the_cells_they_cross_and_mark_the_return():
    grid = OccupancyGrid((40, 40), 0.05, (-1.0, -1.0))
    # the sensor at the centre of cell (20, 20); beams at 0, 90, 180, 270 degrees return at 0.7 m
    stats = grid.update(scan_of([0.7, 0.7, 0.7, 0.7]), (0.025, 0.025, 0.0))
    s = grid.sensor
    assert stats.n_beams == 4 and stats.n_occupied == 4 and stats.n_outside == 0
    # along +x: the return at x = 0.725 lies in cell 34; cells 20..33 were crossed
    assert np.allclose(grid.log_odds[20, 20:34], s.l_free)
    assert grid.log_odds[20, 34] == pytest.approx(s.l_occ)
    assert grid.log_odds[20, 35] == 0.0  # beyond the return: unknown
    # along -x (x = -0.675, cell 6), +y (cell 34), -y (cell 6)
    assert np.allclose(grid.log_odds[20, 7:20], s.l_free) and grid.log_odds[20, 6] == pytest.approx(s.l_occ)
    assert np.allclose(grid.log_odds[21:34, 20], s.l_free) and grid.log_odds[34, 20] == pytest.approx(s.l_occ)
    assert np.allclose(grid.log_odds[7:20, 20], s.l_free) and grid.log_odds[6, 20] == pytest.approx(s.l_occ)
    # each cell once per scan, though all four beams start in cell (20, 20); nothing else touched
    assert stats.n_free == 4 * 13 + 1
    assert np.count_nonzero(grid.log_odds) == stats.n_free + stats.n_occupied


def test_the_sensor_offset_moves_the_beams():
    grid = OccupancyGrid((40, 40), 0.05, (-1.0, -1.0))
    # the Burger's LiDAR 32 mm behind the axle; robot at x = 0.032 so the sensor is at 0
    grid.update(scan_of([0.7], offset=(-0.032, 0.0)), (0.057, 0.025, 0.0))
    assert grid.log_odds[20, 34] > 0  # sensor at x = 0.025, return at x = 0.725 in the world
    assert grid.occupied(0.6).sum() == 1


def test_invalid_beams_are_skipped():
    grid = OccupancyGrid((40, 40), 0.05, (-1.0, -1.0))
    stats = grid.update(scan_of([0.0, np.nan, np.inf, 5.0]), (0.0, 0.0, 0.0))
    assert stats.n_beams == 0 and not grid.log_odds.any()


def test_log_odds_stay_inside_their_bounds():
    sensor = SensorModel()
    grid = OccupancyGrid((40, 40), 0.05, (-1.0, -1.0), sensor)
    for _ in range(30):
        grid.update(scan_of(np.full(90, 0.6)), (0.0, 0.0, 0.0))
    assert grid.log_odds.max() == pytest.approx(sensor.l_max)
    assert grid.log_odds.min() == pytest.approx(sensor.l_min)
    assert grid.probability.max() == pytest.approx(0.97)
    assert grid.probability.min() == pytest.approx(0.12)


# ----- ICP -------------------------------------------------------------------------------------------
def _room_points(step_m=0.01):
    """Points on the walls of a 3 x 2 m room with a 0.4 m post-box inside."""
    t = np.arange(0.0, 1.0, step_m / 3.0)
    walls = [((0, 0), (3, 0)), ((3, 0), (3, 2)), ((3, 2), (0, 2)), ((0, 2), (0, 0)), ((1.0, 0.8), (1.4, 0.8)), ((1.4, 0.8), (1.4, 1.2))]
    return np.concatenate([np.outer(1 - t, a) + np.outer(t, b) for a, b in walls])


def test_icp_recovers_a_known_transform():
    target_W = _room_points()
    pose_WR = np.array([1.7, 0.6, 0.4])
    # the scan: other points on the same walls, seen from pose_WR (in the robot frame)
    scan_W = _room_points(step_m=0.037)[::2]
    scan_R = turtlelab.world_to_robot(scan_W, pose_WR)
    initial = compose(pose_WR, (0.06, -0.05, 0.08))
    result = icp(scan_R, LineTarget(target_W), initial, max_iterations=50)
    assert result.converged
    assert np.allclose(result.pose_WR[:2], pose_WR[:2], atol=2e-3)
    assert result.pose_WR[2] == pytest.approx(pose_WR[2], abs=2e-3)
    assert result.rms_m < 2e-3


def test_icp_prior_holds_the_direction_the_scan_cannot():
    # a corridor: two long parallel walls pin y and theta but not x
    t = np.linspace(0, 1, 400)
    target = np.concatenate([np.column_stack([6 * t, np.zeros_like(t)]), np.column_stack([6 * t, np.ones_like(t)])])
    scan_R = turtlelab.world_to_robot(target[::3] + (0.0, 0.0), (3.0, 0.4, 0.0))[40:-40]
    prior = np.array([3.1, 0.45, 0.02])
    # each point and the prior known to 1 cm (1 rad / 100): the many points outvote the prior
    sigma = np.full(len(scan_R), 0.01)
    result = icp(scan_R, LineTarget(target), prior, sigma_m=sigma, prior_information=np.diag([1e4, 1e4, 1e4]))
    assert result.pose_WR[0] == pytest.approx(3.1, abs=1e-3)  # x stays at the prior
    assert result.pose_WR[1] == pytest.approx(0.4, abs=2e-3)  # y and theta come from the walls
    assert result.pose_WR[2] == pytest.approx(0.0, abs=2e-3)


# ----- map files ----------------------------------------------------------------------------------------
def test_map_round_trip_keeps_every_cell_class_and_the_geometry(tmp_path):
    rng = np.random.default_rng(1)
    grid = OccupancyGrid((23, 37), 0.05, (-1.25, 0.5))
    grid.log_odds[:] = rng.choice([-2.0, 0.0, 0.3, 3.0], size=grid.shape)
    path = save_map(grid, tmp_path / "room.yaml")
    loaded = load_map(path)
    assert loaded.shape == grid.shape
    assert loaded.resolution_m == grid.resolution_m
    assert np.allclose(loaded.origin_m, grid.origin_m)
    assert np.array_equal(loaded.occupied(), grid.occupied())
    assert np.array_equal(loaded.free(), grid.free())
    unknown = ~grid.occupied() & ~grid.free()
    assert np.array_equal(~loaded.occupied() & ~loaded.free(), unknown)
    # the image is what map_saver writes: row 0 at the top, 0 / 254 / 205
    raw = (tmp_path / "room.pgm").read_bytes()
    pixels = np.frombuffer(raw[-grid.log_odds.size :], np.uint8).reshape(grid.shape)
    assert set(np.unique(pixels)) <= {0, 205, 254}
    assert np.array_equal(pixels[::-1] == 0, grid.occupied())


def test_load_map_reads_a_hand_written_ros_map(tmp_path):
    # a 2 x 3 ASCII PGM as another tool might write it, negate = 0
    (tmp_path / "m.pgm").write_text("P2\n# made by hand\n3 2\n255\n0 254 205\n254 254 0\n")
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.1\norigin: [1.0, 2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    grid = load_map(tmp_path / "m.yaml")
    # image row 0 is the top (iy = 1)
    assert grid.occupied().tolist() == [[False, False, True], [True, False, False]]
    assert grid.free().tolist() == [[True, True, False], [False, True, False]]
    assert grid.extent_m == pytest.approx((1.0, 1.3, 2.0, 2.2))


# ----- SLAM -----------------------------------------------------------------------------------------------
WAYPOINTS = [(0.8, 0.55), (1.5, 0.55), (2.25, 0.5), (2.2, 0.95)]


def test_slam_beats_odometry_on_a_seeded_run():
    noise = SimNoise(wheel_radius_error=0.01, half_track_error=0.02, gyro_bias_radps=0.005)
    robot = turtlelab.connect(world="parking", seed=1, noise=noise)
    slam = ScanMatchingSlam(OccupancyGrid.covering(robot.world.bounds))
    follower = turtlelab.WaypointFollower(WAYPOINTS, turtlelab.Gains(tolerance_m=0.06), pause_s=0.0, keep_scans=False, pose_of=slam)
    trace = turtlelab.run(robot, follower, max_time_s=30)
    assert not trace.collided and follower.all_reached
    odometry = odometry_map(slam.steps, OccupancyGrid.covering(robot.world.bounds))
    truth = {round(t, 6): p for t, p in zip(trace.t_s, trace.truth)}
    slam_error = [np.hypot(*(s.pose[:2] - truth[round(s.stamp_s, 6)][:2])) for s in slam.steps]
    odometry_error = [np.hypot(*(s.odometry_pose[:2] - truth[round(s.stamp_s, 6)][:2])) for s in slam.steps]
    assert max(slam_error) < 0.04 < 0.06 < max(odometry_error)
    q_slam, q_odometry = map_quality(slam.grid, robot.world), map_quality(odometry.grid, robot.world)
    assert q_slam.found_share > q_odometry.found_share
    assert q_slam.false_share < q_odometry.false_share


def test_a_standing_robot_does_not_drift():
    robot = turtlelab.connect(world="parking", seed=3)
    slam = ScanMatchingSlam(OccupancyGrid.covering(robot.world.bounds))
    with robot:
        for _ in range(20):
            robot.sleep(0.2)
            pose = slam.update(robot.scan(), robot.odometry().pose)
    assert np.hypot(*(pose[:2] - robot.true_pose()[:2])) < 0.01
    assert abs(pose[2] - robot.true_pose()[2]) < 0.01
    assert sum(s.inserted for s in slam.steps) == 1  # standing still: only the first scan is mapped


def test_map_quality_of_a_perfect_map():
    robot = turtlelab.connect(world="parking", noise=False)
    grid = OccupancyGrid.covering(robot.world.bounds)
    with robot:
        for heading in np.linspace(0, 2 * np.pi, 8, endpoint=False):
            robot.place((0.5, 0.8, heading))
            grid.update(robot.scan(), robot.true_pose())
    quality = map_quality(grid, robot.world)
    assert quality.false_share == 0.0
    assert 0.3 < quality.found_share < 1.0  # one view point: the box hides part of the walls


# ----- bad inputs --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: OccupancyGrid((0, 10)), "shape"),
        (lambda: OccupancyGrid((10, 10), resolution_m=-0.1), "resolution_m"),
        (lambda: OccupancyGrid((10, 10), origin_m=(0, np.nan)), "origin_m"),
        (lambda: OccupancyGrid.covering((1, 1, 0, 2)), "bounds_m"),
        (lambda: OccupancyGrid.covering((0, 0, 1, 1), margin_m="wide"), "margin_m must be a finite number, got 'wide'"),
        (lambda: OccupancyGrid.covering((0, 0, 1, 1), margin_m=-0.1), "margin_m must be >= 0, got -0.1"),
        (lambda: SensorModel(p_hit=0.4), "p_hit"),
        (lambda: SensorModel(p_min=0.6), "p_min"),
        (lambda: OccupancyGrid((10, 10)).update([1, 2, 3], (0, 0, 0)), "scan"),
        (lambda: OccupancyGrid((10, 10)).update(scan_of([1.0]), (0, 0)), "pose_WR"),
        (lambda: OccupancyGrid((10, 10)).occupied(1.5), "threshold"),
        (lambda: icp(np.zeros((5, 3)), LineTarget(_room_points()), (0, 0, 0)), "points_R"),
        (lambda: icp(np.zeros((5, 2)), LineTarget(_room_points()), (0, 0, 0), max_distance_m=0), "max_distance_m"),
        (lambda: icp(np.zeros((5, 2)), LineTarget(_room_points()), (0, 0, 0), sigma_m=np.ones(4)), "sigma_m"),
        (lambda: icp(np.zeros((5, 2)), LineTarget(_room_points()), (0, 0, 0), prior_information=-np.eye(3)), "prior_information"),
        (lambda: LineTarget(np.zeros((2, 2))), "points_W"),
        (lambda: ScanMatchingSlam("grid"), "grid"),
        (lambda: ScanMatchingSlam(OccupancyGrid((10, 10)), min_matches=1), "min_matches must be an integer >= 3, got 1"),
        (lambda: ScanMatchingSlam(OccupancyGrid((10, 10)), min_matches=True), "min_matches must be an integer >= 3, got True"),
        (lambda: ScanMatchingSlam(OccupancyGrid((10, 10)), normal_neighbours=2.5), "normal_neighbours must be an integer >= 3, got 2.5"),
        (lambda: LineTarget(_room_points(), k=2), "k must be an integer >= 3, got 2"),
        (lambda: icp(np.zeros((5, 2)), LineTarget(_room_points()), (0, 0, 0), max_iterations=0), "max_iterations must be an integer >= 1, got 0"),
        (lambda: icp(np.full((5, 2), np.nan), LineTarget(_room_points()), (0, 0, 0)), r"points_R must hold finite \[x, y\] points only, got 5 row"),
        (lambda: OccupancyGrid((10, 10)).free(0.0), r"threshold must lie in \(0, 1\), got 0.0"),
        (lambda: save_map(OccupancyGrid((10, 10)), "m.yaml", occupied_thresh=1.0), r"occupied_thresh must lie in \(0, 1\), got 1.0"),
        (lambda: ScanMatchingSlam(OccupancyGrid((10, 10)), insert_distance_m=-1), "insert_distance_m"),
        (lambda: map_quality(OccupancyGrid((10, 10)), object()), "world"),
    ],
)
def test_bad_inputs_name_the_argument(make, match):
    with pytest.raises(ConfigError, match=match):
        make()


def test_bad_map_files_say_what_is_wrong(tmp_path):
    grid = OccupancyGrid((4, 4))
    with pytest.raises(ConfigError, match="yaml_path"):
        save_map(grid, tmp_path / "m.png")
    with pytest.raises(ConfigError, match="free_thresh"):
        save_map(grid, tmp_path / "m.yaml", free_thresh=0.7)
    with pytest.raises(ConfigError, match="no map file"):
        load_map(tmp_path / "missing.yaml")
    (tmp_path / "a.yaml").write_text("image: a.pgm\nresolution: 0.1\norigin: [0, 0, 0.5]\n")
    with pytest.raises(ConfigError, match="yaw"):
        load_map(tmp_path / "a.yaml")
    (tmp_path / "b.yaml").write_text("image: b.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nmode: raw\n")
    with pytest.raises(ConfigError, match="mode"):
        load_map(tmp_path / "b.yaml")
    (tmp_path / "c.yaml").write_text("image: nowhere.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n")
    with pytest.raises(ConfigError, match="not found"):
        load_map(tmp_path / "c.yaml")
    (tmp_path / "d.pgm").write_bytes(b"P6\n1 1\n255\n\x00\x00\x00")
    (tmp_path / "d.yaml").write_text("image: d.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n")
    with pytest.raises(ConfigError, match="not a PGM"):
        load_map(tmp_path / "d.yaml")


def test_import_turtlelab_mapping_stays_light():
    import subprocess
    import sys

    code = "import sys, turtlelab.mapping; print(sorted(m for m in ('yaml', 'roslibpy', 'ipywidgets', 'turtlelab.sim') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]"
