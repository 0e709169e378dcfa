"""The TurtleBot3's topics and their message types: one table for the virtual robot, the client and bags.

Types are canonical (``pkg/Type``; ``Profile.type_name`` gives a distribution's spelling).
``/cmd_vel`` is a Twist, or a TwistStamped on Jazzy: ``Profile.cmd_vel_canonical``, and
``CMD_VEL_TYPES`` for either.
"""

from __future__ import annotations

from .profiles import PROFILES

__all__ = ["TOPIC_TYPES", "CMD_VEL_TYPES"]

TOPIC_TYPES = {
    # what the robot publishes (turtlebot3_node, the LiDAR driver, robot_state_publisher)
    "/scan": "sensor_msgs/LaserScan",
    "/odom": "nav_msgs/Odometry",
    "/imu": "sensor_msgs/Imu",
    "/joint_states": "sensor_msgs/JointState",
    "/battery_state": "sensor_msgs/BatteryState",
    "/tf": "tf2_msgs/TFMessage",
    # a simulator's time (Gazebo's, the virtual robot's) for use_sim_time
    "/clock": "rosgraph_msgs/Clock",
    # simulator only
    "/sim/ground_truth": "nav_msgs/Odometry",
    "/sim/events": "std_msgs/String",
    "/sim/place": "geometry_msgs/Pose",
    # turtlelab's own, in a bag: the run's world, limits, start, goal and kept scans as JSON
    "/turtlelab/run": "std_msgs/String",
}

CMD_VEL_TYPES = tuple(sorted({profile.cmd_vel_canonical for profile in PROFILES.values()}))
