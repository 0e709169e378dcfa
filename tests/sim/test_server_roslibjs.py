"""A second, independent client drives the virtual TurtleBot3: roslib (JavaScript) under Node.

The client (tests/js/roslib_client.mjs) asks rosapi for the type of /cmd_vel, subscribes to
/scan and drives forward at 0.1 m/s for 1 s. Install its one dependency first with
``npm ci --prefix tests/js``; without Node or that install the test is skipped, saying which.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("websockets")

from turtlelab.sim.server import VirtualTurtleBot  # noqa: E402

JS_DIR = Path(__file__).resolve().parent.parent / "js"
NODE = shutil.which("node")

pytestmark = [
    pytest.mark.skipif(NODE is None, reason="Node.js is not installed (node >= 20 runs the roslib client)"),
    pytest.mark.skipif(
        not (JS_DIR / "node_modules" / "roslib" / "package.json").is_file(),
        reason="roslib is not installed for the JavaScript client: run `npm ci --prefix tests/js`",
    ),
]


@pytest.mark.parametrize(
    "profile, cmd_type",
    [("humble", "geometry_msgs/msg/Twist"), ("jazzy", "geometry_msgs/msg/TwistStamped"), ("noetic", "geometry_msgs/Twist")],
)
def test_roslib_subscribes_to_scan_and_drives_cmd_vel(profile, cmd_type):
    with VirtualTurtleBot("square", profile=profile, noise=False, seed=1, port=0) as bot:
        start = bot.true_pose()
        result = subprocess.run(
            [NODE, str(JS_DIR / "roslib_client.mjs"), bot.url], capture_output=True, text=True, timeout=30, cwd=JS_DIR
        )
        assert result.returncode == 0, result.stderr
        seen = json.loads(result.stdout.strip().splitlines()[-1])
        moved = bot.true_pose() - start
        command_after_exit = bot.command()
        if profile == "noetic":
            time.sleep(0.7)  # the ROS 1 firmware's 0.5 s cmd_vel timeout
        command_later = bot.command()

    assert seen["cmdType"] == cmd_type
    assert seen["scans"] >= 2 and set(seen["beams"]) == {360}
    assert seen["angleIncrement"] == float(np.float32(2 * math.pi / 360))
    assert seen["published"] == 10
    # about 1 s at 0.1 m/s straight ahead (the square world starts facing +x)
    assert 0.06 < moved[0] < 0.16 and abs(moved[1]) < 1e-6
    assert command_after_exit == (0.1, 0.0)
    # ROS 2: the robot keeps driving after its client is gone; noetic stops by itself
    assert command_later == ((0.0, 0.0) if profile == "noetic" else (0.1, 0.0))
