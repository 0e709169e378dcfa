"""Every lab runs unchanged on the ros backend, against the virtual TurtleBot3 in simulated time (ROS 2).

Each lab runs under nbval in a fresh kernel with only the environment switched (see
``ros_labs.py``). The virtual robot runs faster than real time and publishes /clock; the ros
backend follows it, so the labs' runs, sleeps and safety limits are in the robot's time.
Which world, profile and rate each lab runs with, and why: ``ros_lab_table.py`` (the
benchmark ``benchmarks/bench_labs_ros.py`` runs the same table). The labs that drive (02-04, 06,
07) run on Noetic as well: ``test_ros_notebooks_noetic.py`` and ``test_ros_notebooks_parking.py``. Labs 01 and 03 run with the LDS-02: a lab passes only
if nothing in it assumes 360 beams, 1 deg steps, 5 Hz or a 3.5 m range.
"""

from __future__ import annotations

import pytest

pytest.importorskip("roslibpy", reason="the ros backend needs roslibpy (the ros extra)")
pytest.importorskip("nbval", reason="notebooks run under nbval (the test extra)")
from ros_lab_table import ROS2_LABS  # noqa: E402
from ros_labs import check_lab  # noqa: E402

pytestmark = pytest.mark.slow  # whole labs over ROS: the full suite runs them, the newest interpreter's unit run does not


# lab 06, the costliest, runs from a file of its own (test_ros_notebooks_parking.py): the suite's
# workers take a file each, and this one's five labs already cost about four minutes of one
@pytest.mark.parametrize("name", [name for name in ROS2_LABS if name != "06_parking.ipynb"])
def test_lab_runs_unchanged_on_the_ros_backend(name, tmp_path):
    lab = ROS2_LABS[name]
    check_lab(name, lab.world, tmp_path, profile=lab.profile, real_time_factor=lab.real_time_factor, ground_truth=lab.ground_truth, connects=lab.connects, lidar=lab.lidar)
