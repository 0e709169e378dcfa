"""The labs that read scans, on the ros backend against a virtual TurtleBot3 with the LDS-02 (LD08).

As ``test_ros_notebooks.py`` (see ``ros_labs.py``), with the LiDAR a Burger ships with since
about 2022: 240-260 beams a revolution, a 5-6 Hz rate that wobbles, NaN for no return, and
the LD08 driver's LaserScan header (0-100 m). A lab passes only if nothing in it assumes 360
beams, 1 deg steps, 5 Hz or a 3.5 m range. ``LDS02_LABS`` (in ``ros_lab_table.py``) holds
lab 01 only, the cheapest lab that reads every beam: labs 03 (stop-and-scan) and 04 (the EKF on the posts) pass this
way too, at 2 and 4 times real time, but cost two to three times as much. The labs that
connect() (01-04, 07) pass on the simulator backend with ``TURTLELAB_LIDAR=lds02``, and every
scan consumer, the two parkers included, is tested on LDS-02 scans in
``tests/test_lds02_consumers.py``.
"""

from __future__ import annotations

import pytest

pytest.importorskip("roslibpy", reason="the ros backend needs roslibpy (the ros extra)")
pytest.importorskip("nbval", reason="notebooks run under nbval (the test extra)")
from ros_lab_table import LDS02_LABS  # noqa: E402
from ros_labs import check_lab  # noqa: E402

pytestmark = pytest.mark.slow  # whole labs over ROS: the full suite runs them, the newest interpreter's unit run does not


@pytest.mark.parametrize("name", LDS02_LABS)
def test_lab_runs_unchanged_with_the_lds02(name, tmp_path):
    lab = LDS02_LABS[name]
    check_lab(name, lab.world, tmp_path, profile=lab.profile, real_time_factor=lab.real_time_factor, ground_truth=lab.ground_truth, lidar=lab.lidar)
