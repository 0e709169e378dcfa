"""The live view and the teleop panel on the ros backend, against the virtual TurtleBot3 on 127.0.0.1.

The page is played by the test (see ``tests/live/``); the robot is real rosbridge traffic:
the panel's commands reach the virtual robot's /cmd_vel through the safety layer, and the
view reads /scan and /odom as they arrive, also while no loop runs.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import turtlelab
from turtlelab.errors import ConfigError
from turtlelab.live import LiveView, TeleopPanel

pytest.importorskip("roslibpy", reason="the ros backend needs roslibpy (the ros extra)")
pytest.importorskip("websockets", reason="the virtual TurtleBot3 needs websockets (the ros extra)")

from live_page import Recorder, rotate, wait_until  # noqa: E402


@pytest.fixture
def bot_and_robot(serve, connect):
    bot = serve(world="square", seed=0)  # real time: the view's and the panel's clocks are the wall clock
    return bot, connect(bot)


def test_the_view_shows_a_standing_robot_scan_by_scan(bot_and_robot):
    bot, robot = bot_and_robot
    view = LiveView(robot, max_fps=10)
    assert view.own_clock  # the client's clock is the wall clock
    page = Recorder(view)
    view.attach()
    # no loop runs: the view reads the robot itself, about max_fps times a second
    assert wait_until(lambda: len(page.messages) >= 6, timeout_s=3.0)
    stamps = {c["scan_stamp_s"] for c, _ in page.messages}
    assert len(stamps) >= 3  # new revolutions (5 Hz), not one frame sent again and again
    content, buffers = page.messages[-1]
    assert content["truth"] is None and content["problem"] == ""  # a robot knows no ground truth
    scan_R = np.frombuffer(buffers[0], dtype=np.float32).reshape(-1, 2)
    scan_W = np.frombuffer(buffers[1], dtype=np.float32).reshape(-1, 2)
    # drawn from the odometry pose at the scan's time: a standing robot's, within its odometry's noise
    x, y, theta = content["scan_pose"]
    np.testing.assert_allclose(scan_W, scan_R @ rotate(theta).T + (x, y), atol=1e-5)
    np.testing.assert_allclose(content["scan_pose"], content["odometry"], atol=0.01)
    # the robot's own /odom frame starts where the virtual robot stands: the returns sit on its walls
    world = bot.world
    start = np.asarray(world.start)
    on_walls = turtlelab.geometry.distance_to_shapes_m(scan_R @ rotate(start[2]).T + start[:2], world.segments, world.circle_array)
    assert np.median(on_walls) < 0.05
    view.close()


def test_teleop_drives_the_virtual_robot_and_the_deadman_stops_it(bot_and_robot):
    bot, robot = bot_and_robot
    panel = TeleopPanel(robot, max_fps=10)
    page = Recorder(panel.view)
    panel.view.attach()
    for _ in range(5):  # the page's heartbeat while the up key is held
        panel._on_front_end_message(panel, {"kind": "drive", "v_mps": 1.0, "w_radps": 0.0, "t_ms": time.time() * 1000.0}, [])
        time.sleep(0.1)
    assert wait_until(lambda: bot.command() == (0.16, 0.0))  # clamped to the lab's limits on the way
    # the page goes silent (the browser closed): the robot's deadman stops it, the panel's too
    silent_from = time.monotonic()
    assert wait_until(lambda: bot.command() == (0.0, 0.0), timeout_s=2.0)
    assert time.monotonic() - silent_from < panel.deadman_s + 0.4
    assert wait_until(lambda: panel.sent == [0.0, 0.0])
    assert wait_until(lambda: any("deadman" in e or "no key signal" in panel.status for e in page.events() + [""]))
    panel.close()


def test_teleop_release_stops_at_once_and_close_stops_too(bot_and_robot):
    bot, robot = bot_and_robot
    panel = TeleopPanel(robot, view=False)
    panel._on_front_end_message(panel, {"kind": "drive", "v_mps": 0.0, "w_radps": 1.0, "t_ms": time.time() * 1000.0}, [])
    assert wait_until(lambda: bot.command() == (0.0, 1.0))
    released = time.monotonic()
    panel._on_front_end_message(panel, {"kind": "stop", "why": "released"}, [])
    assert wait_until(lambda: bot.command() == (0.0, 0.0))
    assert time.monotonic() - released < 0.3  # one message, no deadman wait
    panel.drive(0.1, 0.0)
    assert wait_until(lambda: bot.command() == (0.1, 0.0))
    panel.close()
    assert wait_until(lambda: bot.command() == (0.0, 0.0))


def test_a_real_robot_cannot_be_paced(bot_and_robot):
    _, robot = bot_and_robot
    with pytest.raises(ConfigError, match="clock runs in real time"):
        LiveView(robot, real_time_factor=2.0)


def test_the_view_follows_a_run_on_the_robot(bot_and_robot):
    bot, robot = bot_and_robot
    view = LiveView(robot, max_fps=20)
    page = Recorder(view)
    view.attach()
    goal = np.asarray(robot.odometry().pose[:2]) + (0.15, 0.0)

    def controller(obs):
        step = turtlelab.move_to(goal, obs.pose)
        return None if step.arrived else (step.v_mps, step.w_radps)

    trace = turtlelab.run(robot, controller, dt_s=0.1, max_time_s=10.0)
    assert trace.events_of("done")
    wait_until(lambda: len(page.path()) >= len(trace) - 1)
    path = page.path()
    assert len(path) == len(trace) - 1, (len(path), len(trace), trace.events, [c["path_rows"] for c, _ in page.messages])
    # every step of the loop is in the path sent, in order (the view's own reads add none); the view
    # reads /odom right after each sleep, the loop a moment later: within one /odom message's motion
    assert np.all(np.diff(path[:, 0]) > 0.05)
    np.testing.assert_allclose(path[:, 1:4], trace.odometry[1:], atol=0.01)
    assert np.all(np.isnan(path[:, 4:7]))
    assert math.isfinite(page.messages[-1][0]["t_s"])
    view.close()
