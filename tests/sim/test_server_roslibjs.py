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


def wait_for(condition, what: str, timeout_s: float = 10.0) -> None:
    """Poll ``condition()`` until it holds; fail naming ``what`` after ``timeout_s``."""
    end = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > end:
            raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")
        time.sleep(0.005)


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
        # the session ends once the server has handled every frame the client sent
        wait_for(lambda: bot.client_count == 0, "the server to close roslib's session")
        command_after_exit = bot.command()
        # noetic: the ROS 1 firmware stops 0.5 s after the last command; ROS 2 robots drive on
        wait_for(lambda: bot.command() == (0.0, 0.0) or profile != "noetic", "the noetic robot to stop")
        wait_for(lambda: bot.true_pose()[0] - start[0] > 0.04, "the robot to drive 4 cm")
        moved, driven_for_at_most_s = bot.true_pose() - start, bot.sim_time()

    assert seen["cmdType"] == cmd_type
    assert seen["scans"] >= 2 and set(seen["beams"]) == {360}
    assert seen["angleIncrement"] == float(np.float32(2 * math.pi / 360))
    assert seen["published"] == 10
    # straight ahead (the square world starts facing +x), never faster than the 0.1 m/s sent
    assert abs(moved[1]) < 1e-6 and abs(moved[2]) < 1e-9
    assert moved[0] <= 0.1 * driven_for_at_most_s + 1e-9
    if profile != "noetic":  # ROS 2: the robot keeps driving after its client is gone
        assert command_after_exit == bot.command() == (0.1, 0.0)
