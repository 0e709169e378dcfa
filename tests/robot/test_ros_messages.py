"""Message conversion, checked against the official Noetic/Humble/Jazzy message definitions."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from ros_msgdefs import _full, _merge, _store, example, shape_errors

from turtlelab.errors import ConfigError
from turtlelab.ros.messages import (
    MessageError,
    cmd_vel_message,
    imu_from_message,
    odometry_from_message,
    scan_from_message,
    stamp_message,
    stamp_seconds,
    yaw_from_quaternion,
)
from turtlelab.ros.profiles import PROFILES, profile_from_types, profile_named

PROFILE_NAMES = sorted(PROFILES)


def quaternion(roll, pitch, yaw):
    """(x, y, z, w) of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def rotation_matrix(x, y, z, w):
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


# ----- /cmd_vel ---------------------------------------------------------------------------------
@pytest.mark.parametrize("name", PROFILE_NAMES)
def test_cmd_vel_matches_the_profile_message_definition_exactly(name):
    profile = PROFILES[name]
    msg = cmd_vel_message(0.12, -0.7, profile, stamp_s=1700000000.25)
    assert shape_errors(name, profile.cmd_vel_type, msg) == []
    json.dumps(msg, allow_nan=False)  # plain JSON, no NaN
    twist = msg["twist"] if profile.cmd_vel_stamped else msg
    assert (twist["linear"]["x"], twist["angular"]["z"]) == (0.12, -0.7)
    assert [twist["linear"]["y"], twist["linear"]["z"], twist["angular"]["x"], twist["angular"]["y"]] == [0.0] * 4


def test_only_jazzy_stamps_its_commands_and_the_stamp_is_exact():
    assert [PROFILES[n].cmd_vel_type for n in ("noetic", "humble", "jazzy")] == [
        "geometry_msgs/Twist",
        "geometry_msgs/msg/Twist",
        "geometry_msgs/msg/TwistStamped",
    ]
    msg = cmd_vel_message(0.0, 0.0, PROFILES["jazzy"], stamp_s=12.5, frame_id="base_link")
    assert msg["header"] == {"stamp": {"sec": 12, "nanosec": 500_000_000}, "frame_id": "base_link"}


@given(st.floats(0, 4e9, allow_nan=False))
def test_stamps_round_trip_in_both_spellings(t_s):
    for name in PROFILE_NAMES:
        stamp = stamp_message(t_s, PROFILES[name])
        assert set(stamp) == ({"secs", "nsecs"} if name == "noetic" else {"sec", "nanosec"})
        assert 0 <= stamp[PROFILES[name].time_keys[1]] < 1_000_000_000
        assert stamp_seconds(stamp) == pytest.approx(t_s, abs=1e-6 * max(1.0, t_s) + 1e-9)


# ----- quaternions -------------------------------------------------------------------------------
@given(st.floats(-math.pi, math.pi), st.floats(-1.4, 1.4), st.floats(-math.pi, math.pi))
def test_yaw_equals_the_heading_of_the_rotation_matrix(roll, pitch, yaw):
    q = quaternion(roll, pitch, yaw)
    R = rotation_matrix(*q)
    expected = math.atan2(R[1, 0], R[0, 0])  # the direction the body x axis points in the plane
    got = yaw_from_quaternion(*q)
    assert math.isclose(math.remainder(got - expected, 2 * math.pi), 0.0, abs_tol=1e-9)
    assert -math.pi < got <= math.pi


def test_planar_quaternion_gives_its_angle():
    for yaw in (0.0, 0.3, -2.0, math.pi):
        assert yaw_from_quaternion(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)) == pytest.approx(yaw)


# ----- /odom and /imu ------------------------------------------------------------------------------
@pytest.mark.parametrize("name", PROFILE_NAMES)
def test_odometry_from_a_full_message(name):
    x, y, z, w = quaternion(0.0, 0.0, 2.5)
    msg = example(
        name,
        "nav_msgs/msg/Odometry",
        pose={"pose": {"position": {"x": 1.25, "y": -0.5}, "orientation": {"x": x, "y": y, "z": z, "w": w}}},
        twist={"twist": {"linear": {"x": 0.1}, "angular": {"z": -0.4}}},
    )
    assert shape_errors(name, "nav_msgs/msg/Odometry", msg) == []
    odom = odometry_from_message(json.loads(json.dumps(msg)), stamp_s=3.0)
    np.testing.assert_allclose(odom.pose, [1.25, -0.5, 2.5], atol=1e-12)
    assert (odom.v_mps, odom.w_radps, odom.stamp_s) == (0.1, -0.4, 3.0)


@pytest.mark.parametrize("name", PROFILE_NAMES)
def test_imu_from_a_full_message(name):
    x, y, z, w = quaternion(0.02, -0.01, -1.0)
    msg = example(name, "sensor_msgs/msg/Imu", orientation={"x": x, "y": y, "z": z, "w": w}, angular_velocity={"z": 0.75})
    assert shape_errors(name, "sensor_msgs/msg/Imu", msg) == []
    imu = imu_from_message(msg, stamp_s=1.0)
    assert imu.yaw_rad == pytest.approx(-1.0, abs=1e-3)  # small roll/pitch barely move the heading
    assert imu.yaw_rate_radps == 0.75


@pytest.mark.parametrize(
    "patch, problem",
    [
        ({"pose": {"pose": {"position": {"x": None}}}}, "finite"),  # NaN on the wire
        ({"pose": {"pose": {"position": {"x": "1.0"}}}}, "number"),
        ({"pose": {"pose": {"orientation": {"w": 0.0}}}}, "unit quaternion"),
    ],
)
def test_malformed_odometry_is_a_message_error(patch, problem):
    msg = example("humble", "nav_msgs/msg/Odometry", pose={"pose": {"orientation": {"w": 1.0}}})
    _merge(msg, patch)
    with pytest.raises(MessageError, match=problem):
        odometry_from_message(msg, 0.0)
    with pytest.raises(MessageError, match="no field 'pose.pose.position.x'"):
        odometry_from_message({"pose": {"pose": {}}}, 0.0)


# ----- /scan ---------------------------------------------------------------------------------------
def lds_scan(name, ranges, angle_min=0.0, increment=math.radians(1.0), range_min=0.12, range_max=3.5):
    msg = example(
        name,
        "sensor_msgs/msg/LaserScan",
        angle_min=angle_min,
        angle_max=angle_min + increment * (len(ranges) - 1),
        angle_increment=increment,
        range_min=range_min,
        range_max=range_max,
        ranges=ranges,
        intensities=[0.0] * len(ranges),
    )
    assert shape_errors(name, "sensor_msgs/msg/LaserScan", msg) == []
    return json.loads(json.dumps(msg, allow_nan=False))  # exactly what arrives over rosbridge


@pytest.mark.parametrize("name", PROFILE_NAMES)
def test_invalid_beams_are_marked_whatever_the_driver_sends(name):
    # 0.0 (LDS-01), null (NaN/inf from the LDS-02 or Gazebo), beyond range_max (unclipped LDS-01), a good one
    ranges = [0.0, None, 4.2, 1.0, 0.05, 3.5]
    scan = scan_from_message(lds_scan(name, ranges), stamp_s=2.0)
    assert scan.valid.tolist() == [False, False, False, True, False, True]
    assert np.isnan(scan.ranges_m[1])
    assert scan.lidar_offset_R == (-0.032, 0.0)
    # the valid beam at 3 degrees, seen from the robot: 32 mm behind the axle
    np.testing.assert_allclose(scan.points_robot()[0], [math.cos(math.radians(3)) - 0.032, math.sin(math.radians(3))])


def test_beam_count_and_angles_come_from_the_message():
    n, angle_min, increment = 247, -math.pi, 2 * math.pi / 247  # an LDS-02 revolution
    scan = scan_from_message(lds_scan("jazzy", [1.0] * n, angle_min, increment, 0.16, 8.0), stamp_s=0.0)
    assert len(scan) == n
    np.testing.assert_allclose(scan.angles_rad, angle_min + increment * np.arange(n), atol=1e-6)


def test_zero_range_min_still_marks_zero_returns_invalid():
    scan = scan_from_message(lds_scan("humble", [0.0, 1.0], range_min=0.0), 0.0)
    assert scan.valid.tolist() == [False, True]


@pytest.mark.parametrize(
    "patch, problem",
    [
        ({"ranges": []}, "non-empty"),
        ({"ranges": ["far"]}, "numbers or null"),
        ({"angle_increment": 0.0}, "non-zero increment"),
        ({"angle_increment": None}, "non-zero increment"),
        ({"range_max": 0.1}, "range window"),
    ],
)
def test_malformed_scans_are_message_errors(patch, problem):
    msg = lds_scan("humble", [1.0, 2.0])
    msg.update(patch)
    with pytest.raises(MessageError, match=problem):
        scan_from_message(msg, 0.0)


# ----- profiles ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "cmd_vel_type, expected",
    [
        ("geometry_msgs/msg/TwistStamped", "jazzy"),
        ("geometry_msgs/msg/Twist", "humble"),
        ("geometry_msgs/Twist", "noetic"),
    ],
)
def test_profile_from_the_cmd_vel_type(cmd_vel_type, expected):
    assert profile_from_types(cmd_vel_type).name == expected


def test_undetectable_profiles_say_what_to_do():
    with pytest.raises(ConfigError, match="nothing on the robot listens"):
        profile_from_types("")
    with pytest.raises(ConfigError, match="neither Twist nor TwistStamped"):
        profile_from_types("std_msgs/msg/String")
    with pytest.raises(ConfigError, match="Did you mean 'humble'"):
        profile_named("hunble")
    assert profile_named(" Jazzy ").name == "jazzy"


@pytest.mark.parametrize("name", PROFILE_NAMES)
def test_profile_type_names_exist_in_that_distribution(name):
    store, profile = _store(name), PROFILES[name]
    for type_name in (profile.cmd_vel_type, profile.scan_type, profile.odom_type, profile.imu_type):
        assert _full(type_name) in store.fielddefs
        assert ("/msg/" in type_name) == (profile.ros_version == 2)
