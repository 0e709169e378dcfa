"""Which lab runs over ROS on which profile, and how fast: one table for the tests and the benchmark.

A lab runs against a virtual TurtleBot3 serving ``world`` with ``profile``'s messages and
firmware, ``real_time_factor`` times faster than real time (it then publishes /clock and the
ros backend follows it). The rate is as high as the lab's controller leaves it time to think:
whatever a step computes takes wall time, ``real_time_factor`` times as much of the robot's,
while the robot drives on the last command (the deadman stops it after 0.5 s of its time).
The bay parker's planning (lab 06) and the scan matching that steers lab 07 keep those two
labs at twice real time; the labs 02 and 03 keep theirs for their tight claims on a loaded
machine. ``ground_truth``: the lab's guarded judgements read the simulator's truth over ROS
(and each ``connect`` carries the robot to the lab's start); elsewhere (lab 01's scan-to-wall
check, lab 04's EKF bounds, tuned on the simulator backend's zero latency) they are skipped as
on a real robot. ``connects``: lab 05 computes on scans of hand-placed posts and drives no robot.
"""

from __future__ import annotations

from dataclasses import dataclass, replace


@dataclass(frozen=True)
class RosLab:
    world: str
    profile: str
    real_time_factor: float
    ground_truth: bool
    connects: bool = True
    lidar: str = "lds01"


ROS2_LABS = {
    "01_frames.ipynb": RosLab("square", "jazzy", 4.0, False),
    "02_move_to.ipynb": RosLab("empty", "humble", 2.0, True),
    "03_square.ipynb": RosLab("square", "jazzy", 2.0, True),
    "04_ekf.ipynb": RosLab("square", "humble", 4.0, False),
    "05_scan_offsets.ipynb": RosLab("empty", "humble", 4.0, False, connects=False),
    "07_mapping.ipynb": RosLab("parking", "humble", 2.0, True),
}

# run by hand and by the benchmark, not in CI: lab 06 parks five times over ROS (twice real time,
# each connect carrying the robot to the start, which needs the ground truth), and its judged
# claims, tuned on the simulator backend's zero latency, do not hold on a crowded machine: the
# report's parker ended 11 degrees off (its tolerance 10), the constant offset's park hit the box
# once; the parkers' own runs over ROS are tested in test_ros_parking.py
BY_HAND_LABS = {
    "06_parking.ipynb": RosLab("parking", "humble", 2.0, True),
}

# the labs that drive, on ROS 1; labs 06 and 07 are left out for their cost (see test_ros_notebooks_noetic.py)
NOETIC_LABS = {
    name: replace(lab, profile="noetic", real_time_factor=4.0)
    for name, lab in ROS2_LABS.items()
    if name in ("01_frames.ipynb", "02_move_to.ipynb", "03_square.ipynb", "04_ekf.ipynb")
}

# the LDS-02 (LD08) on ROS 2: lab 01, the cheapest lab that reads every beam (test_ros_notebooks_lds02.py)
LDS02_LABS = {
    "01_frames.ipynb": RosLab("square", "humble", 4.0, False, lidar="lds02"),
}
