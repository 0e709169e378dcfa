"""Parking: the bay finder, the planner, both methods on the report's scenario, and the sweep."""

from __future__ import annotations

import math

import numpy as np
import pytest

from turtlelab.bay import locate_bay
from turtlelab.errors import ConfigError
from turtlelab.gridplan import ClearanceGrid, NoPathError, plan_path
from turtlelab.parking import BayParker, ReportParker, path_divergence_m, report_path
from turtlelab.sim import SimRobot
from turtlelab.world import load_world
from turtlelab.sim.parking import HEADING_TOL_RAD, footprint_in_bay, perturbed_world, run_parking, sweep
from turtlelab.spec import BURGER


@pytest.fixture(scope="module")
def world():
    return load_world("parking")


# ----- pieces ------------------------------------------------------------------------------------
def test_footprint_in_bay_analytic(world):
    bay = world.bays["P"]
    assert footprint_in_bay(bay, bay.pose)
    # 4.5 cm of room on each side: 4 cm sideways fits, 5 cm does not
    assert footprint_in_bay(bay, bay.pose + [0.0, 0.04, 0.0])
    assert not footprint_in_bay(bay, bay.pose + [0.0, 0.05, 0.0])
    # the rear edge is 0.105 m behind the axle: 4 cm back fits, 5 cm does not
    assert footprint_in_bay(bay, bay.pose + [-0.04, 0.0, 0.0])
    assert not footprint_in_bay(bay, bay.pose + [-0.05, 0.0, 0.0])


@pytest.mark.parametrize("start", [(2.25, 0.95, 0.0), (2.0, 1.2, -0.5), (2.1, 0.7, 0.6)])
def test_locate_bay_recovers_a_moved_bay_from_an_exact_scan(world, start):
    truth = world.bays["P"].pose
    robot = SimRobot(world, start=start, noise=False, seed=0)
    points = robot.scan().points_world(robot.true_pose())
    guess = truth + [0.06, -0.05, 0.1]  # the map is off by 6 cm, 5 cm and 6 degrees
    fix = locate_bay(points, guess, world.bays["P"].size_m, gate_m=0.02)
    assert fix is not None
    np.testing.assert_allclose(fix.pose, truth, atol=2e-3)
    assert fix.rms_m < 1e-3


def test_locate_bay_refuses_a_scan_without_the_bay(world):
    robot = SimRobot(world, start=(0.5, 0.5, math.pi), noise=False, seed=0)  # facing away, bay far
    points = robot.scan().points_world(robot.true_pose())
    far_points = points[np.hypot(*(points - world.bays["P"].center_W).T) > 0.5]
    assert locate_bay(far_points, world.bays["P"].pose, world.bays["P"].size_m) is None


def test_plan_path_keeps_the_clearance_it_promises(world):
    # obstacles: dense samples of the world's edges and circles
    t = np.linspace(0, 1, 60)[:, None]
    points = np.concatenate([a + t * (b - a) for a, b in world.segments])
    cx, cy, r = world.circle_array[0]
    phi = np.linspace(0, 2 * np.pi, 60)
    points = np.concatenate([points, np.column_stack([cx + r * np.cos(phi), cy + r * np.sin(phi)])])
    grid = ClearanceGrid.from_points(points, (-0.1, -0.1, 3.1, 1.7), 0.025)
    required = 0.18
    path = plan_path(grid, (0.3, 0.3), (2.2, 0.95), required)
    np.testing.assert_allclose(path[0], (0.3, 0.3))
    np.testing.assert_allclose(path[-1], (2.2, 0.95))
    # oracle: brute-force distance from points along the path to every obstacle point
    samples = np.concatenate([a + np.linspace(0, 1, 200)[:, None] * (b - a) for a, b in zip(path[:-1], path[1:])])
    gap = np.min(np.hypot(*(samples[:, None, :] - points[None]).T), axis=1)
    # the grid rounds positions to half a cell diagonal
    assert gap.min() >= required - 0.5 * math.sqrt(2) * 0.025
    # shorter than going around the outside, longer than the straight line
    assert np.hypot(*(path[-1] - path[0])) <= np.sum(np.hypot(*np.diff(path, axis=0).T)) < 3.0


def test_plan_path_reports_a_goal_without_room():
    grid = ClearanceGrid.from_points(np.array([[1.0, 1.0]]), (0.0, 0.0, 2.0, 2.0))
    with pytest.raises(NoPathError, match="goal"):
        plan_path(grid, (0.3, 0.3), (1.05, 1.0), 0.2)


def test_path_divergence_is_distance_to_the_polyline():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    points = np.array([[0.5, 0.2], [1.3, 0.5], [2.0, 2.0], [-1.0, 0.0]])
    np.testing.assert_allclose(path_divergence_m(path, points), [0.2, 0.3, math.hypot(1.0, 1.0), 1.0])


def test_report_path_runs_along_the_wall_then_into_the_bay(world):
    path = report_path(world.start_pose, world.bays["P"].pose)
    assert path[1, 1] == pytest.approx(world.start_pose[1])  # level with the start: along the wall
    np.testing.assert_allclose(path[-1], world.bays["P"].center_W)
    np.testing.assert_allclose(path[-2], np.asarray(world.bays["P"].center_W) - (0.45, 0.0))


def test_bad_parker_arguments():
    with pytest.raises(ConfigError, match="offset rule 'linear'"):
        ReportParker([[0, 0], [1, 0]], rule="linear")
    with pytest.raises(ConfigError, match="path_W"):
        ReportParker([[0, 0]])
    with pytest.raises(ConfigError, match="size_m"):
        BayParker((0, 0, 0), (0.3,))
    with pytest.raises(ConfigError, match="parking method 'bays'"):
        run_parking("bays")


def test_perturbed_world_moves_each_shape_a_few_centimetres(world):
    moved = perturbed_world(world, np.random.default_rng(3), shift_m=0.03)
    for before, after in [(world.boxes[0].center_W, moved.boxes[0].center_W), (world.circles[0].center_W, moved.circles[0].center_W), (world.bays["P"].center_W, moved.bays["P"].center_W)]:
        shift = np.abs(np.subtract(after, before))
        assert np.all(shift <= 0.03) and np.any(shift > 0.0)
    assert moved.bays["P"].size_m == world.bays["P"].size_m


# ----- the report's scenario, end to end --------------------------------------------------------
@pytest.mark.parametrize("method", ["report", "bay"])
def test_both_methods_park_in_the_nominal_scenario(method, world):
    trace, outcome, parker = run_parking(method, world, seed=0)
    assert outcome.success, outcome.row()
    assert not trace.collided
    assert outcome.min_clearance_m > 0.0
    assert abs(outcome.heading_error_rad) <= HEADING_TOL_RAD
    assert footprint_in_bay(world.bays["P"], trace.truth[-1], BURGER)
    assert outcome.finished


def test_bay_method_ends_close_to_the_parked_pose(world):
    trace, outcome, parker = run_parking("bay", world, seed=1)
    assert outcome.position_error_m < 0.01
    assert abs(outcome.heading_error_rad) < math.radians(2.0)
    # the approach kept the footprint's turning circle clear, so the only close shapes are the bay's walls
    assert outcome.min_clearance_m > 0.035
    assert [name for _, name in parker.phases] == ["look", "drive", "align", "dock", "settle", "done"]


def test_constant_offsets_diverge_more_than_proportional_ones(world):
    # the report's section 4.2.1: the proportional offset reduces the divergence from the path
    _, constant, _ = run_parking("report", world, seed=0)
    _, proportional, _ = run_parking("report-proportional", world, seed=0)
    assert proportional.max_divergence_m < constant.max_divergence_m


def test_sweep_bay_method_succeeds_in_95_percent_of_50_perturbed_cases():
    result = sweep(50, methods=("bay",), workers=2, seed=0)
    assert len(result.rows) == 50
    assert result.success_rate("bay") >= 0.95, result.summary()


def test_sweep_is_the_same_serial_and_parallel():
    serial = sweep(2, methods=("report",), workers=1, seed=7)
    calls = []
    parallel = sweep(2, methods=("report",), workers=2, seed=7, progress=lambda done, total: calls.append((done, total)))
    assert serial.rows == parallel.rows
    assert calls == [(1, 2), (2, 2)]
