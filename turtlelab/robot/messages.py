"""Conversion between rosbridge JSON messages and turtlelab's types.

rosbridge sends each ROS message as a JSON object with the message's own field names;
NaN and +-inf arrive as ``null``. The functions here are pure: a dict in, a turtlelab
object out (or the reverse for commands), so they are tested against the official message
definitions without any network.

A malformed message raises :class:`MessageError`; the backend drops it and counts it.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import TurtlelabError
from ..frames import wrap_angle
from ..readings import Imu, Odometry
from ..readings import Scan
from ..spec import BURGER
from .profiles import Profile

__all__ = [
    "MessageError",
    "yaw_from_quaternion",
    "stamp_message",
    "stamp_seconds",
    "cmd_vel_message",
    "odometry_from_message",
    "imu_from_message",
    "scan_from_message",
]


class MessageError(TurtlelabError, ValueError):
    """A rosbridge message that does not have the fields its type promises."""


def _number(msg: dict, *path: str) -> float:
    """The float at ``msg[path[0]][path[1]]...``; JSON null (NaN/inf on the wire) becomes NaN."""
    value = msg
    for key in path:
        if not isinstance(value, dict) or key not in value:
            raise MessageError(f"message has no field {'.'.join(path)!r}")
        value = value[key]
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MessageError(f"field {'.'.join(path)!r} must be a number, got {value!r}")
    return float(value)


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Heading (rotation about +z) of the unit quaternion (x, y, z, w) [rad], in (-pi, pi].

    The z-y-x Euler yaw:  yaw = atan2(2 (w z + x y), 1 - 2 (y^2 + z^2)).
    For a planar robot (x = y = 0) this is 2 atan2(z, w).
    """
    return wrap_angle(math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


def stamp_message(t_s: float, profile: Profile) -> dict:
    """A ROS time {sec, nanosec} (ROS 2) or {secs, nsecs} (ROS 1) for t_s seconds."""
    sec_key, nsec_key = profile.time_keys
    seconds = math.floor(t_s)
    nanoseconds = min(int(round((t_s - seconds) * 1e9)), 999_999_999)
    return {sec_key: int(seconds), nsec_key: nanoseconds}


def stamp_seconds(stamp: dict) -> float:
    """Seconds of a ROS time in either spelling ({sec, nanosec} or {secs, nsecs})."""
    if not isinstance(stamp, dict):
        raise MessageError(f"a stamp must be an object, got {stamp!r}")
    for sec_key, nsec_key in (("sec", "nanosec"), ("secs", "nsecs")):
        if sec_key in stamp:
            return _number(stamp, sec_key) + 1e-9 * _number(stamp, nsec_key)
    raise MessageError(f"a stamp needs sec/nanosec or secs/nsecs, got {stamp!r}")


def cmd_vel_message(v_mps: float, w_radps: float, profile: Profile, stamp_s: float = 0.0, frame_id: str = "base_link") -> dict:
    """The /cmd_vel message for body velocities (v, w): a Twist, or a TwistStamped on Jazzy.

    Only linear.x and angular.z move a differential-drive robot; the other four are zero.
    """
    twist = {
        "linear": {"x": float(v_mps), "y": 0.0, "z": 0.0},
        "angular": {"x": 0.0, "y": 0.0, "z": float(w_radps)},
    }
    if not profile.cmd_vel_stamped:
        return twist
    return {"header": {"stamp": stamp_message(stamp_s, profile), "frame_id": frame_id}, "twist": twist}


def odometry_from_message(msg: dict, stamp_s: float) -> Odometry:
    """An Odometry from a nav_msgs/Odometry message.

    pose.pose: position (x, y) and orientation quaternion -> [x, y, yaw] in the odom frame;
    twist.twist: linear.x and angular.z, in the child (robot) frame -> v, w.
    """
    x = _number(msg, "pose", "pose", "position", "x")
    y = _number(msg, "pose", "pose", "position", "y")
    q = [_number(msg, "pose", "pose", "orientation", k) for k in ("x", "y", "z", "w")]
    v = _number(msg, "twist", "twist", "linear", "x")
    w = _number(msg, "twist", "twist", "angular", "z")
    values = [x, y, *q, v, w]
    if not all(math.isfinite(value) for value in values):
        raise MessageError(f"odometry must be finite, got position ({x}, {y}), orientation {q}, twist ({v}, {w})")
    if abs(math.hypot(*q) - 1.0) > 1e-3:
        raise MessageError(f"odometry orientation must be a unit quaternion, got {q} (norm {math.hypot(*q):.4f})")
    return Odometry(stamp_s, np.array([x, y, yaw_from_quaternion(*q)]), v, w)


def imu_from_message(msg: dict, stamp_s: float) -> Imu:
    """An Imu from a sensor_msgs/Imu message: yaw of the orientation, gyro rate about +z."""
    q = [_number(msg, "orientation", k) for k in ("x", "y", "z", "w")]
    rate = _number(msg, "angular_velocity", "z")
    if not all(math.isfinite(value) for value in (*q, rate)):
        raise MessageError(f"imu must be finite, got orientation {q}, angular_velocity.z {rate}")
    if abs(math.hypot(*q) - 1.0) > 1e-3:
        raise MessageError(f"imu orientation must be a unit quaternion, got {q}")
    return Imu(stamp_s, yaw_from_quaternion(*q), rate)


def scan_from_message(msg: dict, stamp_s: float, sensor_offset_m: tuple[float, float] = BURGER.lidar_offset_m) -> Scan:
    """A Scan from a sensor_msgs/LaserScan message.

    The beam count is the length of ``ranges`` (the LDS-02 varies it scan to scan); beam i
    points at angle_min + i * angle_increment. Invalid returns stay as they came - 0.0
    (LDS-01), null (NaN or inf on the wire: LDS-02, Gazebo) - and ``Scan.valid`` marks them.
    """
    ranges = msg.get("ranges") if isinstance(msg, dict) else None
    if not isinstance(ranges, list) or not ranges:
        raise MessageError(f"a LaserScan needs a non-empty list 'ranges', got {type(ranges).__name__}")
    try:
        # JSON null -> NaN: whatever the driver meant (NaN, +inf, -inf), the beam is invalid
        ranges_m = np.array([math.nan if r is None else r for r in ranges], dtype=float)
    except (TypeError, ValueError):
        raise MessageError("LaserScan 'ranges' must hold numbers or null") from None
    fields = {k: _number(msg, k) for k in ("angle_min", "angle_increment", "range_min", "range_max")}
    if not all(math.isfinite(value) for value in fields.values()) or fields["angle_increment"] == 0.0:
        raise MessageError(f"LaserScan geometry must be finite with a non-zero increment, got {fields}")
    if not 0.0 <= fields["range_min"] < fields["range_max"]:
        raise MessageError(f"LaserScan range window must satisfy 0 <= range_min < range_max, got {fields}")
    return Scan(
        ranges_m,
        fields["angle_min"],
        fields["angle_increment"],
        # a zero range_min would make the LDS-01's 0.0 "no return" look valid
        max(fields["range_min"], 1e-3),
        fields["range_max"],
        stamp_s,
        tuple(sensor_offset_m),
    )
