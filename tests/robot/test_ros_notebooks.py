"""Every lab runs unchanged on the ros backend, against the virtual TurtleBot3 in simulated time (ROS 2).

Each lab runs under nbval in a fresh kernel with only the environment switched (see
``ros_labs.py``). The virtual robot runs faster than real time and publishes /clock; the ros
backend follows it, so the labs' runs, sleeps and safety limits are in the robot's time.

``ROS2_LABS``: lab -> (world served, profile, real-time factor, ground truth over ROS).
The rate is as high as the lab's controller leaves it time to think: the mapping lab's scan
matching and the bay parker's planning take wall time, rate times as much of the robot's, and
the deadman stops a robot whose program is silent for 0.5 s of its time. Ground truth is
served where the lab's guarded judgements hold over ROS too; elsewhere (lab 01's scan-to-wall
check, lab 04's EKF bounds, tuned on the simulator backend's zero latency) they are skipped as
on a real robot. Labs 06 and 07 are not in the table: lab 06's five parking runs take about
220 s of the robot's time and lab 07's scan matching allows at most twice real time, beyond
the suite's budget; lab 06's two parkers run over ROS in ``test_ros_parking.py``.
The labs that drive run on Noetic as well: ``test_ros_notebooks_noetic.py``.
"""

from __future__ import annotations

import pytest

pytest.importorskip("roslibpy", reason="the ros backend needs roslibpy (the ros extra)")
pytest.importorskip("nbval", reason="notebooks run under nbval (the test extra)")
from ros_labs import check_lab  # noqa: E402

pytestmark = pytest.mark.slow  # whole labs over ROS: the full suite runs them, the newest interpreter's unit run does not

ROS2_LABS = {
    "01_frames.ipynb": ("square", "jazzy", 4.0, False),
    "02_move_to.ipynb": ("empty", "humble", 2.0, True),
    "03_square.ipynb": ("square", "jazzy", 2.0, True),
    "04_ekf.ipynb": ("square", "humble", 4.0, False),
    "05_scan_offsets.ipynb": ("empty", "humble", 4.0, False),
}


@pytest.mark.parametrize("name", ROS2_LABS)
def test_lab_runs_unchanged_on_the_ros_backend(name, tmp_path):
    world, profile, rate, truth = ROS2_LABS[name]
    # lab 05 computes on scans of hand-placed posts (SimRobot worlds of its own) and drives no robot
    check_lab(name, world, tmp_path, profile=profile, real_time_factor=rate, ground_truth=truth, connects=name != "05_scan_offsets.ipynb")
