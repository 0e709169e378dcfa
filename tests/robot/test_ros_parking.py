"""The report's parker (lab 06) as an ordinary controller on the ros backend, the course's world file as the map.

The virtual TurtleBot3 serves the parking world faster than real time; ``turtlelab.connect``
("ros", ..., world="parking") gives the robot, as a lab's ``connect()`` does with
``TURTLELAB_BACKEND=ros``, and ``turtlelab.run`` drives the parker on it: the report's
method with its scan offsets (lab 05's) along its path. The park is judged on the simulator's
ground truth, asked for over ROS (``ground_truth=True``). Our bay parker parks over ROS in
lab 06, run by hand and by ``benchmarks/bench_labs_ros.py``; here it parks through a ROS 2 TurtleBot3's command path
(the firmware of the virtual robot: truncation to 0.01 m/s and 0.01 rad/s, the clamps) on the
simulator backend, where nothing else differs: the commands it ends its approach with must
not fall below what the robot resolves.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import turtlelab
from turtlelab import run

pytest.importorskip("roslibpy", reason="the ros backend needs roslibpy (the ros extra)")
pytest.importorskip("websockets", reason="the virtual TurtleBot3 needs websockets (the ros extra)")
from turtlelab.robot import SimulatorOptionWarning  # noqa: E402
from turtlelab.ros.profiles import profile_named  # noqa: E402
from turtlelab.sim.firmware import Firmware  # noqa: E402
from turtlelab.sim.parking import judge_parking, make_parker  # noqa: E402
from turtlelab.sim.server import VirtualTurtleBot  # noqa: E402

WORLD = turtlelab.load_world("parking")


def park_over_ros(method, rate):
    parker = make_parker(method, WORLD)
    with VirtualTurtleBot(world="parking", profile="humble", port=0, seed=1, real_time_factor=rate) as bot:
        with pytest.warns(SimulatorOptionWarning):
            robot = turtlelab.connect("ros", port=bot.port, world="parking", ground_truth=True)
        try:
            assert robot.follows_sim_time and turtlelab.sim_world(robot) is robot.world
            with robot:
                trace = run(robot, parker, dt_s=0.1, max_time_s=60.0, stop_on_collision=True)
        finally:
            robot.close()
        np.testing.assert_allclose(trace.truth[-1], bot.true_pose(), atol=0.01)  # the truth over ROS is the simulator's
    outcome = judge_parking(trace, WORLD, method=method, desired_path=parker.path if method != "bay" else None)
    return trace, outcome, parker


def test_the_reports_parker_steers_on_its_offsets_into_the_bay_over_ros():
    trace, outcome, parker = park_over_ros("report", 4.0)
    assert trace.events_of("done") and [e.kind for e in trace.events_of("waypoint")] == ["waypoint", "waypoint"]
    offsets_m = np.array([o for _, o, _ in parker.offsets])
    assert np.any(offsets_m != 0.0)  # the box and the post entered the search box: the offsets steered
    assert outcome.parked and not outcome.collided and outcome.min_clearance_m > 0
    # its heading ends near the 10 degree tolerance (on the simulator too, half of the perturbed cases fail)
    assert abs(outcome.heading_error_rad) < math.radians(15)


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
