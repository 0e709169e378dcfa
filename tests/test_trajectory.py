"""Waypoint lists and the stop-and-scan follower, in the simulator."""

import math

import numpy as np
import pytest

from turtlelab import ConfigError, Gains, run
from turtlelab.sim import SimRobot
from turtlelab.trajectory import WaypointFollower, follow, format_results, polyline_waypoints, square_waypoints

START = (0.75, 0.75, 0.0)  # the square world's start


# ----- waypoint lists --------------------------------------------------------------------------
def test_square_from_a_pose_facing_plus_y_by_hand():
    # facing +y, "ahead" is +y and "left" is -x
    corners = square_waypoints(0.5, (1.0, 2.0, math.pi / 2))
    assert corners == pytest.approx(np.array([[1.0, 2.5], [0.5, 2.5], [0.5, 2.0], [1.0, 2.0]]))
    right = square_waypoints(0.5, (1.0, 2.0, math.pi / 2), turn="right")
    assert right == pytest.approx(np.array([[1.0, 2.5], [1.5, 2.5], [1.5, 2.0], [1.0, 2.0]]))


@pytest.mark.parametrize("theta", [0.0, 0.3, -2.0, math.pi])
@pytest.mark.parametrize("turn", ["left", "right"])
def test_square_is_a_closed_square_of_the_given_side(theta, turn):
    start = np.array([0.2, -0.4, theta])
    corners = square_waypoints(0.8, start, turn=turn)
    loop = np.vstack([start[:2], corners])
    edges = np.diff(loop, axis=0)
    assert np.hypot(*edges.T) == pytest.approx([0.8] * 4)
    assert corners[-1] == pytest.approx(start[:2])
    # consecutive edges are perpendicular, and turn the requested way (sign of the cross product)
    cross = edges[:-1, 0] * edges[1:, 1] - edges[:-1, 1] * edges[1:, 0]
    assert np.sign(cross) == pytest.approx([1.0 if turn == "left" else -1.0] * 3)
    assert np.einsum("ij,ij->i", edges[:-1], edges[1:]) == pytest.approx([0.0] * 3, abs=1e-12)
    assert edges[0] == pytest.approx(0.8 * np.array([math.cos(theta), math.sin(theta)]))


@pytest.mark.parametrize("kwargs, match", [({"side_m": 0.0}, "side_m"), ({"side_m": 1.0, "turn": "lft"}, "Did you mean 'left'")])
def test_square_bad_arguments(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        square_waypoints(**kwargs)


def test_polyline_without_spacing_is_the_vertices():
    points = [(0, 0), (1, 0), (1, 2)]
    assert polyline_waypoints(points) == pytest.approx(np.array(points, dtype=float))


def test_polyline_spacing_keeps_vertices_and_cuts_equal_pieces():
    points = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 0.25)])
    dense = polyline_waypoints(points, spacing_m=0.3)
    # 1 m -> 4 pieces of 0.25 m; 0.25 m -> 1 piece
    assert len(dense) == 1 + 4 + 1
    for vertex in points:
        assert np.min(np.hypot(*(dense - vertex).T)) == pytest.approx(0.0)
    steps = np.hypot(*np.diff(dense, axis=0).T)
    assert np.all(steps <= 0.3 + 1e-12)
    assert steps[:4] == pytest.approx([0.25] * 4)
    assert np.all(dense[:5, 1] == 0.0)  # the first pieces lie on the first segment


@pytest.mark.parametrize("points", [[], [(0.0, 0.0, 1.0)], [(0.0, math.nan)], "abc"])
def test_polyline_bad_points(points):
    with pytest.raises(ConfigError, match="points_W"):
        polyline_waypoints(points)


# ----- the follower in closed loop ---------------------------------------------------------------
def square_run(noise=False, **options):
    robot = SimRobot("square", noise=noise, seed=3)
    follower = WaypointFollower(square_waypoints(1.0, START), labels="ABCD", **options)
    trace = run(robot, follower, max_time_s=follower.max_time_s)
    return robot, follower, trace


def test_noiseless_square_reaches_every_corner_and_scans_there():
    robot, follower, trace = square_run()
    assert follower.done and follower.all_reached
    assert [r.label for r in follower.results] == list("ABCD")
    for result in follower.results:
        assert result.reached and result.error_m < 0.02
        assert result.true_error_m == pytest.approx(result.error_m, abs=1e-9)  # no noise: odometry = truth
        assert result.duration_s > 0
    assert [s.label for s in trace.scans] == list("ABCD")
    for kept, result in zip(trace.scans, follower.results):
        # the robot stood still from arrival to the scan
        assert kept.true_pose == pytest.approx(result.true_pose_WR)
        assert kept.scan.stamp_s >= result.ended_s
        assert np.hypot(*(kept.true_pose[:2] - result.goal_W)) < 0.02
    assert [e.kind for e in trace.events] == ["waypoint_reached"] * 4 + ["done"]
    assert [e.stamp_s for e in trace.events_of("waypoint_reached")] == [r.ended_s for r in follower.results]
    assert not trace.collided


def test_follower_stops_for_the_pause_before_scanning():
    robot, follower, trace = square_run(pause_s=0.5)
    first = follower.results[0]
    at_corner = (trace.t_s >= first.ended_s - 1e-9) & (trace.t_s < first.ended_s + 0.5 - 1e-9)
    assert at_corner.sum() == 5  # five 0.1 s steps standing still
    assert np.all(trace.sent[at_corner] == 0.0)
    # the kept scan is the latest whole revolution (0.2 s at 5 Hz), all of it taken standing still
    stamp = trace.scans[0].scan.stamp_s
    assert first.ended_s <= stamp - 0.2 + 1e-9 and stamp <= first.ended_s + 0.5 + 1e-9
    assert follower.results[1].started_s == pytest.approx(first.ended_s + 0.5)


def test_pause_zero_scans_on_arrival_and_drives_on_at_once():
    robot, follower, trace = square_run(pause_s=0.0)
    assert follower.all_reached and len(trace.scans) == 4
    for result in follower.results[:-1]:
        row = np.flatnonzero(np.isclose(trace.t_s, result.ended_s))[0]
        assert trace.sent[row, 1] != 0.0  # already turning toward the next corner


def test_noisy_square_corners_within_tolerance_in_odometry_and_drift_in_the_truth():
    robot, follower, trace = square_run(noise=True)
    assert follower.all_reached
    assert max(r.error_m for r in follower.results) < 0.02
    true_errors = [r.true_error_m for r in follower.results]
    assert 0.0 < max(true_errors) < 0.15  # odometry drifts: the truth misses the corners, a little
    assert trace.drift_m()[-1] == pytest.approx(np.hypot(*(robot.odometry().pose[:2] - robot.true_pose()[:2])))


def test_steering_by_ground_truth_puts_the_truth_within_tolerance():
    robot, follower, trace = square_run(noise=True, pose_of=lambda obs: obs.true_pose)
    assert follower.all_reached
    assert max(r.true_error_m for r in follower.results) < 0.02


class CountingPose:
    """A stateful pose source: the odometry, shifted by a known offset, counting its calls per step."""

    def __init__(self, offset=(0.0, 0.0, 0.0)):
        self.offset = np.asarray(offset, dtype=float)
        self.calls_s: list[float] = []

    def __call__(self, obs):
        self.calls_s.append(obs.t_s)
        return obs.pose + self.offset


@pytest.mark.parametrize("pause_s", [0.0, 0.5])
def test_pose_of_is_read_once_per_control_step_standing_or_driving(pause_s):
    # a scan-matching SLAM as pose_of must see every step once: not twice when a waypoint is
    # passed and the next leg starts in the same step, and not zero times while standing
    source = CountingPose()
    robot, follower, trace = square_run(pause_s=pause_s, pose_of=source)
    assert follower.all_reached
    # one call per control step; the trace's last row is the step at which the follower ended the run
    assert source.calls_s == trace.t_s.tolist()


def test_the_follower_steers_by_the_pose_of_source():
    # steering by "odometry shifted 5 cm along +y" ends each leg 5 cm off in the odometry itself
    shift = (0.0, 0.05, 0.0)
    robot, follower, trace = square_run(pose_of=CountingPose(shift))
    assert follower.all_reached
    for result in follower.results:
        assert result.error_m < 0.02  # in the pose it steered by
        true_goal_offset = result.true_pose_WR[:2] - result.goal_W  # noiseless: the truth is the odometry
        assert np.hypot(*(true_goal_offset + shift[:2])) < 0.02


def test_pose_of_returning_no_pose_is_a_config_error():
    robot = SimRobot("square", noise=False)
    follower = WaypointFollower([(1.5, 0.75)], pose_of=lambda obs: obs.pose[:2])
    with pytest.raises(ConfigError, match=r"pose_of\(obs\) must be a pose \[x, y, theta\]"):
        run(robot, follower)


def test_a_leg_too_long_for_its_timeout_is_given_up_with_an_event_and_the_next_is_reached():
    robot = SimRobot("square", noise=False)
    # 1.45 m ahead needs about 9 s at 0.16 m/s; each leg gets 3 s, and the next goal is near
    fast = Gains(k_x=2.0, k_theta=5.0)
    follower = WaypointFollower([(2.2, 0.75), (1.45, 0.75)], fast, labels=["far", "home"], timeout_s=3.0)
    trace = run(robot, follower, max_time_s=follower.max_time_s)
    far, home = follower.results
    assert not far.reached and far.duration_s == pytest.approx(3.0)
    assert far.error_m == pytest.approx(1.45 - 3.0 * 0.16, abs=0.03)
    (timeout,) = trace.events_of("waypoint_timeout")
    assert timeout.detail["label"] == "far" and "gave up on waypoint far" in timeout.detail["message"]
    assert home.reached and home.true_error_m < 0.02 and home.started_s == pytest.approx(far.ended_s)
    assert [s.label for s in trace.scans] == ["home"]  # no scan where it never arrived
    assert not follower.all_reached


def test_a_robot_stuck_at_a_wall_gives_up_instead_of_spinning_forever():
    robot = SimRobot("square", noise=False)
    # (3.0, 0.75) lies beyond the arena wall at x = 2.5; against the wall the square
    # footprint cannot turn in place either, and move_to never backs up
    follower = WaypointFollower([(3.0, 0.75), (1.0, 1.0)], labels=["wall", "home"], timeout_s=15.0)
    trace = run(robot, follower, max_time_s=follower.max_time_s)
    assert trace.collided
    assert [e.kind for e in trace.events if e.kind != "collision"] == ["waypoint_timeout"] * 2 + ["done"]
    wall, home = follower.results
    assert wall.true_error_m > 0.3  # at the wall (its odometry, wheels spinning, thinks it is closer)
    assert not home.reached and trace.duration_s == pytest.approx(30.0)


def test_on_timeout_stop_ends_the_run():
    robot = SimRobot("square", noise=False)
    follower = WaypointFollower([(3.0, 0.75), (1.0, 1.0)], timeout_s=2.0, on_timeout="stop")
    trace = run(robot, follower, max_time_s=follower.max_time_s)
    assert len(follower.results) == 1 and follower.done
    assert trace.events[-1].kind == "done" and trace.duration_s == pytest.approx(2.0)


def test_first_waypoint_at_the_start_is_reached_at_once():
    robot = SimRobot("square", noise=False)
    trace, results = follow(robot, [START[:2], (1.25, 0.75)], pause_s=0.2)
    assert results[0].reached and results[0].duration_s == 0.0
    assert results[1].reached and len(trace.scans) == 2


class BlindSim(SimRobot):
    """A simulator that hides its ground truth, as a real robot would."""

    def true_pose(self):
        return None


def test_without_ground_truth_the_true_errors_are_nan():
    trace, results = follow(BlindSim("square", noise=False), [(1.25, 0.75)])
    assert results[0].reached and math.isnan(results[0].true_error_m) and results[0].true_pose_WR is None
    assert trace.scans[0].true_pose is None
    assert "nan" in format_results(results)


def test_format_results_lists_every_waypoint():
    robot, follower, trace = square_run()
    table = format_results(follower.results).splitlines()
    assert len(table) == 5 and [line.split()[0] for line in table[1:]] == list("ABCD")


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"labels": "ABC"}, "labels must name each of the 4"),
        ({"timeout_s": 0.0}, "timeout_s"),
        ({"pause_s": -1.0}, "pause_s"),
        ({"on_timeout": "skip"}, "on_timeout"),
        ({"gains": "fast"}, "gains"),
        ({"pose_of": 3}, "pose_of"),
    ],
)
def test_follower_bad_arguments(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        WaypointFollower(square_waypoints(1.0, START), **kwargs)


def test_follower_uses_its_gains_tolerance():
    robot = SimRobot("square", noise=False)
    trace, results = follow(robot, [(1.75, 0.75)], gains=Gains(tolerance_m=0.1))
    assert 0.09 < results[0].error_m < 0.1
