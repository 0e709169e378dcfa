"""Lab 07's exercises in detail: 7.1 against the package's grid update, 7.2 against map_quality, the words of a wrong map."""

import math

import numpy as np
import pytest

from turtlelab import BURGER, load_world
from turtlelab.exercises import exercise
from turtlelab.exercises.lab07 import found_share, update_beam
from turtlelab.frames import robot_to_world
from turtlelab.mapping import OccupancyGrid, map_quality

RNG = np.random.default_rng(3)
BEAMS = [(tuple(RNG.uniform([-0.6, -0.6, -math.pi], [0.6, 0.6, math.pi])), RNG.uniform(-math.pi, math.pi), RNG.uniform(0.12, 2.0)) for _ in range(25)]


@pytest.mark.parametrize(("pose_WR", "bearing_rad", "range_m"), BEAMS)
def test_7_1_agrees_with_the_packages_grid_on_a_single_valid_beam(pose_WR, bearing_rad, range_m):
    """The oracle: OccupancyGrid.update_points with one beam from the LiDAR to its return."""
    grid = OccupancyGrid((48, 48), 0.05, (-1.2, -1.2))
    grid.log_odds = np.random.default_rng(1).uniform(-2.5, 3.0, grid.shape)  # some cells beyond the clip bounds' reach
    sensor_W = robot_to_world(np.asarray(BURGER.lidar_offset_R), pose_WR)
    angle = pose_WR[2] + bearing_rad
    hit_W = sensor_W + range_m * np.array([math.cos(angle), math.sin(angle)])
    expected = grid.copy()
    expected.update_points(sensor_W, hit_W[None])
    got = update_beam(grid, pose_WR, bearing_rad, range_m)
    assert np.allclose(got, expected.log_odds, atol=1e-12)
    assert not np.shares_memory(got, grid.log_odds)


def test_7_1_a_wrong_map_is_told_by_its_cells():
    def hit_two_cells_short(grid, pose_WR, bearing_rad, range_m):
        return update_beam(grid, pose_WR, bearing_rad, range_m - 2 * grid.resolution_m)

    text = exercise("7.1").evaluate(hit_two_cells_short).text
    assert "input:    grid=OccupancyGrid(48x48 cells of 0.05 m, origin [-1.2, -1.2]), pose_WR=(0.01, 0, 0), bearing_rad=0, range_m=0.5" in text
    assert "expected: 10 cells lowered, 1 raised: (iy=23, ix=33) to 0.847" in text
    assert "got:      8 cells lowered, 1 raised: (iy=23, ix=31) to 0.847; first wrong cell (iy=23, ix=31): 0.847 instead of -0.405" in text


def test_7_1_a_function_that_writes_into_the_grid_is_told_so():
    def in_place(grid, pose_WR, bearing_rad, range_m):
        grid.log_odds[0, 0] = 1.0
        return grid.log_odds

    report = exercise("7.1").evaluate(in_place)
    assert not report.passed and "assignment destination is read-only" in report.text


@pytest.mark.parametrize("world_name", ["parking", "square"])
def test_7_2_agrees_with_map_quality(world_name):
    world = load_world(world_name)
    grid = OccupancyGrid.covering(world.bounds, resolution_m=0.04)
    grid.log_odds = np.random.default_rng(5).normal(-1.0, 2.0, grid.shape)
    assert found_share(grid, world) == pytest.approx(map_quality(grid, world).found_share, abs=1e-12)
    for case in exercise("7.2").cases:
        expected = map_quality(*case.args).found_share
        assert found_share(*case.args) == pytest.approx(expected, abs=1e-12, nan_ok=True), case.label
