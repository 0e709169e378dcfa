"""The report's closest point, search box and offsets, on hand-placed obstacles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from turtlelab.errors import ConfigError
from turtlelab import Scan, SearchBox, closest_point, scan_offset
from turtlelab.shapes import Circle
from turtlelab.sim import SimRobot
from turtlelab.world import World
from turtlelab.footprint import footprint_clearance_m
from turtlelab.shapes import Wall
from turtlelab.spec import BURGER


def scan_with_posts(*posts, radius=0.02, heading=0.0):
    """An exact scan (no noise) from the origin facing ``heading``, with posts at robot-frame points."""
    c, s = math.cos(heading), math.sin(heading)
    circles = tuple(Circle((c * x - s * y, s * x + c * y), radius) for x, y in posts)
    robot = SimRobot(World("posts", circles=circles), start=(0.0, 0.0, heading), noise=False, seed=0)
    return robot.scan()


def synthetic_scan(ranges, angle_min=0.0, offset=(0.0, 0.0)):
    ranges = np.asarray(ranges, dtype=float)
    return Scan(ranges, angle_min, 2 * math.pi / len(ranges), 0.12, 3.5, 0.0, offset)


def test_closest_point_matches_the_nearest_post_surface():
    # a post 0.3 m ahead and another 0.5 m to the left: the nearest return is the first post's face
    scan = scan_with_posts((0.3, 0.0), (0.0, 0.5))
    cp = closest_point(scan)
    assert cp is not None
    # analytic: the LiDAR sits 32 mm behind the axle, the post's face is at x = 0.3 - r from the axle
    assert cp.distance_m == pytest.approx(0.3 - 0.02, abs=1e-3)
    assert cp.point[1] == pytest.approx(0.0, abs=1e-3)


def test_closest_point_skips_invalid_readings_of_every_kind():
    ranges = np.full(360, 2.0)
    ranges[10] = 0.0  # LDS-01 invalid
    ranges[11] = np.nan  # LDS-02 invalid
    ranges[12] = np.inf  # Gazebo: no return
    ranges[13] = 0.05  # below range_min
    ranges[14] = 0.8  # the true nearest
    cp = closest_point(synthetic_scan(ranges))
    assert cp.beam == 14
    assert cp.distance_m == pytest.approx(0.8)


def test_field_of_view_excludes_points_behind_and_on_its_edges():
    # only points behind the robot and exactly abeam: nothing in the open half-plane ahead
    scan = scan_with_posts((-0.4, 0.0), (-0.3, 0.3), (-0.3, -0.3))
    assert closest_point(scan) is None
    # the report's own window (-pi, 0) in the sensor frame sees the right-hand posts only
    cp = closest_point(scan, (-math.pi, 0.0), frame="sensor")
    assert cp is not None and cp.point[1] < 0


def test_lidar_offset_decides_what_is_in_front():
    # a return 1 cm in front of the axle, 0.3 m to the left: ahead of the robot,
    # but 4.2 cm ahead of the LiDAR too; one 1 cm behind the axle is ahead of the LiDAR only
    angles = np.deg2rad(np.arange(360))
    for x_R, ahead in ((0.01, True), (-0.01, False)):
        x_S, y_S = x_R - BURGER.lidar_offset_R[0], 0.3
        ranges = np.zeros(360)
        beam = int(round(math.degrees(math.atan2(y_S, x_S)))) % 360
        ranges[beam] = math.hypot(x_S, y_S)
        scan = synthetic_scan(ranges, offset=BURGER.lidar_offset_R)
        x_exact = ranges[beam] * math.cos(angles[beam]) + BURGER.lidar_offset_R[0]
        assert (x_exact > 0) == ahead
        assert (closest_point(scan) is not None) == ahead
        assert closest_point(scan, frame="sensor") is not None


def test_search_box_contains_is_strict_and_in_front():
    box = SearchBox(0.3, 0.2)
    points = np.array([[0.1, 0.0], [0.29, 0.19], [0.31, 0.0], [0.1, 0.21], [-0.05, 0.0], [0.0, 0.0], [0.1, -0.19]])
    assert box.contains(points).tolist() == [True, True, False, False, False, False, True]


@pytest.mark.parametrize(
    "post, parking, expected",
    [
        ((0.2, 0.08), False, -0.15),  # left: shift right
        ((0.2, -0.08), False, +0.15),  # right: shift left
        ((0.2, 0.08), True, -0.08),  # parking mode: the smaller constant
        ((0.2, -0.08), True, +0.08),
        ((0.45, 0.05), False, 0.0),  # beyond th.x
        ((0.2, 0.35), False, 0.0),  # beyond th.y
        ((-0.2, 0.05), False, 0.0),  # behind
    ],
)
def test_constant_offset_on_hand_placed_posts(post, parking, expected):
    box = SearchBox(0.3, 0.2)
    result = scan_offset(scan_with_posts(post), box, parking_mode=parking)
    assert result.offset_m == pytest.approx(expected)
    assert result.in_box == (expected != 0.0)


@pytest.mark.parametrize("heading", [0.0, 1.0, -2.5])
@pytest.mark.parametrize("side", [+1, -1])
def test_proportional_offset_is_the_reports_formula(heading, side):
    box = SearchBox(0.3, 0.2)
    radius = 0.02
    post = (0.22, side * 0.09)
    result = scan_offset(scan_with_posts(post, radius=radius, heading=heading), box, rule="proportional")
    c_y = result.closest.point[1]
    # the report: const = -(th.y - min.y) on the left, +(th.y + min.y) on the right
    report = -(box.th_y_m - c_y) if c_y > 0 else +(box.th_y_m + c_y)
    assert result.offset_m == pytest.approx(report)
    assert np.sign(result.offset_m) == -side
    parked = scan_offset(scan_with_posts(post, radius=radius, heading=heading), box, rule="proportional", parking_mode=True)
    assert parked.offset_m == pytest.approx(report / 2)


def test_closest_point_in_fov_outside_the_box_hides_an_obstacle_in_it():
    # the report's quirk: a wall close beside the robot is the closest point of the field of
    # view, so an obstacle farther ahead inside the box gives no offset
    world = World("quirk", walls=(Wall((-1.0, -0.15), (1.0, -0.15)),), circles=(Circle((0.28, 0.1), 0.02),))
    scan = SimRobot(world, start=(0.0, 0.0, 0.0), noise=False, seed=0).scan()
    result = scan_offset(scan, SearchBox(0.3, 0.12))
    assert result.closest.point[1] == pytest.approx(-0.15, abs=2e-3)
    assert not result.in_box and result.offset_m == 0.0


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"rule": "linear"}, "offset rule 'linear'"),
        ({"driving_m": -0.1}, "driving_m"),
        ({"fov_rad": (1.0, -1.0)}, "fov_rad"),
    ],
)
def test_bad_offset_arguments_name_themselves(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        scan_offset(scan_with_posts((0.2, 0.0)), **kwargs)


def test_bad_box_and_frame():
    with pytest.raises(ConfigError, match="th_y_m"):
        SearchBox(0.3, 0.0)
    with pytest.raises(ConfigError, match="frame 'lidar'"):
        closest_point(scan_with_posts((0.2, 0.0)), frame="lidar")


# ----- footprint clearance -----------------------------------------------------------------------
def brute_force_clearance(world, pose, spec=BURGER, n=400):
    """Oracle: sample the footprint outline and every shape densely, take the smallest distance."""
    from turtlelab.frames import robot_to_world

    corners = robot_to_world(spec.footprint, pose)
    t = np.linspace(0, 1, n)[:, None]
    outline = np.concatenate([a + t * (b - a) for a, b in zip(corners, np.roll(corners, -1, axis=0))])
    samples = [a + t * (b - a) for a, b in world.segments]
    for cx, cy, r in world.circle_array:
        phi = np.linspace(0, 2 * np.pi, 4 * n)
        samples.append(np.column_stack([cx + r * np.cos(phi), cy + r * np.sin(phi)]))
    shapes = np.concatenate(samples)
    return float(np.min(np.hypot(*(outline[:, None, :] - shapes[None]).T)))


@pytest.mark.parametrize("seed", range(6))
def test_footprint_clearance_against_dense_sampling(seed):
    rng = np.random.default_rng(seed)
    world = World(
        "random",
        walls=tuple(Wall(tuple(rng.uniform(-0.6, 0.6, 2)), tuple(rng.uniform(-0.6, 0.6, 2))) for _ in range(3)),
        circles=(Circle(tuple(rng.uniform(-0.5, 0.5, 2)), 0.04),),
    )
    pose = (rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-np.pi, np.pi))
    exact = footprint_clearance_m(world, pose, BURGER)
    oracle = brute_force_clearance(world, pose)
    # sampling at 400 points per edge overestimates by at most a fraction of a millimetre
    assert exact == pytest.approx(oracle, abs=1.5e-3) or (exact == 0.0 and oracle < 2e-3)


def test_footprint_clearance_analytic_cases():
    # a wall 0.2 m ahead of the axle: the footprint's front edge is at x = 0.041
    wall = World("wall", walls=(Wall((0.2, -1.0), (0.2, 1.0)),))
    assert footprint_clearance_m(wall, (0.0, 0.0, 0.0), BURGER) == pytest.approx(0.2 - 0.041)
    # facing away, the rear edge at x = -0.105 faces it
    assert footprint_clearance_m(wall, (0.0, 0.0, math.pi), BURGER) == pytest.approx(0.2 - 0.105)
    # a post diagonally off the front-left corner (0.041, 0.105)
    post = World("post", circles=(Circle((0.041 + 0.03, 0.105 + 0.04), 0.01),))
    assert footprint_clearance_m(post, (0.0, 0.0, 0.0), BURGER) == pytest.approx(0.05 - 0.01)
    # touching: 0
    touching = World("touch", walls=(Wall((0.0, -1.0), (0.0, 1.0)),))
    assert footprint_clearance_m(touching, (0.0, 0.0, 0.0), BURGER) == 0.0


def test_valid_is_the_range_window_and_a_fresh_mask_each_time():
    ranges = np.array([0.0, np.nan, np.inf, -np.inf, 0.05, 0.12, 1.0, 3.5, 3.6])
    scan = synthetic_scan(ranges)
    expected = [False, False, False, False, False, True, True, True, False]
    mask = scan.valid
    assert mask.tolist() == expected
    mask[:] = True  # the caller's own copy: the scan is not changed
    assert scan.valid.tolist() == expected and len(scan.points_sensor()) == 3


def test_closest_point_is_the_brute_force_nearest_in_the_field_of_view():
    rng = np.random.default_rng(7)
    for trial in range(200):
        ranges = rng.choice([0.0, np.nan, 0.5, 1.0, 2.0, 3.0], 36) if trial % 4 == 0 else rng.uniform(0.0, 4.0, 36)
        scan = synthetic_scan(ranges, angle_min=rng.uniform(-np.pi, np.pi), offset=(-0.032, 0.01))
        fov = tuple(sorted(rng.uniform(-np.pi, np.pi, 2)))
        for frame, points in (("robot", scan.points_robot()), ("sensor", scan.points_sensor())):
            beams = [i for i in range(36) if scan.valid[i]]
            seen = [(float(np.hypot(x, y)), k) for k, (x, y) in enumerate(points.tolist()) if fov[0] < np.arctan2(y, x) < fov[1]]
            cp = closest_point(scan, fov, frame=frame)
            if not seen:
                assert cp is None
                continue
            distance, k = min(seen)  # the first of equal distances, as argmin takes
            assert (cp.beam, cp.distance_m) == (beams[k], distance)
            assert cp.point.tolist() == points[k].tolist()
    assert closest_point(synthetic_scan(np.zeros(36))) is None  # no valid beam at all
