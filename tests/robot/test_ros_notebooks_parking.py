"""Lab 06 on the ros backend, against the virtual TurtleBot3 at twice real time (ROS 2, and ROS 1: Noetic).

As ``test_ros_notebooks.py`` (its own file, so the suite's two workers share the labs): the
lab's four parks drive the robot over ROS, each judged on the simulator's ground truth asked
for over ROS; the docking scenarios and the sweep stay on the simulator, as the lab says.
Over ROS each command lands a control period or so after the odometry it answers, and the lab
judges the report's parks there with a heading tolerance that says so (20 deg, not the task's
10); the rate is the one a loaded machine keeps up with (``ros_lab_table.py`` says why).
"""

from __future__ import annotations

import pytest

pytest.importorskip("roslibpy", reason="the ros backend needs roslibpy (the ros extra)")
pytest.importorskip("nbval", reason="notebooks run under nbval (the test extra)")
from ros_lab_table import NOETIC_LABS, ROS2_LABS  # noqa: E402
from ros_labs import check_lab  # noqa: E402

pytestmark = pytest.mark.slow  # whole labs over ROS: the full suite runs them, the newest interpreter's unit run does not


# Noetic's lab 06 sits here, not in test_ros_notebooks_noetic.py: the suite's workers take a file each,
# and the two parking labs (about a minute each) make a file as long as either of the other two
@pytest.mark.parametrize("table", [ROS2_LABS, NOETIC_LABS], ids=["ros2", "noetic"])
def test_the_parking_lab_runs_unchanged_on_the_ros_backend(table, tmp_path):
    name = "06_parking.ipynb"
    lab = table[name]
    check_lab(name, lab.world, tmp_path, profile=lab.profile, real_time_factor=lab.real_time_factor, ground_truth=lab.ground_truth)
