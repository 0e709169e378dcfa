"""The labs that drive, on the ros backend against a Noetic (ROS 1) virtual TurtleBot3 in simulated time.

As ``test_ros_notebooks.py`` (its own file, so the suite's two workers share the labs):
ROS 1 messages and stamps, the firmware's 0.5 s command timeout (in the robot's time too).
"""

from __future__ import annotations

import pytest

pytest.importorskip("roslibpy", reason="the ros backend needs roslibpy (the ros extra)")
pytest.importorskip("nbval", reason="notebooks run under nbval (the test extra)")
from ros_labs import check_lab  # noqa: E402

pytestmark = pytest.mark.slow  # whole labs over ROS: the full suite runs them, the newest interpreter's unit run does not

NOETIC_LABS = {
    "02_move_to.ipynb": ("empty", 4.0, True),
    "03_square.ipynb": ("square", 4.0, True),
}


@pytest.mark.parametrize("name", NOETIC_LABS)
def test_lab_runs_unchanged_on_noetic(name, tmp_path):
    world, rate, truth = NOETIC_LABS[name]
    check_lab(name, world, tmp_path, profile="noetic", real_time_factor=rate, ground_truth=truth)
