"""On the ros backend there is no simulated world; a world file is still the map of the room."""

from __future__ import annotations

import numpy as np
from ros_fakes import FakeLink

import turtlelab
from turtlelab.robot import RosRobot


def test_a_real_robot_has_no_simulated_world_but_reads_the_map():
    room = turtlelab.load_world("square")
    robot = RosRobot(FakeLink(), connect_timeout_s=2.0, start=room.start_pose)
    try:
        assert robot.true_pose() is None and turtlelab.sim_world(robot) is None
        # odometry is reported in the map's frame, from the start pose the map gives
        assert np.allclose(robot.odometry().pose, room.start_pose, atol=1e-9)
    finally:
        robot.close()
