"""Which lab runs over ROS on which profile, and how fast: one table for the tests and the benchmark.

A lab runs against a virtual TurtleBot3 serving ``world`` with ``profile``'s messages and
firmware, ``real_time_factor`` times faster than real time (it then publishes /clock and the
ros backend follows it). The rate is as high as the lab's controller leaves it time to think
on a loaded machine. A command lands after the odometry it answers by the odometry's age (up to
one /odom period of the robot's time whatever the rate: 50 ms on ROS 2, 33 ms on Noetic) plus
the wall time of the controller's step and of the messages' way through kernel and server, that
wall time counted ``real_time_factor`` times in the robot's time (``benchmarks/bench_ros_latency.py``).
On a quiet machine that way is 1-2 ms and lab 06's commands land 35 ms of the robot's time late
(median) at twice real time, 41 ms at four times; on a loaded one the processes wait for a core,
the way grows to 6-15 ms (median, tens at the 90th percentile), and at four times lab 06's
commands landed 66-112 ms (median) and 150-180 ms (90th percentile) of the robot's time late:
there the report's parker, which ends up to 19 degrees off at 0.1 s, touched the small box it
swerves past (0.16 m/s for 0.5 s is 8 cm, its gap 2 cm). So lab 06 runs at twice real time, on
either ROS; the scan matching that steers lab 07 keeps it at twice real time too; the labs 02
and 03 keep theirs on ROS 2 for their tight claims, and hold at four times on Noetic. Lab 04's
claims over ROS are that the robot stands on its mark and drives the square's corners (its
EKF's bounds are judged on the simulator, see ``ground_truth``): it runs at eight times real
time on ROS 2. On Noetic it runs at four: the server steps twice as often there (its IMU's 200 Hz),
and at eight times, in a suite run on a machine loaded to 7-8, the robot lost the course's first
corner.
``ground_truth``: the lab's guarded judgements read the simulator's truth over ROS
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
    "04_ekf.ipynb": RosLab("square", "humble", 8.0, False),
    "05_scan_offsets.ipynb": RosLab("empty", "humble", 4.0, False, connects=False),
    # four parks over ROS judged on the ground truth (each connect carries the robot to the start)
    "06_parking.ipynb": RosLab("parking", "humble", 2.0, True),
    "07_mapping.ipynb": RosLab("parking", "humble", 2.0, True),
}

# the labs that drive, on ROS 1 with the LDS-01, at their ROS 2 rate but 02 and 03 (their claims hold at 4x there) and 04 (4x: see above)
NOETIC_LABS = {
    name: replace(lab, profile="noetic", real_time_factor=4.0 if name in ("02_move_to.ipynb", "03_square.ipynb", "04_ekf.ipynb") else lab.real_time_factor, lidar="lds01")
    for name, lab in ROS2_LABS.items()
    if name in ("02_move_to.ipynb", "03_square.ipynb", "04_ekf.ipynb", "06_parking.ipynb", "07_mapping.ipynb")
}
