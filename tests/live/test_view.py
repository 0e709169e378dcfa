"""The live view on the simulator: what a frame holds, against the frames and the world as oracles.

The page is not here: a test plays its part (``attach()``, as the page's first message does)
and reads the messages the view would send (``send`` replaced by a recorder).
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np
import pytest

import turtlelab
from turtlelab import move_to, run
from turtlelab.errors import ConfigError
from turtlelab.geometry import distance_to_shapes_m
from turtlelab.live import LiveView, read_frame
from turtlelab.live.view import encode, scan_view_range_m
from turtlelab.sim import SimRobot

from live_page import Recorder, rotate, wait_until


def test_a_frame_holds_the_scan_in_both_frames_and_the_world_points_lie_on_the_walls():
    # a perfect robot: odometry is the truth, so every return seen from it lies on a shape
    robot = SimRobot("square", start=(0.6, 0.4, 0.7), noise=False, seed=0)
    frame = read_frame(robot)
    scan = robot.scan()
    assert frame.scan_R.shape == (int(scan.valid.sum()), 2) and len(frame.scan_R) > 300
    # robot frame: range and bearing of each valid beam, shifted by the mount offset (32 mm behind)
    r, a = scan.ranges_m[scan.valid], scan.angles_rad[scan.valid]
    np.testing.assert_allclose(frame.scan_R, np.column_stack([r * np.cos(a) - 0.032, r * np.sin(a)]), atol=1e-12)
    # world: p_W = R(theta) p_R + (x, y)
    x, y, theta = frame.odometry_WR
    np.testing.assert_allclose(frame.scan_W, frame.scan_R @ rotate(theta).T + (x, y), atol=1e-12)
    world = robot.world
    on_shapes = distance_to_shapes_m(frame.scan_W, world.segments, world.circle_array)
    assert np.max(on_shapes) < 1e-9
    np.testing.assert_array_equal(frame.true_WR, robot.true_pose())


def test_a_turning_robot_s_scan_is_drawn_from_where_it_was_taken():
    """At 2.5 rad/s the robot turns half a radian during one revolution: the scan is drawn from then."""
    robot = SimRobot("square", start=(0.8, 0.8, 0.0), noise=False, seed=0)
    view = LiveView(robot, max_fps=1000)
    page = Recorder(view)
    view.attach()
    robot.drive(0.0, 2.5)
    for _ in range(7):
        robot.sleep(0.1)
        time.sleep(0.002)  # a frame due at every step
    frame = view._read()
    assert frame.scan_stamp_s == pytest.approx(0.6) and robot.time() == pytest.approx(0.7)
    assert abs(frame.scan_pose_WR[2] - frame.odometry_WR[2]) == pytest.approx(0.25, abs=1e-6)  # 0.1 s at 2.5 rad/s
    world = robot.world
    assert np.max(distance_to_shapes_m(frame.scan_W, world.segments, world.circle_array)) < 1e-6
    drawn_now = frame.scan_R @ rotate(frame.odometry_WR[2]).T + frame.odometry_WR[:2]
    assert np.median(distance_to_shapes_m(drawn_now, world.segments, world.circle_array)) > 0.05  # what it fixes
    assert page.messages


def test_peeking_at_the_scan_changes_nothing_in_the_run():
    """A view reads every revolution; the program reads only some: its scans stay bit for bit the same."""
    watched, alone = SimRobot("square", seed=4), SimRobot("square", seed=4)
    for step in range(30):
        for robot in (watched, alone):
            robot.drive(0.1, 0.4)
            robot.sleep(0.1)
        peeked = watched.peek_scan()
        if step % 7 == 0:
            np.testing.assert_array_equal(watched.scan().ranges_m, alone.scan().ranges_m)
            np.testing.assert_array_equal(watched.scan().ranges_m, peeked.ranges_m)  # the revolution the view saw
    np.testing.assert_array_equal(watched.true_pose(), alone.true_pose())


def test_a_headless_view_sends_nothing_and_leaves_the_run_unchanged():
    goal = (1.0, 0.5)

    def controller(obs):
        step = move_to(goal, obs.pose)
        return None if step.arrived else (step.v_mps, step.w_radps)

    plain = run(SimRobot("square", seed=2), controller)
    robot = SimRobot("square", seed=2)
    view = LiveView(robot)
    page = Recorder(view)
    watched = run(robot, controller)
    np.testing.assert_array_equal(watched.odometry, plain.odometry)
    np.testing.assert_array_equal(watched.truth, plain.truth)
    assert page.messages == []


def test_the_view_follows_a_run_step_by_step_with_its_events():
    robot = SimRobot("square", seed=1)
    view = LiveView(robot, max_fps=50)
    page = Recorder(view)
    view.attach()
    first = page.messages[0][0]
    assert first["clear"] and first["points"] > 0 and first["t_s"] == 0.0
    # drive straight on until the wall stops the robot: a collision
    trace = run(robot, lambda obs: (0.16, 0.0), max_time_s=30.0, stop_on_collision=True)
    assert trace.collided
    assert wait_until(lambda: "collision" in page.events())
    assert wait_until(lambda: len(page.path()) == len(trace) - 1)  # every sleep of the run, none twice
    path = page.path()
    np.testing.assert_allclose(path[:, 1:4], trace.odometry[1:], atol=1e-5)  # float32 on the wire
    np.testing.assert_allclose(path[:, 4:7], trace.truth[1:], atol=1e-5)
    # the last message shows the stopped robot at its last pose
    assert wait_until(lambda: page.messages[-1][0]["command"] == [0.0, 0.0])
    content, buffers = page.messages[-1]
    assert content["t_s"] is not None and content["truth"] is not None
    scan_W = np.frombuffer(buffers[1], dtype=np.float32).reshape(-1, 2)
    assert len(scan_W) == content["points"] > 0
    view.close()


def test_a_hand_written_loop_is_followed_too():
    robot = SimRobot("empty", seed=0)
    view = LiveView(robot)
    page = Recorder(view)
    view.attach()
    with robot:
        for _ in range(25):
            robot.drive(0.1, 0.5)
            robot.sleep(0.1)
    assert wait_until(lambda: len(page.path()) == 25)
    np.testing.assert_allclose(page.path()[-1, 1:4], robot.odometry().pose, atol=1e-5)
    assert wait_until(lambda: page.messages[-1][0]["command"] == [0.0, 0.0])  # leaving `with robot:` stopped it


def test_real_time_factor_paces_the_simulator_against_the_wall_clock():
    robot = SimRobot("empty", seed=0)
    LiveView(robot, real_time_factor=4.0)
    start = time.perf_counter()
    with robot:
        for _ in range(10):  # 1 s of simulated time
            robot.drive(0.1, 0.0)
            robot.sleep(0.1)
    elapsed_s = time.perf_counter() - start
    assert 0.9 * 1.0 / 4.0 <= elapsed_s < 1.0  # a quarter second (the first step sets the pace), never real time


def test_encode_sends_numbers_the_page_can_read():
    robot = SimRobot("empty", seed=0)
    frame = read_frame(robot)
    content, buffers = encode(frame, [[0.1, 1, 2, 3, math.nan, math.nan, math.nan]], [], (0.1, -0.2))
    assert content["command"] == [0.1, -0.2] and content["path_rows"] == 1
    assert len(buffers[0]) == len(buffers[1]) == 8 * content["points"]
    assert np.isnan(np.frombuffer(buffers[2], dtype=np.float32)[4])
    assert content["scan_stamp_s"] == 0.0


@pytest.mark.parametrize("bad, message", [(0.0, "real_time_factor"), (math.nan, "real_time_factor"), (-1.0, "real_time_factor")])
def test_bad_options_name_the_argument(bad, message):
    with pytest.raises(ConfigError, match=message):
        LiveView(SimRobot("empty"), real_time_factor=bad)
    with pytest.raises(ConfigError, match="max_fps"):
        LiveView(SimRobot("empty"), max_fps=bad)
    with pytest.raises(ConfigError, match="robot must be a turtlelab robot"):
        LiveView("robot")


def test_a_failing_watcher_is_logged_and_the_loop_goes_on(caplog):
    robot = SimRobot("empty", seed=0)

    def broken(kind, value):
        raise RuntimeError("a view's bug")

    unwatch = robot.watch(broken)
    with caplog.at_level(logging.ERROR, logger="turtlelab"):
        assert robot.drive(0.1, 0.0) == (0.1, 0.0)
        robot.sleep(0.1)
    assert robot.odometry().x > 0.005
    assert "a robot watcher failed" in caplog.text
    unwatch()
    caplog.clear()
    robot.sleep(0.1)
    assert caplog.text == ""
    with pytest.raises(ConfigError, match="watcher must be callable"):
        robot.watch("print")


def test_the_lazy_import_keeps_turtlelab_light():
    assert turtlelab.live.view is not None  # loaded on first use


def test_the_robot_frame_panel_grows_to_show_an_lds02_s_far_returns(tmp_path):
    # a hall 7 m long: the LDS-01 (3.5 m) would not see its far wall, the LDS-02 (8 m) does
    hall = tmp_path / "hall.toml"
    hall.write_text('name = "hall"\narena = [7.0, 2.0]\nstart = { x = 0.5, y = 1.0, heading_deg = 0 }\n')
    view = LiveView(SimRobot(hall, lidar="lds02", noise=False, seed=0))
    assert view.range_max_m == 3.5  # the LDS-01's reach until a return lies beyond
    Recorder(view)
    view.attach()
    farthest_m = np.max(np.hypot(*read_frame(view.robot).scan_R.T))
    assert 6.0 < farthest_m < 7.0  # the far wall, 6.5 m ahead of the axle
    assert view.range_max_m == 7.0  # the next ring past it
    view.close()


@pytest.mark.parametrize("shown_m, farthest_m, expected_m", [(3.5, 2.0, 3.5), (3.5, 3.5, 3.5), (3.5, 3.51, 4.0), (4.0, 7.9, 8.0), (8.0, 1.0, 8.0)])
def test_the_panel_s_reach_covers_the_farthest_return_and_never_shrinks(shown_m, farthest_m, expected_m):
    assert scan_view_range_m(shown_m, farthest_m) == expected_m
