"""What a TurtleBot3 Burger looks like over rosbridge, per ROS distribution.

A profile fixes the topics' types and rates and the firmware's quirks that a client must
cope with. Sources: the ROBOTIS turtlebot3 and OpenCR sources and the e-Manual (see the
project's reference notes); where a number is the simulator's choice it says so.

=================  ==========================  ==========================  ==========================
                   noetic (ROS 1)              humble (ROS 2)              jazzy (ROS 2)
=================  ==========================  ==========================  ==========================
/cmd_vel           geometry_msgs/Twist         geometry_msgs/msg/Twist     geometry_msgs/msg/TwistStamped
cmd_vel timeout    0.5 s, then the robot stops none: keeps the last one    none: keeps the last one
firmware clamp     0.22 m/s, 2.84 rad/s        0.2108 m/s, 2.635 rad/s, each wheel 0.267 m/s
command steps      none                        0.01 m/s and 0.01 rad/s, truncated toward zero
/odom, Hz          30                          20                          20
/imu, Hz           200 (nominal)               20 (the simulator's choice, with /odom)
/joint_states      velocity in rad/s           velocity in m/s (a firmware quirk)
/battery_state     percentage = voltage / 11.1 percentage in 0..100 (the message says 0..1)
=================  ==========================  ==========================  ==========================

/scan is the LDS-01's: 360 beams from angle_min 0 counter-clockwise at 1 degree,
angle_max 2 pi (sic, as the driver writes it), 0.12..3.5 m, 5 Hz, invalid = 0.0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import unknown_name_error

__all__ = ["Profile", "PROFILES", "get_profile"]


@dataclass(frozen=True)
class Profile:
    """Topic types, rates and firmware behaviour of one ROS distribution's TurtleBot3."""

    name: str
    ros2: bool
    cmd_vel_type: str  # canonical pkg/Type
    cmd_timeout_s: float | None  # the firmware stops this long after the last command; None: never
    max_linear_mps: float
    max_angular_radps: float
    max_wheel_mps: float | None  # each wheel clamped on its own after the body clamp (None: no wheel clamp)
    command_step: float | None  # command resolution, truncated toward zero (None: exact)
    odom_hz: float
    imu_hz: float
    joint_states_hz: float
    battery_hz: float
    joint_velocity_in_mps: bool
    battery_percentage_0_100: bool

    @property
    def tick_s(self) -> float:
        """The server's clock step: fine enough for the fastest topic [s]."""
        return min(0.01, 1.0 / max(self.odom_hz, self.imu_hz, self.joint_states_hz))


_WHEEL_RADIUS_M = 0.033
# ROS 2 firmware: the Dynamixel XL430 limit of 61 rpm at the wheel, v = r * 2 pi * 61 / 60
_ROS2_MAX_WHEEL_MPS = 0.267  # per-wheel clamp of the ROS 2 OpenCR motor driver
_ROS2_MAX_LINEAR_MPS = _WHEEL_RADIUS_M * 2.0 * math.pi * 61.0 / 60.0  # = 0.2108 m/s

_ROS2 = dict(
    ros2=True,
    cmd_timeout_s=None,
    max_linear_mps=_ROS2_MAX_LINEAR_MPS,
    max_angular_radps=2.635,
    max_wheel_mps=_ROS2_MAX_WHEEL_MPS,
    command_step=0.01,
    odom_hz=20.0,
    imu_hz=20.0,
    joint_states_hz=20.0,
    battery_hz=1.0,
    joint_velocity_in_mps=True,
    battery_percentage_0_100=True,
)

PROFILES: dict[str, Profile] = {
    "noetic": Profile(
        name="noetic",
        ros2=False,
        cmd_vel_type="geometry_msgs/Twist",
        cmd_timeout_s=0.5,
        max_linear_mps=0.22,
        max_angular_radps=2.84,
        max_wheel_mps=None,
        command_step=None,
        odom_hz=30.0,
        imu_hz=200.0,
        joint_states_hz=30.0,
        battery_hz=1.0,
        joint_velocity_in_mps=False,
        battery_percentage_0_100=False,
    ),
    "humble": Profile(name="humble", cmd_vel_type="geometry_msgs/Twist", **_ROS2),
    "jazzy": Profile(name="jazzy", cmd_vel_type="geometry_msgs/TwistStamped", **_ROS2),
}


def get_profile(name: str | Profile) -> Profile:
    """The profile called ``name`` ("noetic", "humble", "jazzy"); ConfigError listing them otherwise."""
    if isinstance(name, Profile):
        return name
    if not isinstance(name, str) or name not in PROFILES:
        raise unknown_name_error("profile", name, PROFILES)
    return PROFILES[name]
