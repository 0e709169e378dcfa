"""ROS distribution profiles: the message types and time layout each TurtleBot3 setup speaks.

========  ===================================  ===========================  ==================
profile   /cmd_vel                             type names                   header stamp
========  ===================================  ===========================  ==================
noetic    geometry_msgs/Twist                  two-part (pkg/Type)          {secs, nsecs}
humble    geometry_msgs/msg/Twist              three-part (pkg/msg/Type)    {sec, nanosec}
jazzy     geometry_msgs/msg/TwistStamped       three-part                   {sec, nanosec}
========  ===================================  ===========================  ==================

The profile is given (``profile="humble"``) or detected from the type rosapi reports for
``/cmd_vel``.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ConfigError, unknown_name_error

__all__ = ["Profile", "PROFILES", "profile_named", "profile_from_types"]


@dataclass(frozen=True)
class Profile:
    """How one ROS distribution spells the Burger's topics."""

    name: str
    ros_version: int
    cmd_vel_stamped: bool

    def type_name(self, package: str, message: str) -> str:
        """'geometry_msgs/msg/Twist' on ROS 2, 'geometry_msgs/Twist' on ROS 1."""
        return f"{package}/msg/{message}" if self.ros_version == 2 else f"{package}/{message}"

    @property
    def cmd_vel_type(self) -> str:
        return self.type_name("geometry_msgs", "TwistStamped" if self.cmd_vel_stamped else "Twist")

    @property
    def scan_type(self) -> str:
        return self.type_name("sensor_msgs", "LaserScan")

    @property
    def odom_type(self) -> str:
        return self.type_name("nav_msgs", "Odometry")

    @property
    def imu_type(self) -> str:
        return self.type_name("sensor_msgs", "Imu")

    @property
    def time_keys(self) -> tuple[str, str]:
        """Names of the seconds and nanoseconds fields of a stamp in rosbridge JSON."""
        return ("sec", "nanosec") if self.ros_version == 2 else ("secs", "nsecs")


PROFILES = {
    "noetic": Profile("noetic", ros_version=1, cmd_vel_stamped=False),
    "humble": Profile("humble", ros_version=2, cmd_vel_stamped=False),
    "jazzy": Profile("jazzy", ros_version=2, cmd_vel_stamped=True),
}


def profile_named(name: object) -> Profile:
    """The profile called ``name``; ConfigError listing the known ones otherwise."""
    if not isinstance(name, str) or name.strip().lower() not in PROFILES:
        raise unknown_name_error("ROS profile", name, PROFILES)
    return PROFILES[name.strip().lower()]


def _normalise(type_name: str) -> tuple[str, str, bool]:
    """(package, message, three_part) of 'pkg/msg/Type' or 'pkg/Type'."""
    parts = type_name.strip().split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2], True
    if len(parts) == 2:
        return parts[0], parts[1], False
    return "", "", False


def profile_from_types(cmd_vel_type: str) -> Profile:
    """The profile implied by the type rosapi reports for /cmd_vel.

    TwistStamped is Jazzy (the Burger's ROS 2 node switched to it there); Twist with a
    three-part name is Humble (ROS 2), with a two-part name Noetic (ROS 1). An empty type
    means nothing on the robot subscribes to /cmd_vel: its bringup is not running.
    """
    parts = (cmd_vel_type or "").strip().split("/")
    if parts[-1] == "TwistStamped" and parts[0] == "geometry_msgs":
        return PROFILES["jazzy"]
    if parts == ["geometry_msgs", "msg", "Twist"]:
        return PROFILES["humble"]
    if parts == ["geometry_msgs", "Twist"]:
        return PROFILES["noetic"]
    if not cmd_vel_type:
        raise ConfigError(
            "cannot detect the ROS profile: rosapi knows no type for /cmd_vel, so nothing on the robot "
            f"listens to it; start the robot's bringup, or pass profile= one of {sorted(PROFILES)}"
        )
    raise ConfigError(
        f"/cmd_vel has type {cmd_vel_type!r}, neither Twist nor TwistStamped; "
        f"pass profile= one of {sorted(PROFILES)} if this robot is a TurtleBot3"
    )
