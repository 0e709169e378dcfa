"""What a TurtleBot3 Burger looks like over rosbridge, per ROS distribution: one table for both sides.

The client (:mod:`turtlelab.robot`) reads the type names and the stamp layout from a
profile; the virtual robot (:mod:`turtlelab.sim.server`) also its rates and the firmware's
quirks. Sources: the ROBOTIS turtlebot3 and OpenCR sources and the e-Manual (see the
project's reference notes); where a number is the simulator's choice it says so.

=================  ==========================  ==========================  ==============================
                   noetic (ROS 1)              humble (ROS 2)              jazzy (ROS 2)
=================  ==========================  ==========================  ==============================
/cmd_vel           geometry_msgs/Twist         geometry_msgs/msg/Twist     geometry_msgs/msg/TwistStamped
type names         pkg/Type                    pkg/msg/Type (pkg/Type accepted too)
header stamp       {secs, nsecs}, header.seq   {sec, nanosec}              {sec, nanosec}
cmd_vel timeout    0.5 s, then the robot stops none: keeps the last one    none: keeps the last one
firmware clamp     0.22 m/s, 2.84 rad/s        0.2108 m/s, 2.635 rad/s, each wheel 0.267 m/s
command steps      none                        0.01 m/s and 0.01 rad/s, truncated toward zero
/odom, Hz          30                          20                          20
/imu, Hz           200 (nominal)               20 (the simulator's choice, with /odom)
/joint_states      velocity in rad/s           velocity in m/s (a firmware quirk)
/battery_state     percentage = voltage / 11.1 percentage in 0..100 (the message says 0..1)
=================  ==========================  ==========================  ==============================

A profile is looked up by name (:func:`profile_named`, any case, a close match suggested)
or detected from the type rosapi reports for ``/cmd_vel`` (:func:`profile_from_types`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ConfigError, unknown_name_error
from ..spec import BURGER

__all__ = ["Profile", "PROFILES", "profile_named", "profile_from_types"]


@dataclass(frozen=True)
class Profile:
    """Type names, stamp layout, rates and firmware behaviour of one ROS distribution's TurtleBot3."""

    name: str
    ros_version: int  # 1 or 2
    cmd_vel_stamped: bool  # /cmd_vel is a TwistStamped (jazzy), else a Twist
    cmd_timeout_s: float | None  # the firmware stops this long after the last command; None: never
    max_linear_mps: float  # the firmware's body clamp
    max_angular_radps: float
    max_wheel_mps: float | None  # each wheel clamped on its own after the body clamp (None: no wheel clamp)
    command_step: float | None  # command resolution, truncated toward zero (None: exact)
    odom_hz: float
    imu_hz: float
    joint_states_hz: float
    battery_hz: float
    joint_velocity_in_mps: bool
    battery_percentage_0_100: bool

    # ----- type names -----
    def type_name(self, canonical: str, kind: str = "msg") -> str:
        """The name this distribution's rosapi reports for ``pkg/Type``: 'pkg/msg/Type' on ROS 2.

        ``kind`` is "msg" or "srv". ROS 2's rosapi package is ``rosapi_msgs``.
        """
        package, message = canonical.split("/")
        if self.ros_version == 1:
            return canonical
        if package == "rosapi":
            package = "rosapi_msgs"
        return f"{package}/{kind}/{message}"

    def canonical_type(self, name: object, kind: str = "msg") -> str | None:
        """``pkg/Type`` for a type name as a client may write it here, or None if it is not one.

        ROS 2 accepts ``pkg/Type`` and ``pkg/msg/Type`` (``pkg/srv/Type`` for services);
        ROS 1 only ``pkg/Type``.
        """
        if not isinstance(name, str):
            return None
        parts = name.strip("/").split("/")
        if len(parts) == 3 and self.ros_version == 2 and parts[1] == kind:
            parts = [parts[0], parts[2]]
        if len(parts) != 2 or not all(parts):
            return None
        if parts[0] == "rosapi_msgs":
            parts[0] = "rosapi"
        return "/".join(parts)

    @property
    def cmd_vel_canonical(self) -> str:
        return "geometry_msgs/TwistStamped" if self.cmd_vel_stamped else "geometry_msgs/Twist"

    @property
    def cmd_vel_type(self) -> str:
        return self.type_name(self.cmd_vel_canonical)

    @property
    def scan_type(self) -> str:
        return self.type_name("sensor_msgs/LaserScan")

    @property
    def odom_type(self) -> str:
        return self.type_name("nav_msgs/Odometry")

    @property
    def imu_type(self) -> str:
        return self.type_name("sensor_msgs/Imu")

    # ----- time -----
    @property
    def time_keys(self) -> tuple[str, str]:
        """Names of the seconds and nanoseconds fields of a stamp in rosbridge JSON."""
        return ("sec", "nanosec") if self.ros_version == 2 else ("secs", "nsecs")

    @property
    def tick_s(self) -> float:
        """The virtual robot's clock step: fine enough for the fastest topic [s]."""
        return min(0.01, 1.0 / max(self.odom_hz, self.imu_hz, self.joint_states_hz))


# ROS 2 firmware: the Dynamixel XL430 limit of 61 rpm at the wheel, v = r * 2 pi * 61 / 60
_ROS2_MAX_LINEAR_MPS = BURGER.wheel_radius_m * 2.0 * math.pi * 61.0 / 60.0  # = 0.2108 m/s
_ROS2_MAX_WHEEL_MPS = 0.267  # per-wheel clamp of the ROS 2 OpenCR motor driver

_ROS2 = dict(
    ros_version=2,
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
        ros_version=1,
        cmd_vel_stamped=False,
        cmd_timeout_s=0.5,
        max_linear_mps=BURGER.spec_limits.max_linear_mps,
        max_angular_radps=BURGER.spec_limits.max_angular_radps,
        max_wheel_mps=None,
        command_step=None,
        odom_hz=30.0,
        imu_hz=200.0,
        joint_states_hz=30.0,
        battery_hz=1.0,
        joint_velocity_in_mps=False,
        battery_percentage_0_100=False,
    ),
    "humble": Profile(name="humble", cmd_vel_stamped=False, **_ROS2),
    "jazzy": Profile(name="jazzy", cmd_vel_stamped=True, **_ROS2),
}


def profile_named(name: object) -> Profile:
    """The profile called ``name`` (any case; a Profile passes through); ConfigError listing the known ones otherwise."""
    if isinstance(name, Profile):
        return name
    key = name.strip().lower() if isinstance(name, str) else None
    if key not in PROFILES:
        raise unknown_name_error("ROS profile", name, PROFILES)
    return PROFILES[key]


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
