"""Parking: the bay finder, the planner, both methods on the report's scenario, and the sweep."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dataclasses import replace

from turtlelab.bay import locate_bay
from turtlelab.bayparker import BayFixes, BayParkerTuning, PointMap, footprint_centre_R, path_clear
from turtlelab.errors import ConfigError
from turtlelab.gridplan import ClearanceGrid, NoPathError, plan_path
from turtlelab.parking import BayParker, ReportParker, path_divergence_m, report_path
from turtlelab.sim import SimRobot
from turtlelab.world import load_world
from turtlelab.frames import robot_to_world
from turtlelab.geometry import polyline_distance_m
from turtlelab.shapes import Circle, Wall
from turtlelab.sim.parking import (
    HEADING_TOL_RAD,
    NARROW,
    WIDE,
    Case,
    case_problem,
    feasible_case,
    footprint_in_bay,
    perturbed_case,
    perturbed_world,
    run_parking,
    sweep,
)
from turtlelab.spec import BURGER, LDS01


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


def test_segments_clear_answers_for_many_segments_what_the_distance_says():
    obstacle = np.array([1.0, 1.0])
    grid = ClearanceGrid.from_points(obstacle[None], (-1.0, -1.0, 3.0, 3.0), 0.025)
    start, required = np.array([0.3, 0.3]), 0.45
    ends = np.array([[1.7, 0.3], [1.7, 0.6], [1.7, 0.9], [1.7, 1.2], [0.3, 1.7], [0.6, 1.7], [1.0, 1.7], [0.31, 0.3]])
    clear = grid.segments_clear(start, ends, required)
    assert clear.tolist() == [grid.segment_clear(start, end, required) for end in ends]
    # oracle: the exact distance from the obstacle to each segment; each is more than a cell diagonal
    # (the grid's rounding) away from the required clearance, so the grid must answer as it does
    gap = np.array([float(polyline_distance_m(obstacle, np.array([start, end]))) for end in ends])
    assert np.all(np.abs(gap - required) > math.sqrt(2) * 0.025)
    assert 0 < clear.sum() < len(ends) and np.array_equal(clear, gap > required)


def test_path_clear_turns_false_once_the_map_closes_in_on_the_path():
    tuning = BayParkerTuning()
    wall = np.column_stack([np.linspace(0.0, 2.0, 81), np.full(81, 0.0)])  # a wall along y = 0
    pose, path = np.array([0.2, 0.4, 0.0]), np.array([[1.0, 0.4], [1.8, 0.4]])  # 0.4 m from it
    assert path_clear(wall, pose, path, BURGER, tuning)
    assert path_clear(np.vstack([wall, [1.4, 0.6]]), pose, path, BURGER, tuning)  # 0.2 m off the path: still room
    closer = np.vstack([wall, [1.4, 0.4 + BURGER.bounding_radius_m]])  # the turning circle touches it
    assert not path_clear(closer, pose, path, BURGER, tuning)
    assert path_clear(closer, pose, path[:1], BURGER, tuning)  # a path that ends before it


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
    # the footprint's centre (32 mm behind the axle), not the axle, stands on the bay's centre
    np.testing.assert_allclose(footprint_centre_R(BURGER), (-0.032, 0.0))
    axle_from_centre_m = np.hypot(*(trace.truth[-1, :2] - world.bays["P"].center_W))
    assert 0.032 - 0.01 < axle_from_centre_m < 0.032 + 0.01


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


# ----- the parts of BayParker ----------------------------------------------------------------------
def test_bay_fixes_drop_a_far_fix_that_disagrees_with_near_ones():
    truth = np.array([2.65, 0.95, 0.0])
    fixes = BayFixes(truth + [0.05, 0.0, 0.0], (0.3, 0.3), BayParkerTuning(), LDS01)
    fixes.add(0.0, truth + [0.11, 0.0, 0.1], range_m=1.1)  # one bad early fix from far away: 11 cm deep, 6 degrees
    np.testing.assert_allclose(fixes.estimate, truth + [0.05, 0.0, 0.0])  # one fix alone does not move it
    for t, offset in ((1.0, [0.004, -0.002, 0.003]), (1.2, [-0.003, 0.001, -0.002]), (1.4, [0.001, 0.002, 0.0])):
        fixes.add(t, truth + offset, range_m=0.45)
    assert fixes.agreeing == 3 and not np.any(np.all(np.isclose(fixes.poses, truth + [0.11, 0.0, 0.1]), axis=1))
    np.testing.assert_allclose(fixes.estimate, truth, atol=0.004)


def test_bay_parker_fits_the_bay_again_only_from_a_new_view(world):
    trace, outcome, parker = run_parking("bay", world, seed=0)
    assert outcome.success and len(parker.fixes.history) >= parker.tuning.fixes_to_dock
    # where the robot stood at each fix: they came on the way and in the bay, so each from refit_m farther on
    # (less the 1.4 cm the robot drives between a scan's stamp and the step that reads it)
    at_fix = trace.odometry[np.searchsorted(trace.t_s, [t_s for t_s, _ in parker.fixes.history]), :2]
    assert np.all(np.hypot(*np.diff(at_fix, axis=0).T) > parker.tuning.refit_m - 0.014)


def test_point_map_keeps_one_newest_point_per_cell_and_forgets_old_cells():
    points = PointMap(cell_m=0.02, memory_s=1.0)
    points.add(np.array([[0.001, 0.001], [0.005, 0.005], [0.5, 0.5]]), t_s=0.0)
    assert len(points.points) == 2  # the first two share a cell
    points.add(np.array([[0.009, 0.009]]), t_s=0.8)  # the same cell seen again: its newest point counts
    assert [0.009, 0.009] in points.points.tolist() and len(points.points) == 2
    points.add(np.array([[1.0, 1.0]]), t_s=1.5)  # (0.5, 0.5) was last seen 1.5 s ago: forgotten
    assert sorted(points.points.tolist()) == [[0.009, 0.009], [1.0, 1.0]]


# ----- the widened sweep's cases -----------------------------------------------------------------
def test_narrow_cases_are_the_old_perturbation(world):
    case = perturbed_case(world, np.random.default_rng(3), NARROW[0])
    assert case.map is world or case.map.bays == world.bays and case.map.start == world.start
    old = perturbed_world(world, np.random.default_rng(3), shift_m=0.03)
    assert case.truth.bays == old.bays and case.truth.boxes == old.boxes and case.truth.circles == old.circles


def test_each_wide_kind_changes_what_it_says(world):
    kinds = {k.name: k for k in WIDE}
    bay = world.bays["P"]
    for i in range(5):
        rng = np.random.default_rng(i)
        mirrored = perturbed_case(world, rng, kinds["mirrored"])
        assert mirrored.map.start[1] == pytest.approx(world.arena[1] - world.start[1])
        assert mirrored.map.bays["P"].center_W[1] == pytest.approx(world.arena[1] - bay.center_W[1])
        sized = perturbed_case(world, rng, kinds["bay size"])
        depth, width = sized.map.bays["P"].size_m
        assert 0.19 <= depth <= 0.40 and 0.25 <= width <= 0.36 and sized.truth.bays["P"].size_m == (depth, width)
        off = perturbed_case(world, rng, kinds["map off"])
        gap = np.hypot(*np.subtract(off.truth.bays["P"].center_W, off.map.bays["P"].center_W))
        assert gap <= 0.12 + 0.03 * math.sqrt(2)
        moved = perturbed_case(world, rng, kinds["start moved"])
        assert np.all(np.abs(np.subtract(moved.map.start, world.start)) <= (0.10, 0.10, math.radians(15.0)))
        assert moved.truth.start == moved.map.start  # the robot knows where it starts


def _case(world, **changes) -> Case:
    truth = replace(world, **changes)
    return Case("hand-made", world, truth)


def test_case_problem_finds_what_makes_a_case_infeasible(world):
    bay = world.bays["P"]
    assert case_problem(Case("nominal", world, world)) is None
    narrow = _case(world, bays={"P": replace(bay, size_m=(0.30, 0.24))})
    assert "less than 2 cm a side" in case_problem(narrow)
    shallow = _case(world, bays={"P": replace(bay, size_m=(0.18, 0.30))})
    assert "less than 2 cm a side" in case_problem(shallow)
    outside = _case(world, bays={"P": replace(bay, center_W=(2.9, 0.95))})
    assert case_problem(outside) == "the bay reaches outside the arena"
    post_in_bay = _case(world, circles=world.circles + (Circle((2.7, 0.95), 0.03),))
    assert case_problem(post_in_bay) == "an obstacle or wall reaches into the bay"
    post_at_entrance = _case(world, circles=world.circles + (Circle((2.35, 0.95), 0.03),))
    assert case_problem(post_at_entrance) == "the straight drive into the bay is blocked"
    start_in_box = _case(world, start=(1.1, 0.22, 0.0))
    assert case_problem(start_in_box).startswith("the start puts the robot")
    walled_off = _case(world, walls=world.walls + (Wall((1.6, 0.0), (1.6, 1.35)),))  # a gap of 25 cm: less than the 2 x 0.169 m circle
    assert case_problem(walled_off).startswith("no corridor to the bay")
    opening = _case(world, walls=world.walls + (Wall((1.6, 0.0), (1.6, 1.0)),))  # a gap of 60 cm: room to pass
    assert case_problem(opening) is None


def test_feasible_case_redraws_until_the_case_is_feasible(world):
    too_wide = replace(WIDE[6], name="too narrow sometimes", bay_width_m=(0.22, 0.28))
    rng = np.random.default_rng(0)
    redraws = []
    for _ in range(8):
        case, redrawn = feasible_case(world, rng, too_wide)
        redraws.append(redrawn)
        assert case_problem(case) is None and case.truth.bays["P"].size_m[1] >= 0.25
    assert sum(redraws) > 0  # half the widths drawn are infeasible


# ----- how BayParker fails: never blind, always with an event ------------------------------------------
def test_a_bay_outside_every_search_window_ends_with_no_fix_and_no_collision(world):
    bay = world.bays["P"]
    wrong_map = replace(world, bays={"P": replace(bay, center_W=(bay.center_W[0], bay.center_W[1] - 0.45))})
    trace, outcome, parker = run_parking("bay", world, seed=0, nominal=wrong_map)
    (event,) = trace.events_of("no fix")
    assert "no bay of 0.30 m x 0.30 m" in event.detail["reason"]
    assert outcome.failure == "no fix" and not outcome.collided and not outcome.parked
    assert parker.phases[-1][1] == "failed" and "dock" not in [name for _, name in parker.phases]


def test_a_walled_off_bay_ends_with_no_path_and_no_collision(world):
    walled = replace(world, walls=world.walls + (Wall((2.2, 0.0), (2.2, 1.6)),))
    trace, outcome, parker = run_parking("bay", walled, seed=0, max_time_s=60.0)
    (event,) = trace.events_of("no path")
    assert event.detail["waited_s"] == BayParkerTuning().give_up_s and "clearance" in event.detail["reason"]
    assert outcome.failure == "no path" and not outcome.collided


def test_the_footprint_parks_in_a_bay_only_20_cm_deep(world):
    bay = world.bays["P"]
    shallow = replace(world, bays={"P": replace(bay, size_m=(0.20, 0.30))})
    trace, outcome, parker = run_parking("bay", shallow, seed=0)
    assert outcome.success, outcome.row()
    corners_B = robot_to_world(BURGER.footprint, trace.truth[-1])[:, 0] - bay.center_W[0]
    assert corners_B.min() > -0.10 and corners_B.max() < 0.10  # both ends inside: 27 mm to spare at each
    assert outcome.position_error_m < 0.01


@pytest.mark.slow
def test_bay_parker_parks_in_95_percent_of_200_widened_cases_without_a_collision():
    result = sweep(207, methods=("bay",), perturbation="wide", workers=1, seed=0)
    (row,) = result.summary()
    assert row["cases"] == 207 and row["collisions"] == 0, result.by_kind()
    assert result.success_rate("bay") >= 0.95, result.by_kind()
    assert all(r["failure"] for r in result.rows if not r["success"])  # every failure says why


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"cruise_mps": 0.0}, r"cruise_mps must be > 0, got 0.0"),
        ({"map_memory_s": math.nan}, r"map_memory_s must be a finite number, got nan"),
        ({"fixes_to_dock": 0}, r"fixes_to_dock must be an integer >= 1, got 0"),
        ({"predock_gaps_m": ()}, r"predock_gaps_m must be a non-empty tuple of gaps > 0 \[m\], got \(\)"),
    ],
)
def test_bad_tuning_fails_at_once(changes, message):
    with pytest.raises(ConfigError, match=f"^{message}$"):
        BayParkerTuning(**changes)
