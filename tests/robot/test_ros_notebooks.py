"""Every lab runs unchanged on the ros backend, against the virtual TurtleBot3 in simulated time (ROS 2).

Each lab runs under nbval in a fresh kernel with only the environment switched (see
``ros_labs.py``). The virtual robot runs faster than real time and publishes /clock; the ros
backend follows it, so the labs' runs, sleeps and safety limits are in the robot's time.
Which world, profile and rate each lab runs with, and why: ``ros_lab_table.py`` (the
benchmark ``benchmarks/bench_labs_ros.py`` runs the same table). Lab 06 is run by hand and by
the benchmark, not here: the table says why. The labs that drive run on Noetic as well:
``test_ros_notebooks_noetic.py``.
"""

from __future__ import annotations

import pytest

pytest.importorskip("roslibpy", reason="the ros backend needs roslibpy (the ros extra)")
pytest.importorskip("nbval", reason="notebooks run under nbval (the test extra)")
from ros_lab_table import ROS2_LABS  # noqa: E402
from ros_labs import check_lab  # noqa: E402

pytestmark = pytest.mark.slow  # whole labs over ROS: the full suite runs them, the newest interpreter's unit run does not


@pytest.mark.parametrize("name", ROS2_LABS)
def test_lab_runs_unchanged_on_the_ros_backend(name, tmp_path):
    lab = ROS2_LABS[name]
    check_lab(name, lab.world, tmp_path, profile=lab.profile, real_time_factor=lab.real_time_factor, ground_truth=lab.ground_truth, connects=lab.connects)
