"""The bay parker (lab 06) through a ROS 2 TurtleBot3's command path.

Both parkers park over ROS in lab 06, in CI (``test_ros_notebooks.py``: the virtual TurtleBot3
at twice real time, each park judged on the simulator's ground truth asked for over ROS). Here
the bay parker parks through the firmware of the virtual robot (truncation to 0.01 m/s and
0.01 rad/s, the clamps) on the simulator backend, where nothing else differs: the commands it
ends its approach with must not fall below what the robot resolves.
"""

from __future__ import annotations

import pytest

import turtlelab
from turtlelab import run

pytest.importorskip("roslibpy", reason="the ros backend needs roslibpy (the ros extra)")
from turtlelab.ros.profiles import profile_named  # noqa: E402
from turtlelab.sim.firmware import Firmware  # noqa: E402
from turtlelab.sim.parking import judge_parking, make_parker  # noqa: E402

WORLD = turtlelab.load_world("parking")


@pytest.mark.parametrize("seed", [0, 1])
def test_the_bay_parker_parks_through_a_ros2_turtlebots_command_resolution(seed):
    firmware, parker = Firmware(profile_named("humble")), make_parker("bay", WORLD)

    def through_the_firmware(obs):
        command = parker(obs)
        return None if command is None else firmware.execute(*command)

    with turtlelab.connect("sim", world="parking", seed=seed) as robot:
        trace = run(robot, through_the_firmware, dt_s=0.1, max_time_s=60.0, stop_on_collision=True)
    outcome = judge_parking(trace, WORLD, method="bay")
    # v = k_x x_R below 0.01 m/s truncates to zero: a parker that creeps that slowly stands short of its pre-dock pose
    assert outcome.success, outcome.row()
    assert [name for _, name in parker.phases][-1] == "done" and outcome.duration_s < 45.0
