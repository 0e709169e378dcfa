"""The shared wire format: what the virtual robot builds, the client reads back, exactly, on every profile.

Two oracles: the round trip (reading -> JSON -> reading gives the reading back, up to the
float32 of a LaserScan) and the official message definitions (rosbags' typestores) for the
shape of every message built here. Also: one vocabulary for type names, and the layer rule
that ``turtlelab.ros`` depends on neither backend.
"""

from __future__ import annotations

import ast
import json
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import turtlelab
from turtlelab.errors import ConfigError, MessageError, TurtlelabError
from turtlelab.readings import Imu, Odometry, Scan
from turtlelab.ros.definitions import MESSAGES, SERVICES, jsonable
from turtlelab.ros.messages import (
    cmd_vel_from_message,
    cmd_vel_message,
    imu_from_message,
    imu_message,
    odometry_from_message,
    odometry_message,
    scan_from_message,
    scan_message,
    stamp_seconds,
)
from turtlelab.ros.profiles import PROFILES, profile_named

sys.path.insert(0, str(pathlib.Path(__file__).parents[1] / "robot"))  # the message-definition oracle's helpers
from ros_msgdefs import shape_errors  # noqa: E402

NAMES = sorted(PROFILES)
finite = st.floats(-1e3, 1e3, allow_nan=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False)


def wire(message: dict) -> dict:
    """The message as it arrives on the other side: JSON, NaN and inf as null."""
    return json.loads(json.dumps(jsonable(message), allow_nan=False))


@pytest.mark.parametrize("name", NAMES)
@settings(deadline=None, max_examples=50)
@given(x=finite, y=finite, yaw=angle, v=finite, w=finite, stamp=st.floats(0, 2e9))
def test_odometry_round_trip(name, x, y, yaw, v, w, stamp):
    profile = PROFILES[name]
    odom = Odometry(0.5, np.array([x, y, yaw]), v, w)
    message = odometry_message(odom, profile, stamp)
    assert shape_errors(name, profile.odom_type, message) == []
    back = odometry_from_message(wire(message), 0.5)
    assert back.pose[:2] == pytest.approx(odom.pose[:2], abs=1e-12)
    assert math.cos(back.pose[2] - yaw) == pytest.approx(1.0, abs=1e-12)  # the same heading, wrapped
    assert (back.v_mps, back.w_radps) == (v, w)
    assert stamp_seconds(message["header"]["stamp"]) == pytest.approx(stamp, abs=1e-6)


@pytest.mark.parametrize("name", NAMES)
@settings(deadline=None, max_examples=50)
@given(yaw=angle, rate=finite, accel=st.tuples(finite, finite, finite))
def test_imu_round_trip(name, yaw, rate, accel):
    profile = PROFILES[name]
    message = imu_message(Imu(1.0, yaw, rate), profile, 10.0, accel)
    assert shape_errors(name, profile.imu_type, message) == []
    back = imu_from_message(wire(message), 1.0)
    assert math.cos(back.yaw_rad - yaw) == pytest.approx(1.0, abs=1e-12) and back.yaw_rate_radps == rate
    assert [message["linear_acceleration"][k] for k in "xyz"] == list(accel)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("invalid", [0.0, math.nan, math.inf])
def test_scan_round_trip_keeps_every_valid_beam_and_marks_the_invalid(name, invalid):
    profile = PROFILES[name]
    rng = np.random.default_rng(3)
    ranges = rng.uniform(0.12, 3.5, 360)
    ranges[::7] = 0.0  # no return
    scan = Scan(ranges, 0.0, 2 * math.pi / 360, 0.12, 3.5, 2.0, (-0.032, 0.0))
    message = scan_message(scan, profile, 5.0, scan_time_s=0.2, invalid_range_m=invalid)
    assert shape_errors(name, profile.scan_type, wire(message)) == []
    back = scan_from_message(wire(message), 2.0)
    assert np.array_equal(back.valid, scan.valid)
    assert back.ranges_m[back.valid] == pytest.approx(ranges[scan.valid], rel=1e-7)  # float32 on the wire
    assert back.angles_rad == pytest.approx(scan.angles_rad, abs=1e-6)
    assert message["angle_max"] == pytest.approx(359 * 2 * math.pi / 360, rel=1e-7)  # the last beam's angle


@pytest.mark.parametrize("name", NAMES)
@settings(deadline=None, max_examples=50)
@given(v=finite, w=finite)
def test_cmd_vel_round_trip(name, v, w):
    profile = PROFILES[name]
    message = cmd_vel_message(v, w, profile, stamp_s=3.0)
    assert shape_errors(name, profile.cmd_vel_type, message) == []
    assert cmd_vel_from_message(wire(message), profile) == (v, w)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_command_is_a_message_error(name, bad):
    profile = PROFILES[name]
    with pytest.raises(MessageError, match="must be finite"):
        cmd_vel_from_message(cmd_vel_message(0.1, bad, profile), profile)
    huge = {"linear": {"x": 10**400}, "angular": {"z": 0.0}}  # an int beyond any float (Python's JSON parses it)
    with pytest.raises(MessageError, match="must be a finite number, got an integer of 1329 bits"):
        cmd_vel_from_message({"header": {}, "twist": huge} if profile.cmd_vel_stamped else huge, profile)


# ----- one vocabulary ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", NAMES)
def test_type_names_are_spelt_once_and_read_back(name):
    profile = PROFILES[name]
    for canonical in MESSAGES:
        wire_name = profile.type_name(canonical)
        assert ("/msg/" in wire_name) == (profile.ros_version == 2)
        assert profile.canonical_type(wire_name) == canonical and profile.canonical_type(canonical) == canonical
    for canonical in SERVICES:
        assert profile.canonical_type(profile.type_name(canonical, "srv"), "srv") == canonical
    assert profile.type_name("rosapi/Topics") == ("rosapi_msgs/msg/Topics" if profile.ros_version == 2 else "rosapi/Topics")
    for bad in ("", "a", "a/b/c/d", "/", 5, None, "geometry_msgs/srv/Twist"):
        assert profile.canonical_type(bad) is None
    if profile.ros_version == 1:
        assert profile.canonical_type("geometry_msgs/msg/Twist") is None  # ROS 1 knows two-part names only


def test_one_lookup_any_case_with_a_suggestion():
    assert profile_named(" Jazzy ") is PROFILES["jazzy"] and profile_named(PROFILES["noetic"]) is PROFILES["noetic"]
    with pytest.raises(ConfigError, match=r"unknown ROS profile 'hunble'; allowed: 'humble', 'jazzy', 'noetic'\. Did you mean 'humble'\?"):
        profile_named("hunble")
    with pytest.raises(ConfigError, match="unknown ROS profile 2"):
        profile_named(2)


def test_one_error_type_under_turtlelab_error():
    from turtlelab.robot import MessageError as robot_error
    from turtlelab.sim import rosbridge

    assert issubclass(MessageError, TurtlelabError) and issubclass(MessageError, ValueError)
    assert robot_error is MessageError and rosbridge.MessageError is MessageError


# ----- the layer rule -------------------------------------------------------------------------------------------
def test_the_wire_format_depends_on_neither_backend():
    package = pathlib.Path(turtlelab.__file__).parent / "ros"
    for path in package.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                module = "." * node.level + (node.module or "")
                assert not module.lstrip(".").split(".")[0] in {"sim", "robot", "roslibpy", "websockets"}, (path.name, module)
                assert not (node.level == 0 and module.startswith(("turtlelab.sim", "turtlelab.robot"))), (path.name, module)
            if isinstance(node, ast.Import):
                assert not any(a.name.split(".")[0] in {"roslibpy", "websockets"} or a.name.startswith(("turtlelab.sim", "turtlelab.robot")) for a in node.names), path.name
    code = "import sys, turtlelab.ros.messages, turtlelab.ros.definitions; print(sorted(m for m in sys.modules if m.split('.')[0] in ('roslibpy', 'websockets') or m.startswith(('turtlelab.sim', 'turtlelab.robot'))))"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip() == "[]"
