"""Foxglove's way onto the virtual TurtleBot3, done under Node with the libraries Foxglove's RosbridgePlayer uses.

The client (tests/js/foxglove_client.mjs) asks rosapi for ``topics_and_raw_types`` and parses every
definition with @foxglove/rosmsg, decides ROS 1 or 2 by the type of /rosout, asks for the nodes and
their details, and reads /scan and /odom three ways: ``cbor-raw`` (the serialised bytes read by
@foxglove/rosmsg-serialization or @foxglove/rosmsg2-serialization), ``cbor`` and JSON. The three must
agree message for message. Foxglove itself is not run. ``npm ci --prefix tests/js`` installs the client.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from pathlib import Path

import pytest

pytest.importorskip("websockets")
typesys = pytest.importorskip("rosbags.typesys", reason="the definitions oracle and cbor-raw need rosbags (the test extra)")
pytest.importorskip("cbor2")

from turtlelab.sim.server import VirtualTurtleBot  # noqa: E402

JS_DIR = Path(__file__).resolve().parent.parent / "js"
NODE = shutil.which("node")
STORES = {"noetic": typesys.Stores.ROS1_NOETIC, "humble": typesys.Stores.ROS2_HUMBLE, "jazzy": typesys.Stores.ROS2_JAZZY}

pytestmark = [
    pytest.mark.skipif(NODE is None, reason="Node.js is not installed (node >= 20 runs the Foxglove-path client)"),
    pytest.mark.skipif(
        not (JS_DIR / "node_modules" / "@foxglove" / "rosmsg2-serialization" / "package.json").is_file(),
        reason="the Foxglove libraries are not installed for the JavaScript client: run `npm ci --prefix tests/js`",
    ),
]


def _stamp_ns(stamp: dict) -> int:
    """A stamp in any spelling: {sec, nanosec} (ROS 2), {secs, nsecs} (rosbridge ROS 1), {sec, nsec} (the ROS 1 reader)."""
    sec = stamp.get("sec", stamp.get("secs"))
    nsec = stamp.get("nanosec", stamp.get("nsec", stamp.get("nsecs")))
    return sec * 1_000_000_000 + nsec


def _without_stamp(message: dict) -> dict:
    header = dict(message["header"])
    header.pop("stamp")
    return {**message, "header": header}


@pytest.fixture(scope="module", params=["noetic", "humble", "jazzy"])
def seen(request):
    profile = request.param
    # in a corner of the 4 m room, the far walls lie beyond the LiDAR's 3.5 m: invalid beams, NaN as an LDS-02 reads them
    with VirtualTurtleBot("empty", start=(0.3, 0.3, 0.0), profile=profile, seed=2, port=0, invalid_range_m=math.nan) as bot:
        result = subprocess.run([NODE, str(JS_DIR / "foxglove_client.mjs"), bot.url], capture_output=True, text=True, timeout=40, cwd=JS_DIR)
    assert result.returncode == 0, result.stderr
    return profile, json.loads(result.stdout.strip().splitlines()[-1])


def test_the_ros_version_is_told_by_the_type_of_rosout(seen):
    profile, out = seen
    types = dict(zip(out["topics"], out["types"]))
    assert out["rosVersion"] == (1 if profile == "noetic" else 2)
    assert types["/rosout"] == ("rosgraph_msgs/Log" if profile == "noetic" else "rcl_interfaces/msg/Log")
    # rosbridge's node publishes it: the line it logs when a client connects, read from cbor-raw bytes
    line = out["rosout"][0]
    assert line["name"] == "rosbridge_websocket" and line["msg"].startswith("Client connected.")
    assert line["level"] == (2 if profile == "noetic" else 20)  # INFO on each


def test_every_definition_parses_and_matches_the_typestore(seen):
    profile, out = seen
    store = typesys.get_typestore(STORES[profile])
    assert {"/scan", "/odom", "/imu", "/cmd_vel", "/rosout"} <= set(out["fields"])
    for topic, type_name in zip(out["topics"], out["types"]):
        package, _, name = type_name.rpartition("/")
        official = store.fielddefs[f"{package.split('/')[0]}/msg/{name}"][1]
        # the parsed root type's field names, in order, are the official message's
        assert [f.split(" ")[1] for f in out["fields"][topic]] == [field for field, _ in official], topic


def test_the_graph_names_its_nodes_and_what_each_does(seen):
    _, out = seen
    nodes = out["nodes"]
    assert set(nodes) == {"/rosbridge_websocket", "/rosapi", "/virtual_turtlebot3"}
    robot = nodes["/virtual_turtlebot3"]
    assert {"/scan", "/odom", "/imu"} <= set(robot["publishing"]) and robot["subscribing"] == ["/cmd_vel", "/sim/place"]
    assert robot["services"] == ["/sim/reset"]
    assert {"/rosapi/topics_and_raw_types", "/rosapi/nodes", "/rosapi/node_details"} <= set(nodes["/rosapi"]["services"])
    assert "/rosout" in nodes["/rosbridge_websocket"]["publishing"]
    assert "unknown node '/no_such_node'" in out["unknownNode"]


def test_a_laserscan_read_from_cbor_raw_bytes_equals_the_json_one(seen):
    profile, out = seen
    assert out["rawReceipt"]["keys"] == ["bytes", "nsecs", "secs"]
    assert len(out["scans"]) == 2
    for scan in out["scans"]:
        raw, cbor, plain = scan["raw"], scan["cbor"], scan["json"]
        assert _stamp_ns(raw["header"]["stamp"]) == _stamp_ns(cbor["header"]["stamp"]) == _stamp_ns(plain["header"]["stamp"])
        # every field, float32 for float32: NaN is null in each (JSON has no NaN)
        assert _without_stamp(raw) == _without_stamp(cbor) == _without_stamp(plain)
        assert len(plain["ranges"]) == 360 and None in plain["ranges"] and raw["ranges"].index(None) == plain["ranges"].index(None)
        assert raw["header"]["frame_id"] == "base_scan"


def test_odometry_read_from_cbor_raw_bytes_equals_the_json_one(seen):
    _, out = seen
    for odom in out["odoms"]:
        raw, cbor, plain = odom["raw"], odom["cbor"], odom["json"]
        assert _without_stamp(raw) == _without_stamp(cbor) == _without_stamp(plain)
        assert raw["child_frame_id"] == "base_footprint" and len(raw["pose"]["covariance"]) == 36
