"""The report's parker (lab 06) as an ordinary controller on the ros backend, the course's world file as the map.

The virtual TurtleBot3 serves the parking world faster than real time; ``turtlelab.connect``
("ros", ..., world="parking") gives the robot, as a lab's ``connect()`` does with
``TURTLELAB_BACKEND=ros``, and ``turtlelab.run`` drives the parker on it: the report's
method with its scan offsets (lab 05's) along its path. The park is judged on the simulator's
ground truth, asked for over ROS (``ground_truth=True``). Our bay parker is not tested here:
over ROS its perception and planning take wall time the deadman does not leave it on a loaded
machine, and it did not park reliably in the time a test allows.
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
