"""The labs that drive (02-04, 07; 06 in test_ros_notebooks_parking.py), on the ros backend against a Noetic (ROS 1) virtual TurtleBot3 in simulated time.

As ``test_ros_notebooks.py`` (its own file, so the suite's two workers share the labs):
ROS 1 messages and stamps, the firmware's 0.5 s command timeout (in the robot's time too).
"""

from __future__ import annotations

import pytest

pytest.importorskip("roslibpy", reason="the ros backend needs roslibpy (the ros extra)")
pytest.importorskip("nbval", reason="notebooks run under nbval (the test extra)")
from ros_lab_table import NOETIC_LABS  # noqa: E402
from ros_labs import check_lab  # noqa: E402

pytestmark = pytest.mark.slow  # whole labs over ROS: the full suite runs them, the newest interpreter's unit run does not


@pytest.mark.parametrize("name", [name for name in NOETIC_LABS if name != "06_parking.ipynb"])
def test_lab_runs_unchanged_on_noetic(name, tmp_path):
    lab = NOETIC_LABS[name]
    check_lab(name, lab.world, tmp_path, profile=lab.profile, real_time_factor=lab.real_time_factor, ground_truth=lab.ground_truth)
