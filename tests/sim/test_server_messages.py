"""Every message the virtual TurtleBot3 sends has exactly the official fields, per distribution.

The oracle is the rosbags typestores (the official noetic, humble and jazzy definitions),
independent of the hand-written definitions the server uses. Also checked here: the
TurtleBot3's quirks in the values, and the ``turtlelab serve`` command end to end.

Nothing here depends on timing: each test waits for the messages it needs, with timeouts
generous enough for a loaded machine. Servers that only have to show their messages run
faster than real time, so the 1 Hz battery does not keep the suite waiting.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("websockets")
rosbags_typesys = pytest.importorskip("rosbags.typesys")

from websockets.sync.client import connect  # noqa: E402

from turtlelab.ros.definitions import MESSAGES, default_message, populate  # noqa: E402
from turtlelab.ros.profiles import PROFILES  # noqa: E402
from turtlelab.sim.server import VirtualTurtleBot  # noqa: E402

STORES = {"noetic": "ROS1_NOETIC", "humble": "ROS2_HUMBLE", "jazzy": "ROS2_JAZZY"}
TOPICS = {
    "/scan": "sensor_msgs/msg/LaserScan",
    "/odom": "nav_msgs/msg/Odometry",
    "/imu": "sensor_msgs/msg/Imu",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/battery_state": "sensor_msgs/msg/BatteryState",
    "/sim/ground_truth": "nav_msgs/msg/Odometry",
}
TIMEOUT_S = 10.0  # how long anything may take on a loaded machine before a test gives up
FAST = 5.0  # real_time_factor of servers whose timing is not under test
_INTS = {"int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "byte", "char"}


def typestore(profile: str):
    return rosbags_typesys.get_typestore(getattr(rosbags_typesys.Stores, STORES[profile]))


def check_shape(value, type_name: str, store, ros1: bool, path: str = "msg") -> None:
    """Assert that JSON ``value`` has exactly the fields of ``type_name`` in ``store``, each of its kind."""
    if type_name == "builtin_interfaces/msg/Time":
        keys = {"secs", "nsecs"} if ros1 else {"sec", "nanosec"}
        assert isinstance(value, dict) and set(value) == keys, f"{path}: time must be {keys}, got {value!r}"
        assert all(isinstance(v, int) for v in value.values()), path
        return
    # rosbags gives empty messages one placeholder member, which rosbridge's JSON does not carry
    fields = [f for f in store.fielddefs[type_name][1] if f[0] != "structure_needs_at_least_one_member"]
    assert isinstance(value, dict), f"{path}: expected an object for {type_name}"
    assert set(value) == {name for name, _ in fields}, f"{path}: fields {sorted(value)} != {[n for n, _ in fields]}"
    for name, (node_type, detail) in fields:
        check_field(value[name], node_type.name, detail, store, ros1, f"{path}.{name}")


def check_field(value, node: str, detail, store, ros1: bool, path: str) -> None:
    if node == "NAME":
        check_shape(value, detail, store, ros1, path)
    elif node == "BASE":
        base = detail[0]
        if base in ("float32", "float64"):
            assert value is None or (isinstance(value, float) and math.isfinite(value)), f"{path}: {value!r} is no float"
        elif base in _INTS:
            assert isinstance(value, int) and not isinstance(value, bool), f"{path}: {value!r} is no int"
        elif base == "bool":
            assert isinstance(value, bool), f"{path}: {value!r} is no bool"
        elif base == "string":
            assert isinstance(value, str), f"{path}: {value!r} is no string"
        else:  # pragma: no cover - a type the server does not send
            raise AssertionError(f"{path}: unexpected base type {base}")
    elif node in ("ARRAY", "SEQUENCE"):
        (inner_node, inner_detail), size = detail
        assert isinstance(value, list), f"{path}: expected a list"
        if node == "ARRAY":
            assert len(value) == size, f"{path}: a fixed array of {size}, got {len(value)}"
        for i, item in enumerate(value):
            check_field(item, inner_node.name, inner_detail, store, ros1, f"{path}[{i}]")
    else:  # pragma: no cover
        raise AssertionError(f"{path}: unexpected node {node}")


@contextlib.contextmanager
def subscribed(bot, *topics):
    with connect(bot.url, open_timeout=TIMEOUT_S) as ws:
        for topic in topics:
            ws.send(json.dumps({"op": "subscribe", "topic": topic}))
        yield ws


def first_messages(bot, topics, timeout_s=TIMEOUT_S) -> dict[str, dict]:
    got: dict[str, dict] = {}
    with subscribed(bot, *topics) as ws:
        end = time.monotonic() + timeout_s
        while set(got) != set(topics):
            message = json.loads(ws.recv(timeout=max(end - time.monotonic(), 0.001)))
            got.setdefault(message["topic"], message["msg"])
    return got


@pytest.mark.parametrize("profile", ["noetic", "humble", "jazzy"])
def test_every_topic_matches_the_official_definition(profile):
    store = typestore(profile)
    with VirtualTurtleBot("square", profile=profile, seed=2, port=0, real_time_factor=FAST) as bot:
        messages = first_messages(bot, list(TOPICS))
    for topic, type_name in TOPICS.items():
        check_shape(messages[topic], type_name, store, ros1=profile == "noetic", path=topic)


@pytest.mark.parametrize("profile", ["noetic", "humble", "jazzy"])
def test_hand_written_definitions_match_the_official_ones(profile):
    """The server's own definitions (used to check what clients publish) agree with the typestore."""
    store = typestore(profile)
    # /rosout's type is the distribution's own; Noetic's store lacks tf2_msgs (the server registers its one-line .msg)
    elsewhere = {"rcl_interfaces/Log", "tf2_msgs/TFMessage"} if profile == "noetic" else {"rosgraph_msgs/Log"}
    for short in MESSAGES:
        package, name = short.split("/")
        if short in elsewhere:
            assert f"{package}/msg/{name}" not in store.fielddefs, f"{short} is in the {profile} store after all: check it"
            continue
        check_shape(default_message(short, PROFILES[profile]), f"{package}/msg/{name}", store, profile == "noetic", short)


def test_cmd_vel_types_per_profile_match_the_official_ones():
    for profile, type_name in (("noetic", "geometry_msgs/msg/Twist"), ("humble", "geometry_msgs/msg/Twist"), ("jazzy", "geometry_msgs/msg/TwistStamped")):
        store = typestore(profile)
        short = type_name.replace("/msg/", "/")
        check_shape(populate({}, short, PROFILES[profile]), type_name, store, profile == "noetic", short)


def test_lds01_scan_conventions():
    with VirtualTurtleBot("square", profile="humble", seed=3, port=0) as bot:
        scan = first_messages(bot, ["/scan"])["/scan"]
    assert scan["header"]["frame_id"] == "base_scan"
    assert len(scan["ranges"]) == len(scan["intensities"]) == 360
    assert scan["angle_min"] == 0.0
    assert scan["angle_increment"] == float(__import__("numpy").float32(2 * math.pi / 360))  # float32, as on the wire
    assert scan["angle_increment"] != 2 * math.pi / 360
    assert scan["angle_max"] == pytest.approx(2 * math.pi, rel=1e-6)  # the driver's 2 pi, not 359 degrees
    assert (scan["range_min"], scan["range_max"]) == pytest.approx((0.12, 3.5), rel=1e-6)
    assert scan["scan_time"] == pytest.approx(0.2, rel=1e-6)
    valid = [r for r in scan["ranges"] if r != 0.0]
    assert valid and all(0.12 <= r <= 3.5 for r in valid)  # invalid beams read 0.0


@pytest.mark.parametrize("profile", ["noetic", "humble"])
def test_joint_state_velocity_units_and_battery_percentage(profile):
    with VirtualTurtleBot("empty", profile=profile, noise=False, seed=1, port=0, real_time_factor=FAST) as bot:
        with subscribed(bot, "/joint_states", "/battery_state") as ws:
            command = json.dumps({"op": "publish", "topic": "/cmd_vel", "msg": {"linear": {"x": 0.1}}})
            joints = battery = None
            end = time.monotonic() + TIMEOUT_S
            while joints is None or battery is None:
                if joints is None:  # a client keeps commanding, or the noetic firmware stops after 0.5 s
                    ws.send(command)
                message = json.loads(ws.recv(timeout=max(end - time.monotonic(), 0.001)))
                if message["topic"] == "/joint_states" and message["msg"]["velocity"][0] > 0:
                    joints = message["msg"]
                if message["topic"] == "/battery_state":
                    battery = message["msg"]
    assert joints["name"] == ["wheel_left_joint", "wheel_right_joint"]
    if profile == "noetic":
        assert joints["velocity"] == pytest.approx([0.1 / 0.033] * 2)  # rad/s
        assert battery["percentage"] == pytest.approx(battery["voltage"] / 11.1, rel=1e-6)
    else:
        assert joints["velocity"] == pytest.approx([0.1] * 2)  # m/s: the ROS 2 firmware's quirk
        assert 1.0 < battery["percentage"] <= 100.0


def test_odometry_and_ground_truth_agree_on_a_perfect_robot():
    by_stamp: dict[tuple, dict] = {}
    with VirtualTurtleBot("square", profile="humble", noise=False, seed=1, port=0) as bot:
        with subscribed(bot, "/odom", "/sim/ground_truth") as ws:
            ws.send(json.dumps({"op": "publish", "topic": "/cmd_vel", "msg": {"linear": {"x": 0.1}, "angular": {"z": 0.5}}}))
            end = time.monotonic() + TIMEOUT_S
            pair = None
            while pair is None:
                message = json.loads(ws.recv(timeout=max(end - time.monotonic(), 0.001)))
                msg = message["msg"]
                if msg["twist"]["twist"]["angular"]["z"] > 0:
                    stamp = (msg["header"]["stamp"]["sec"], msg["header"]["stamp"]["nanosec"])
                    by_stamp.setdefault(stamp, {})[message["topic"]] = msg
                    if len(by_stamp[stamp]) == 2:
                        pair = by_stamp[stamp]
    odom, truth = pair["/odom"], pair["/sim/ground_truth"]  # published together at one instant
    assert (odom["header"]["frame_id"], truth["header"]["frame_id"]) == ("odom", "world")
    q = odom["pose"]["pose"]["orientation"]
    assert q["x"] == q["y"] == 0.0 and math.hypot(q["z"], q["w"]) == pytest.approx(1.0)
    assert 2 * math.atan2(q["z"], q["w"]) > 0.0 and odom["twist"]["twist"]["angular"]["z"] == pytest.approx(0.5)
    for part in ("position", "orientation"):
        assert odom["pose"]["pose"][part] == pytest.approx(truth["pose"]["pose"][part])


def test_serve_command_end_to_end():
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    process = subprocess.Popen(
        [sys.executable, "-m", "turtlelab.cli", "serve", "--world", "parking", "--profile", "jazzy", "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        env=env,
    )
    try:
        line = process.stdout.readline()
        assert "virtual TurtleBot3 (jazzy, world parking) on ws://127.0.0.1:" in line
        url = line.split(" on ")[1].split(";")[0]
        with connect(url, open_timeout=TIMEOUT_S) as ws:
            ws.send(json.dumps({"op": "call_service", "service": "/rosapi/topic_type", "args": {"topic": "/cmd_vel"}}))
            assert json.loads(ws.recv(timeout=TIMEOUT_S))["values"] == {"type": "geometry_msgs/msg/TwistStamped"}
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=10) == 0
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        process.stdout.close()
