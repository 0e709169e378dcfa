"""The ros backend's safety layer, driven through a fake rosbridge link (no network)."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from ros_fakes import FakeLink

import turtlelab
from turtlelab import ConfigError, RobotClosedError, check_robot
from turtlelab.robot import PROFILES, RobotConnectionError, RosRobot, SafetyStopError, SensorTimeoutError

HERE = Path(__file__).resolve().parent


@pytest.fixture
def make_robot():
    robots = []

    def make(link=None, **options):
        link = link or FakeLink()
        options.setdefault("connect_timeout_s", 2.0)
        robot = RosRobot(link, **options)
        robots.append(robot)
        return robot, link

    yield make
    for robot in robots:
        robot.close()


def wait_until(condition, timeout_s=2.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.005)
    return False


def test_connecting_detects_the_profile_advertises_and_sends_zero_first(make_robot):
    robot, link = make_robot(FakeLink("geometry_msgs/msg/TwistStamped"))
    assert robot.profile is PROFILES["jazzy"]
    assert link.advertised == {"/cmd_vel": "geometry_msgs/msg/TwistStamped"}
    assert set(link.subscriptions) == {"/odom", "/scan", "/imu"}
    assert link.subscriptions["/scan"][0] == "sensor_msgs/msg/LaserScan"
    assert link.sent[0][1:] == (0.0, 0.0)


def test_check_robot_passes(make_robot):
    robot, _ = make_robot()
    check_robot(robot)


def test_commands_are_clamped_each_wheel_too(make_robot):
    robot, link = make_robot(limits=turtlelab.Limits(0.2, 2.5, 0.08, max_wheel_mps=0.22))
    sent = robot.drive(0.2, 2.5)
    # |v| + L|w| = 0.2 + 0.2 > 0.22: both scaled by 0.22 / 0.4, keeping the curvature w / v
    assert sent == pytest.approx((0.11, 1.375))
    assert link.last_sent == pytest.approx(sent)
    assert sent[1] / sent[0] == pytest.approx(2.5 / 0.2)


@pytest.mark.parametrize("bad", [(math.nan, 0.0), (0.1, math.inf), ("fast", 0.0), (10**400, 0.0), ("0.1", 0.0), (0.1, True), (b"0.1", 0.0)])
def test_bad_commands_stop_the_robot_and_raise(make_robot, bad):
    robot, link = make_robot()
    robot.drive(0.1, 0.0)
    with pytest.raises(ConfigError, match="must be a finite number"):
        robot.drive(*bad)
    assert link.last_sent == (0.0, 0.0)
    assert robot.last_command == (0.0, 0.0)


def test_an_active_command_is_republished_at_10_hz_while_sleeping(make_robot):
    robot, link = make_robot()
    t0 = time.monotonic()
    robot.drive(0.1, 0.3)
    robot.sleep(1.0)  # twice the deadman: sleeping holds the command
    sent = link.sent_since(t0)
    assert all(s[1:] == (0.1, 0.3) for s in sent)
    gaps = np.diff([s[0] for s in sent])
    assert 9 <= len(sent) <= 12, len(sent)
    assert gaps.max() < 0.2
    assert robot.pop_events() == []


def test_sleep_paces_wall_time_and_time_follows_it(make_robot):
    robot, _ = make_robot()
    t0, wall0 = robot.time(), time.monotonic()
    robot.sleep(0.2)
    assert time.monotonic() - wall0 >= 0.2
    assert robot.time() - t0 == pytest.approx(time.monotonic() - wall0, abs=0.01)
    assert robot.odometry().stamp_s <= robot.time()  # stamps live in the same clock


def test_the_deadman_stops_a_command_that_is_not_renewed(make_robot):
    robot, link = make_robot()
    robot.drive(0.1, 0.0)
    t_drive = time.monotonic()
    assert wait_until(lambda: link.last_sent == (0.0, 0.0), timeout_s=1.5)
    t_stop = link.sent[-1][0]
    assert 0.5 <= t_stop - t_drive < 0.7
    assert robot.last_command == (0.0, 0.0)
    assert [e.kind for e in robot.pop_events()] == ["deadman"]
    n = len(link.sent)
    time.sleep(0.3)
    assert len(link.sent) == n  # idle: nothing more is published


def test_renewing_within_the_deadman_keeps_driving(make_robot):
    robot, link = make_robot()
    for _ in range(8):  # 1.2 s of a slow control loop doing its own waiting
        robot.drive(0.1, 0.0)
        time.sleep(0.15)
    assert link.last_sent == (0.1, 0.0)
    assert robot.pop_events() == []


@pytest.mark.parametrize("topic", ["odom", "scan"])
def test_a_stale_sensor_stops_the_robot_and_refuses_commands(make_robot, topic):
    robot, link = make_robot()
    robot.drive(0.1, 0.0)
    link.silent.add(topic)
    t_silent = time.monotonic()
    robot.sleep(1.5)
    assert link.last_sent == (0.0, 0.0)
    limit = {"odom": 0.5, "scan": 1.0}[topic]
    assert limit <= link.sent[-1][0] - t_silent + 0.1 < limit + 0.35
    events = robot.pop_events()
    assert [e.kind for e in events] == ["safety_stop"] and f"/{topic}" in events[0].detail["reason"]
    with pytest.raises(SafetyStopError, match=f"no /{topic} for"):
        robot.drive(0.1, 0.0)
    with pytest.raises(SensorTimeoutError, match=f"no /{topic} message"):
        getattr(robot, "odometry" if topic == "odom" else "scan")()
    robot.stop()  # stopping always works
    link.silent.clear()
    assert wait_until(lambda: robot.sensor_age_s(topic) < 0.1)
    assert robot.drive(0.05, 0.0) == (0.05, 0.0)


def test_a_disconnect_drops_the_command_and_a_reconnect_sends_zero_first(make_robot):
    robot, link = make_robot()
    robot.drive(0.1, 0.2)
    link.drop()
    assert robot.last_command == (0.0, 0.0)
    with pytest.raises(SafetyStopError, match="connection to ws://fake-robot:9090 is lost"):
        robot.drive(0.1, 0.2)
    robot.stop()  # never raises, even with no connection
    time.sleep(0.3)  # the keeper must not even try while the link is down
    refused = link.refused
    t_back = time.monotonic()
    link.restore()
    time.sleep(0.3)
    after = link.sent_since(t_back)
    assert [s[1:] for s in after] == [(0.0, 0.0)]  # zero, and nothing of the old command
    assert [e.kind for e in robot.pop_events()] == ["disconnected", "safety_stop", "reconnected"]
    assert link.refused - refused == 0
    assert robot.drive(0.05, 0.0) == (0.05, 0.0)


@pytest.mark.parametrize("ending", [None, RuntimeError("controller failed"), KeyboardInterrupt()])
def test_leaving_with_stops_at_once(make_robot, ending):
    robot, link = make_robot()
    try:
        with robot:
            robot.drive(0.1, 0.0)
            if ending is not None:
                raise ending
    except (RuntimeError, KeyboardInterrupt):
        pass
    assert link.last_sent == (0.0, 0.0)
    n = len(link.sent)
    time.sleep(0.25)
    assert len(link.sent) == n


def test_stop_and_close(make_robot):
    robot, link = make_robot()
    robot.drive(0.1, 0.0)
    robot.stop()
    assert link.last_sent == (0.0, 0.0)
    robot.drive(0.1, 0.0)
    robot.close()
    assert link.last_sent == (0.0, 0.0) and link.closed
    assert not robot._keeper.is_alive()
    with pytest.raises(RobotClosedError):
        robot.drive(0.1, 0.0)
    robot.close()  # idempotent


def test_missing_sensors_fail_the_connect_and_name_the_topics():
    link = FakeLink(sensors=("odom",))
    with pytest.raises(RobotConnectionError, match=r"no valid message arrived on /scan, /imu within 0.3 s"):
        RosRobot(link, connect_timeout_s=0.3)
    assert link.closed


def test_malformed_messages_are_dropped_and_counted(make_robot):
    robot, link = make_robot()
    link.bad.add("imu")
    time.sleep(0.2)
    assert robot.bad_messages["imu"] >= 5
    robot.odometry()  # the other topics carry on
    time.sleep(1.0)  # past the imu's 1 s limit, only garbage arrived
    with pytest.raises(SensorTimeoutError, match="no /imu message"):
        robot.imu()


def test_start_anchors_odometry_and_imu_in_the_lab_frame(make_robot):
    link = FakeLink()
    link.pose = [5.0, -2.0, 1.0]  # wherever the robot's own odometry happens to be
    start = np.array([0.75, 0.75, 0.0])
    robot, _ = make_robot(link, start=start)
    np.testing.assert_allclose(robot.odometry().pose, start, atol=1e-9)
    assert robot.imu().yaw_rad == pytest.approx(0.0, abs=1e-9)
    robot.drive(0.1, 0.0)
    robot.sleep(0.5)
    robot.stop()
    time.sleep(0.05)
    pose = robot.odometry().pose
    # it drove along its own heading, which is +x in the lab frame
    assert pose[0] - 0.75 == pytest.approx(0.05, abs=0.015)
    assert pose[1] == pytest.approx(0.75, abs=1e-6) and pose[2] == pytest.approx(0.0, abs=1e-6)


def test_interpreter_exit_stops_the_robot(tmp_path):
    """A script that ends with the robot driving: atexit sends zero before the process dies."""
    script = textwrap.dedent(
        f"""
        import sys, time
        sys.path.insert(0, {str(HERE)!r})
        from ros_fakes import FakeLink
        from turtlelab.robot import RosRobot
        link = FakeLink()
        import atexit
        atexit.register(lambda: print("LAST", link.last_sent, flush=True))  # runs after the robot's handler
        robot = RosRobot(link)
        robot.drive(0.1, 0.0)
        time.sleep(0.15)
        print("DRIVING", link.last_sent, flush=True)
        """
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, out.stderr
    assert "DRIVING (0.1, 0.0)" in out.stdout
    assert "LAST (0.0, 0.0)" in out.stdout
