"""The ros backend on a simulator's /clock (ROS's use_sim_time): the safety layer in the robot's time.

Two kinds of simulator: the fake link (its /clock exactly ``RATE`` times the wall clock, and
frozen at will), and the virtual TurtleBot3 over the network, ten times faster than real
time. Against each, the same safety layer must stop the robot after the same number of the
robot's seconds, and a robot without /clock (a real one) keeps wall time.
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np

import pytest
from ros_fakes import FakeLink

import turtlelab
from turtlelab.robot import RobotConnectionError, RosRobot, SafetyStopError, SensorTimeoutError

RATE = 4.0  # the fake simulator's real-time factor: its /scan (every 0.1 s of wall time) stays within 1 s of its time


@pytest.fixture
def make_robot():
    robots = []

    def make(link, **options):
        options.setdefault("connect_timeout_s", 2.0)
        robot = RosRobot(link, **options)
        robots.append(robot)
        return robot

    yield make
    for robot in robots:
        robot.close()


def wait_for_event(robot, kind, timeout_s=3.0):
    """Wall seconds until ``robot`` records an event of ``kind``, and the event."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        for event in robot.pop_events():
            if event.kind == kind:
                return time.monotonic() - t0, event
        time.sleep(0.002)
    raise AssertionError(f"no {kind!r} event within {timeout_s} s")


def test_a_robot_without_clock_keeps_wall_time(make_robot):
    robot = make_robot(FakeLink())
    assert not robot.follows_sim_time
    t0_wall, t0 = time.monotonic(), robot.time()
    robot.sleep(0.2)
    assert robot.time() - t0 == pytest.approx(time.monotonic() - t0_wall, abs=0.02)


def test_time_and_sleep_follow_clock(make_robot):
    robot = make_robot(FakeLink(clock_rate=RATE))
    assert robot.follows_sim_time
    t0_wall, t0 = time.monotonic(), robot.time()
    robot.sleep(1.0)  # one second of the robot's time
    slept_s, wall_s = robot.time() - t0, time.monotonic() - t0_wall
    assert 1.0 <= slept_s < 1.1
    assert wall_s == pytest.approx(slept_s / RATE, rel=0.3)  # 0.25 s, not 1 s


def test_the_deadman_fires_after_its_seconds_of_the_robots_time(make_robot):
    link = FakeLink(clock_rate=RATE)
    robot = make_robot(link)
    robot.drive(0.1, 0.0)
    t_robot = robot.time()
    wall_s, event = wait_for_event(robot, "deadman")
    # 0.5 s of the robot's time, plus the keep-alive's check period as a loaded machine stretches it (a
    # wall-time deadman would have let 0.5 s x RATE = 2 s pass)
    assert 0.5 <= event.stamp_s - t_robot < 1.0
    assert 0.5 / RATE * 0.8 < wall_s < 0.45  # about 0.125 s of wall time, below the wall deadman's 0.5 s
    assert link.last_sent == (0.0, 0.0)  # what went out to the robot


def test_sleeping_holds_the_command_for_its_whole_time_in_the_robots_time(make_robot):
    link = FakeLink(clock_rate=RATE)
    robot = make_robot(link)
    robot.drive(0.1, 0.0)
    robot.sleep(2.0)  # four times the deadman, of the robot's time: held all along
    assert robot.pop_events() == []
    t_end = time.monotonic()
    sent = link.sent_since(t_end - 2.0 / RATE + 0.05)
    assert sent and all(s[1:] == (0.1, 0.0) for s in sent)
    # re-sent every 0.1 s of the robot's time: RATE times as often as in wall time
    gaps = [b[0] - a[0] for a, b in zip(sent, sent[1:])]
    assert max(gaps) < 0.1 / RATE + 0.03


def test_stale_sensors_are_counted_in_the_robots_time(make_robot):
    link = FakeLink(clock_rate=RATE)
    robot = make_robot(link)
    robot.drive(0.1, 0.0)
    link.silent.add("odom")
    wall_s, event = wait_for_event(robot, "safety_stop")
    assert "no /odom" in event.detail["reason"]
    assert wall_s < 0.5 / RATE + 0.15  # 0.5 s of the robot's time
    with pytest.raises(SafetyStopError, match="no /odom"):
        robot.drive(0.1, 0.0)
    with pytest.raises(SensorTimeoutError):
        robot.odometry()


def test_a_frozen_clock_stops_the_robot_like_a_stale_sensor(make_robot):
    link = FakeLink(clock_rate=RATE)
    robot = make_robot(link, deadman_s=5.0)  # a deadman that the frozen time could never reach
    robot.drive(0.1, 0.0)
    link.freeze_clock()  # the simulator is paused or gone; its sensors still talk
    wall_s, event = wait_for_event(robot, "safety_stop")
    assert "no /clock" in event.detail["reason"]
    assert 0.5 <= wall_s < 0.8  # clock_timeout_s: 0.5 s of wall time, the only time still running
    assert link.last_sent == (0.0, 0.0)
    with pytest.raises(SafetyStopError, match="no /clock"):
        robot.drive(0.1, 0.0)
    with pytest.raises(SensorTimeoutError, match="/clock has been silent"):
        robot.sleep(0.1)


def test_a_sleep_after_a_long_computation_waits_for_the_clock_still_queued():
    from turtlelab.robot.clock import SimClock

    clock = SimClock()
    clock.on_message({"clock": {"sec": 10, "nanosec": 0}})
    time.sleep(0.3)  # the program computed (or was not run) for longer than the timeout below
    late = threading.Timer(0.05, clock.on_message, [{"clock": {"sec": 10, "nanosec": 200_000_000}}])
    late.start()
    clock.sleep(0.1, timeout_s=0.2)  # the clock's messages arrive once the receiver runs again: no silence
    assert clock.now_s() == pytest.approx(10.2)
    with pytest.raises(TimeoutError, match="silent"):
        clock.sleep(0.1, timeout_s=0.2)  # nothing more comes: silent for 0.2 s of this wait
    late.join()


def test_a_sleeper_is_woken_when_its_time_comes_and_not_before():
    """/clock comes 100 times a simulated second: a sleeper waits for its own time, however many messages pass."""
    from turtlelab.robot.clock import SimClock

    clock = SimClock()
    clock.on_message({"clock": {"sec": 10, "nanosec": 0}})
    woken = threading.Event()
    sleeper = threading.Thread(target=lambda: (clock.sleep(0.1, timeout_s=5.0), woken.set()))
    sleeper.start()
    time.sleep(0.05)  # the sleeper is waiting
    for step in range(1, 10):  # 10.01 ... 10.09: not yet
        clock.on_message({"clock": {"sec": 10, "nanosec": 10_000_000 * step}})
    assert not woken.wait(0.1)
    clock.on_message({"clock": {"sec": 10, "nanosec": 100_000_000}})
    assert woken.wait(1.0)
    sleeper.join()
    # a waiter gives up at its wall cap (the keeper on a frozen clock) or when stopped, its time not come
    stop = threading.Event()
    started_s = time.monotonic()
    clock.wait(stop, 1.0, wall_cap_s=0.05)
    assert 0.05 <= time.monotonic() - started_s < 1.0
    stop.set()
    started_s = time.monotonic()
    clock.wait(stop, 1.0, wall_cap_s=5.0)
    assert time.monotonic() - started_s < 1.0


def test_use_sim_time_can_be_refused_or_required(make_robot):
    assert not make_robot(FakeLink(clock_rate=RATE), use_sim_time=False).follows_sim_time
    with pytest.raises(RobotConnectionError, match="publishes no /clock"):
        make_robot(FakeLink(), use_sim_time=True)


# ----- end to end, against the virtual TurtleBot3 ten times faster than real time ------------------------
pytest.importorskip("roslibpy", reason="the ros backend needs roslibpy (the ros extra)")
pytest.importorskip("websockets", reason="the virtual TurtleBot3 needs websockets (the ros extra)")
from turtlelab.sim.server import VirtualTurtleBot  # noqa: E402

FAST = 10.0


def deadman_on(bot, robot):
    """From a command to the robot stopping by itself: (the server's simulated seconds, wall
    seconds, the robot's seconds as the ros backend counts them to its "deadman" event, NaN
    without one). The server's count starts when its poll sees the command, a loaded machine's
    moment late; the backend's count is the one the deadman keeps."""
    sent_s = robot.time()
    robot.drive(0.1, 0.0)
    deadline = time.monotonic() + 3.0
    while bot.command() == (0.0, 0.0) and time.monotonic() < deadline:
        time.sleep(0.001)
    t_sim, t_wall = bot.sim_time(), time.monotonic()
    while bot.command() != (0.0, 0.0) and time.monotonic() < deadline:
        time.sleep(0.001)
    assert bot.command() == (0.0, 0.0), "the robot never stopped"
    sim_s, wall_s = bot.sim_time() - t_sim, time.monotonic() - t_wall
    stops_s = []
    while not stops_s and time.monotonic() < deadline:  # the zero command goes out before the event is noted
        stops_s = [event.stamp_s for event in robot.pop_events() if event.kind == "deadman"]
        time.sleep(0.001)
    return sim_s, wall_s, (stops_s[0] - sent_s if stops_s else math.nan)


@pytest.mark.slow  # a fast virtual robot beside a loaded machine: in the full suite only
@pytest.mark.parametrize("profile", ["humble", "noetic"])
def test_the_deadman_stops_a_fast_virtual_robot_after_half_a_second_of_its_time(profile):
    with VirtualTurtleBot(world="empty", profile=profile, port=0, seed=1, real_time_factor=FAST) as bot:
        robot = turtlelab.connect("ros", port=bot.port)
        try:
            assert robot.follows_sim_time
            robot.sleep(0.3)  # the robot's time: the loop's period too
            sim_s, wall_s, robot_s = deadman_on(bot, robot)
        finally:
            robot.close()
    assert 0.5 <= robot_s < 0.9, f"expected the deadman after half a second of the robot's time, it stopped after {robot_s:.3f} s"
    assert sim_s < 0.9  # and the server saw no more of its time pass, however fast it ran
    if profile == "humble":  # (noetic's 200 Hz IMU keeps a busy machine's server near real time)
        assert wall_s < sim_s  # faster than real time: a wall-time deadman would have let it drive on


def test_without_clock_a_fast_virtual_robot_drives_many_of_its_seconds_on_a_wall_deadman():
    """Why the client follows /clock: on wall time, 0.5 s of deadman is 5 s of a robot ten times faster."""
    with VirtualTurtleBot(world="empty", profile="humble", port=0, seed=1, real_time_factor=FAST, publish_clock=False) as bot:
        robot = turtlelab.connect("ros", port=bot.port)
        try:
            assert not robot.follows_sim_time
            sim_s, wall_s, _ = deadman_on(bot, robot)
        finally:
            robot.close()
    assert 0.45 < wall_s < 3.0  # the wall deadman (a loaded machine adds its delays)
    # more of the robot's time than the client on /clock ever lets pass (under 0.9 s, above); 5 s on a machine
    # that keeps up with ten times real time
    assert sim_s > 0.9


@pytest.mark.filterwarnings("ignore::turtlelab.robot.SimulatorOptionWarning")
def test_ground_truth_over_ros_is_asked_for_and_carries_the_robot_to_its_start():
    with VirtualTurtleBot(world="square", profile="jazzy", port=0, seed=1, real_time_factor=4.0) as bot:
        plain = turtlelab.connect("ros", port=bot.port, world="square")
        try:
            assert plain.true_pose() is None and turtlelab.sim_world(plain) is None  # as on a real robot
        finally:
            plain.close()
        robot = turtlelab.connect("ros", port=bot.port, world="square", start="C", ground_truth=True)
        try:
            start = bot.world.pose_of("C")
            np.testing.assert_allclose(bot.true_pose(), start, atol=1e-9)  # carried there on /sim/place
            np.testing.assert_allclose(robot.true_pose(), start, atol=1e-6)
            np.testing.assert_allclose(robot.odometry().pose[:2], start[:2], atol=1e-6)
            assert abs(robot.odometry().pose[2] - start[2]) < 1e-3  # the gyro's bias, integrated while it stood
            assert turtlelab.sim_world(robot) is robot.world and robot.world.name == "square"
            with robot:
                for _ in range(10):
                    robot.drive(0.15, 0.5)
                    robot.sleep(0.1)
                odometry, truth = robot.odometry(), robot.true_pose()
            # the truth of the instant of the odometry read: apart only by the simulated drift
            assert 0.05 < np.hypot(*(truth[:2] - start[:2])) < 0.3
            assert np.hypot(*(truth[:2] - odometry.pose[:2])) < 0.01
        finally:
            robot.close()


@pytest.mark.filterwarnings("ignore::turtlelab.robot.SimulatorOptionWarning")
def test_collisions_of_the_simulator_arrive_as_events(tmp_path):
    world = tmp_path / "wall.toml"
    world.write_text('name = "wall"\narena = [1.0, 1.0]\nstart = { x = 0.5, y = 0.5, heading_deg = 0 }\n')
    with VirtualTurtleBot(world=str(world), profile="humble", port=0, seed=1, real_time_factor=4.0) as bot:
        robot = turtlelab.connect("ros", port=bot.port, world=str(world), ground_truth=True)
        try:
            with robot:
                for _ in range(40):  # 0.35 m to the wall at 0.16 m/s: about 2.2 s
                    robot.drive(0.16, 0.0)
                    robot.sleep(0.1)
                    if any(e.kind == "collision" for e in robot.pop_events()):
                        break
                else:
                    raise AssertionError(f"no collision event; the simulator saw {bot.events()}")
        finally:
            robot.close()
    assert bot.events() and bot.events()[0]["kind"] == "collision"
