"""Which lab runs over ROS on which profile, and how fast: one table for the tests and the benchmark.

A lab runs against a virtual TurtleBot3 serving ``world`` with ``profile``'s messages and
firmware, ``real_time_factor`` times faster than real time (it then publishes /clock and the
ros backend follows it). The rate is as high as the lab's controller leaves it time to think:
whatever a step computes takes wall time, ``real_time_factor`` times as much of the robot's,
while the robot drives on the last command (the deadman stops it after 0.5 s of its time).
Lab 06 runs at twice real time: a loaded machine's stall of a few tens of milliseconds
becomes twice as long in the robot's time, and at four times the report's parker, whose commands
then landed up to 0.6 s after the odometry they answered, touched the small box it swerves past
(0.16 m/s for 0.5 s is 8 cm, its gap 2 cm); the scan matching that steers lab 07 keeps it at twice
real time too; the labs 02 and 03 keep theirs for their tight claims on a loaded machine. ``ground_truth``: the lab's guarded judgements read the simulator's truth over ROS
(and each ``connect`` carries the robot to the lab's start); elsewhere (lab 01's scan-to-wall
check, lab 04's EKF bounds, tuned on the simulator backend's zero latency) they are skipped as
on a real robot. ``connects``: lab 05 computes on scans of hand-placed posts and drives no robot.
``lidar``: the virtual robot's LiDAR, and the one the lab's kernel is told the robot carries
(``TURTLELAB_LIDAR``). The jazzy labs, 01 (every beam of a scan) and 03 (stop-and-scan while
driving), run with the LDS-02 (LD08) a Burger ships with since about 2022: 240-260 beams a
revolution, a 5-6 Hz rate that wobbles, NaN for no return, the LD08 driver's LaserScan header;
the LDS-01 is driven on humble and Noetic.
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
    "01_frames.ipynb": RosLab("square", "jazzy", 4.0, False, lidar="lds02"),
    "02_move_to.ipynb": RosLab("empty", "humble", 2.0, True),
    "03_square.ipynb": RosLab("square", "jazzy", 2.0, True, lidar="lds02"),
    "04_ekf.ipynb": RosLab("square", "humble", 4.0, False),
    "05_scan_offsets.ipynb": RosLab("empty", "humble", 4.0, False, connects=False),
    # four parks over ROS judged on the ground truth (each connect carries the robot to the start)
    "06_parking.ipynb": RosLab("parking", "humble", 2.0, True),
    "07_mapping.ipynb": RosLab("parking", "humble", 2.0, True),
}

# the labs that drive, on ROS 1 with the LDS-01; labs 06 and 07 are left out for their cost (see test_ros_notebooks_noetic.py)
NOETIC_LABS = {
    name: replace(lab, profile="noetic", real_time_factor=4.0, lidar="lds01")
    for name, lab in ROS2_LABS.items()
    if name in ("02_move_to.ipynb", "03_square.ipynb", "04_ekf.ipynb")
}
