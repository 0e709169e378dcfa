"""The ros backend end to end: roslibpy over WebSocket to the virtual TurtleBot3.

Each test serves a simulated Burger on an ephemeral port of 127.0.0.1 and drives it through
``turtlelab.connect("ros", ...)``: the full protocol path a real robot would see. The
server runs ``SPEEDUP`` times faster than real time to keep the suite quick, and publishes
no /clock, as a real robot does: the client's own timing (10 Hz keep-alive, 0.5 s deadman)
stays in wall time. ``test_ros_sim_time.py`` tests the client following /clock.
"""

from __future__ import annotations

import functools
import math
import os
import re
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import turtlelab
from turtlelab import check_robot, move_to
from turtlelab.robot import SafetyStopError, SimulatorOptionWarning

pytest.importorskip("roslibpy", reason="the ros backend needs roslibpy (the ros extra)")
pytest.importorskip("websockets", reason="the virtual TurtleBot3 needs websockets (the ros extra)")
from turtlelab.sim.server import VirtualTurtleBot  # noqa: E402

from live_page import wait_until  # noqa: E402

SPEEDUP = 4.0


@pytest.fixture
def serve(serve):
    """Servers faster than real time and without /clock, as a real robot (see the module docstring); a test may ask otherwise."""
    return functools.partial(serve, real_time_factor=SPEEDUP, publish_clock=False)


def is_driving(bot, duration_s=0.3):
    """True if the virtual robot's ground truth moves over ``duration_s`` of wall time."""
    before = bot.true_pose()
    time.sleep(duration_s)
    return float(np.hypot(*(bot.true_pose()[:2] - before[:2]))) > 1e-3


@pytest.mark.parametrize("profile", ["noetic", "humble", "jazzy"])
def test_check_robot_passes_against_the_virtual_robot(serve, connect, profile):
    bot = serve(profile=profile, real_time_factor=1.0)
    robot = connect(bot)
    assert robot.profile.name == profile  # detected through rosapi
    check_robot(robot, close_test=True)  # a command after close() raises
    assert wait_until(lambda: bot.command() == (0.0, 0.0))


def drive_to(robot, goal, dt_s=0.1 / SPEEDUP, timeout_s=20.0):
    deadline = time.monotonic() + timeout_s
    with robot:
        while time.monotonic() < deadline:
            step = move_to(goal, robot.odometry().pose)
            if step.arrived:
                return step
            robot.drive(step.v_mps, step.w_radps)
            robot.sleep(dt_s)
    raise AssertionError(f"did not reach {goal} within {timeout_s} s; at {robot.odometry().pose}")


def test_move_to_and_the_square_reach_their_goals_through_the_protocol(serve, connect):
    bot = serve(world="square", seed=3)
    with pytest.warns(SimulatorOptionWarning, match="real room"):
        robot = connect(bot, world="square")  # a lab's call, unchanged: the robot stands at the world's start
    goals = [bot.world.goals[name].position_W for name in "ABCD"]
    for goal in goals:
        drive_to(robot, goal)
        assert wait_until(lambda: bot.command() == (0.0, 0.0))
        # arrival is 2 cm by odometry; the stop then takes one network round trip to land
        np.testing.assert_allclose(robot.odometry().pose[:2], goal, atol=0.04)
        # the truth drifts from odometry only by the simulated wheel and gyro errors
        np.testing.assert_allclose(bot.true_pose()[:2], goal, atol=0.12)
    assert bot.events() == []  # no collision on the way


def test_the_deadman_stops_the_robot_when_the_client_stops_sending(serve, connect):
    bot = serve()  # humble: the robot itself never times out /cmd_vel
    robot = connect(bot)
    robot.drive(0.1, 0.0)
    assert wait_until(lambda: bot.command() == (0.1, 0.0))
    t_drive = time.monotonic()
    # the program goes on with something else and never calls drive() or sleep() again
    assert wait_until(lambda: bot.command() == (0.0, 0.0), timeout_s=2.0)
    assert 0.45 < time.monotonic() - t_drive < 0.9
    assert not is_driving(bot)
    assert [e.kind for e in robot.pop_events()] == ["deadman"]


@pytest.mark.parametrize("ending", ["stop", "exception", "keyboard_interrupt", "close"])
def test_every_stop_path_stops_the_virtual_robot(serve, connect, ending):
    bot = serve()
    robot = connect(bot)
    try:
        with robot:
            robot.drive(0.1, 0.5)
            robot.sleep(0.2)
            assert bot.command() == pytest.approx((0.1, 0.5))
            if ending == "stop":
                robot.stop()
            elif ending == "close":
                robot.close()
            else:
                raise RuntimeError("controller failed") if ending == "exception" else KeyboardInterrupt()
    except (RuntimeError, KeyboardInterrupt):
        pass
    # well inside the deadman: the stop came from the exit path itself
    assert wait_until(lambda: bot.command() == (0.0, 0.0), timeout_s=0.3)


CLIENT = textwrap.dedent(
    """
    import sys, time, turtlelab
    robot = turtlelab.connect("ros", port=int(sys.argv[1]))
    robot.drive(0.1, 0.0)
    robot.sleep(0.3)
    print("DRIVING", flush=True)
    if sys.argv[2] == "hang":
        time.sleep(60)      # killed here
    # "exit": the script ends with the robot driving; atexit stops it
    """
)


def run_client(bot, mode):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [os.getcwd(), os.environ.get("PYTHONPATH")])))
    return subprocess.Popen([sys.executable, "-c", CLIENT, str(bot.port), mode], stdout=subprocess.PIPE, text=True, env=env)


def test_a_killed_client_leaves_a_ros2_robot_driving_and_a_new_connect_stops_it(serve, connect):
    bot = serve()
    with run_client(bot, "hang") as client:
        try:
            assert client.stdout.readline().strip() == "DRIVING"
        finally:
            os.kill(client.pid, signal.SIGKILL)  # no atexit, no close: the process is gone
        assert client.wait(timeout=10) == -signal.SIGKILL
    time.sleep(1.0)  # twice the client's deadman: nobody is left to stop it
    assert bot.command() == (0.1, 0.0) and is_driving(bot)
    connect(bot)  # connecting sends zero first
    assert wait_until(lambda: bot.command() == (0.0, 0.0), timeout_s=1.0)


def test_interpreter_exit_stops_the_virtual_robot(serve):
    bot = serve()
    with run_client(bot, "exit") as client:
        assert client.stdout.readline().strip() == "DRIVING"
        assert client.wait(timeout=15) == 0
    assert bot.command() == (0.0, 0.0)  # atexit ran before the process ended
    assert not is_driving(bot)


def test_after_a_reconnect_zero_goes_first_and_nothing_stale_is_flushed(serve, connect):
    bot = serve()
    port = bot.port
    robot = connect(bot)
    robot.drive(0.1, 0.0)
    robot.sleep(0.2)
    bot.stop()  # the robot's rosbridge goes away (a Wi-Fi drop, a restart)
    assert wait_until(lambda: not robot._link.connected)
    with pytest.raises(SafetyStopError, match="connection .* is lost"):
        robot.drive(0.1, 0.0)
    for _ in range(5):  # a loop that keeps trying meanwhile
        try:
            robot.drive(0.12, 0.3)
        except SafetyStopError:
            pass
        time.sleep(0.05)

    received = []
    fresh = VirtualTurtleBot(world="empty", profile="humble", port=port, real_time_factor=SPEEDUP, publish_clock=False)
    original = fresh._on_cmd_vel
    fresh._on_cmd_vel = lambda message: (received.append(message["linear"]["x"]), original(message))
    fresh.start()
    try:
        assert wait_until(lambda: robot._link.connected, timeout_s=5.0)  # roslibpy retries after about 1 s
        assert wait_until(lambda: robot.sensor_age_s("odom") < 0.1)
        time.sleep(0.3)
        assert received == [0.0]  # zero first, and none of the queued commands
        robot.drive(0.05, 0.0)
        assert wait_until(lambda: fresh.command() == (0.05, 0.0))
        kinds = [e.kind for e in robot.pop_events()]
        assert kinds[0] == "disconnected" and kinds[-1] == "reconnected"
    finally:
        robot.close()
        fresh.stop()


def test_a_connection_that_cannot_be_made_fails_fast_naming_host_and_port():
    t0 = time.monotonic()
    with pytest.raises(ConnectionError, match=r"ws://127\.0\.0\.1:9 within 1 s"):
        turtlelab.connect("ros", host="127.0.0.1", port=9, connect_timeout_s=1.0)
    assert time.monotonic() - t0 < 2.0


def corridor_ranges_m(origin, angles_rad, length_m, width_m):
    """Exact distance from ``origin`` to the walls of the box [0, length] x [0, width] along each angle."""
    c, s = np.cos(angles_rad), np.sin(angles_rad)
    with np.errstate(divide="ignore"):
        to_x = np.where(c > 0, (length_m - origin[0]) / c, np.where(c < 0, -origin[0] / c, np.inf))
        to_y = np.where(s > 0, (width_m - origin[1]) / s, np.where(s < 0, -origin[1] / s, np.inf))
    return np.minimum(to_x, to_y)


@pytest.mark.parametrize("invalid", [0.0, math.nan, math.inf], ids=["LDS-01 0.0", "LDS-02 NaN", "Gazebo inf"])
def test_the_scan_arrives_whole_with_invalid_beams_marked(serve, connect, tmp_path, invalid):
    # an 8 m x 1 m corridor: the beams along it see nothing within 3.5 m, those across it see a wall
    world = tmp_path / "corridor.toml"
    world.write_text('name = "corridor"\narena = [8.0, 1.0]\nstart = { x = 0.5, y = 0.5, heading_deg = 0 }\n')
    bot = serve(world=str(world), noise=False, invalid_range_m=invalid)
    robot = connect(bot)
    scan = robot.scan()
    assert len(scan) == 360 and scan.lidar_offset_R == (-0.032, 0.0)
    expected_m = corridor_ranges_m((0.5 - 0.032, 0.5), scan.angles_rad, 8.0, 1.0)  # the sensor, 32 mm behind the axle
    in_range = expected_m <= 3.5
    assert 0 < in_range.sum() < 360
    np.testing.assert_array_equal(scan.valid, in_range)
    np.testing.assert_allclose(scan.ranges_m[in_range], expected_m[in_range], atol=1e-5)  # float32 on the wire
    bad = scan.ranges_m[~scan.valid]
    assert np.all(bad == 0.0) if invalid == 0.0 else np.all(np.isnan(bad))  # NaN and inf both arrive as null


def test_a_frozen_robot_is_a_stale_sensor_then_a_dead_link():
    """The robot's rosbridge hangs (SIGSTOP), the TCP connection stays up: sensors go stale, pings time out."""
    server = subprocess.Popen(
        [sys.executable, "-m", "turtlelab.cli", "serve", "--port", "0"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True
    )
    robot = None
    try:
        port = int(re.search(r"ws://127\.0\.0\.1:(\d+)", server.stdout.readline()).group(1))
        # the deadman (0.5 s by default) would race the stale /odom: here only the sensor may stop the robot
        robot = turtlelab.connect("ros", port=port, deadman_s=5.0)
        robot.drive(0.1, 0.0)
        robot.sleep(0.2)
        os.kill(server.pid, signal.SIGSTOP)
        frozen_at, first_seen = time.monotonic(), {}
        while "disconnected" not in first_seen and time.monotonic() - frozen_at < 8.0:
            for event in robot.pop_events():
                first_seen.setdefault(event.kind, time.monotonic() - frozen_at)
            time.sleep(0.02)
        assert 0.45 < first_seen["safety_stop"] < 0.9  # no /odom for 0.5 s
        assert first_seen["disconnected"] < 4.0  # WebSocket ping timeout, long before TCP would notice
    finally:
        if robot is not None:
            robot.close()
        server.kill()
        server.wait(timeout=10)
        server.stdout.close()


def test_a_throttled_subscription_leaves_the_messages_it_skips_unencoded(serve, connect, monkeypatch):
    """The backend asks for /imu at most every 20 ms; Noetic's IMU publishes 200 Hz, 800 a wall second at four times real time."""
    from turtlelab.sim import rosbridge

    bot = serve(profile="noetic")
    robot = connect(bot)
    encoded, encode = [], rosbridge.encode

    def counting_encode(message):
        encoded.append(message.get("topic"))
        return encode(message)

    monkeypatch.setattr(rosbridge, "encode", counting_encode)
    stamps, deadline = set(), time.monotonic() + 1.0
    while time.monotonic() < deadline:
        stamps.add(robot.imu().stamp_s)
        time.sleep(0.005)
    imu_frames = encoded.count("/imu")
    # what went out is encoded (at most one per 20 ms window, and the readings are fresh), nothing more
    assert len(stamps) >= 20, f"only {len(stamps)} /imu readings in 1 s"
    assert imu_frames <= 1.0 / 0.020 + 5, f"{imu_frames} /imu frames encoded in 1 s for a subscription throttled to 20 ms"
