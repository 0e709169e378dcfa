"""Conversion both ways between turtlelab's readings and rosbridge JSON messages.

rosbridge sends each ROS message as a JSON object with the message's own field names;
NaN and +-inf travel as ``null``. The client (:mod:`turtlelab.robot`) turns incoming
/odom, /imu and /scan into :class:`Odometry`, :class:`Imu` and :class:`Scan` and sends
/cmd_vel; the virtual robot (:mod:`turtlelab.sim.server`) does the reverse. Both use the
functions here, so each side is tested against the other (a round trip) and both against
the official message definitions.

The functions are pure: a dict in, a reading out, or the reverse. A malformed message
raises :class:`turtlelab.errors.MessageError`; the receiver drops it and counts or logs it.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import MessageError
from ..frames import wrap_angle
from ..readings import Imu, Odometry, Scan
from ..spec import BURGER
from .definitions import default_message, float32, float32_list
from .profiles import Profile

__all__ = [
    "MessageError",
    "GRAVITY_MPS2",
    "yaw_from_quaternion",
    "yaw_quaternion",
    "stamp_message",
    "stamp_seconds",
    "header_message",
    "cmd_vel_message",
    "cmd_vel_from_message",
    "odometry_message",
    "odometry_from_message",
    "imu_message",
    "imu_from_message",
    "scan_message",
    "scan_from_message",
]

GRAVITY_MPS2 = 9.80665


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
    try:
        return float(value)
    except OverflowError:  # an int beyond any float, such as 10**400
        raise MessageError(f"field {'.'.join(path)!r} must be a finite number, got an integer of {value.bit_length()} bits") from None


# ----- orientation and time ---------------------------------------------------------------------------
def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Heading (rotation about +z) of the unit quaternion (x, y, z, w) [rad], in (-pi, pi].

    The z-y-x Euler yaw:  yaw = atan2(2 (w z + x y), 1 - 2 (y^2 + z^2)).
    For a planar robot (x = y = 0) this is 2 atan2(z, w).
    """
    return wrap_angle(math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


def yaw_quaternion(yaw_rad: float) -> dict[str, float]:
    """The rotation by ``yaw`` about +z: q = (0, 0, sin(yaw/2), cos(yaw/2))."""
    return {"x": 0.0, "y": 0.0, "z": math.sin(0.5 * yaw_rad), "w": math.cos(0.5 * yaw_rad)}


def stamp_message(t_s: float, profile: Profile) -> dict:
    """A ROS time {sec, nanosec} (ROS 2) or {secs, nsecs} (ROS 1) for t_s >= 0 seconds."""
    sec_key, nsec_key = profile.time_keys
    # the nearest nanosecond, carried into the seconds: 16.9999999999999 s is 17 s, not 16.999999999 s
    seconds, nanoseconds = divmod(int(round(t_s * 1e9)), 1_000_000_000)
    return {sec_key: seconds, nsec_key: nanoseconds}


def stamp_seconds(stamp: dict) -> float:
    """Seconds of a ROS time in either spelling ({sec, nanosec} or {secs, nsecs})."""
    if not isinstance(stamp, dict):
        raise MessageError(f"a stamp must be an object, got {stamp!r}")
    for sec_key, nsec_key in (("sec", "nanosec"), ("secs", "nsecs")):
        if sec_key in stamp:
            return _number(stamp, sec_key) + 1e-9 * _number(stamp, nsec_key)
    raise MessageError(f"a stamp needs sec/nanosec or secs/nsecs, got {stamp!r}")


def header_message(stamp_s: float, frame_id: str, profile: Profile) -> dict:
    """A std_msgs/Header: stamp and frame (and ROS 1's ``seq``, which rosbridge leaves 0)."""
    header = {"stamp": stamp_message(stamp_s, profile), "frame_id": frame_id}
    return {"seq": 0, **header} if profile.ros_version == 1 else header


# ----- /cmd_vel -------------------------------------------------------------------------------------------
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


def cmd_vel_from_message(msg: dict, profile: Profile) -> tuple[float, float]:
    """(linear.x [m/s], angular.z [rad/s]) of a /cmd_vel message; MessageError unless both are finite."""
    twist = msg.get("twist") if profile.cmd_vel_stamped and isinstance(msg, dict) else msg
    v, w = _number(twist, "linear", "x"), _number(twist, "angular", "z")
    if not (math.isfinite(v) and math.isfinite(w)):
        raise MessageError(f"a velocity command must be finite, got linear.x {v}, angular.z {w}")
    return v, w


# ----- /odom ----------------------------------------------------------------------------------------------
def odometry_message(odom: Odometry, profile: Profile, stamp_s: float | None = None, frame_id: str = "odom", child_frame_id: str = "base_footprint") -> dict:
    """A nav_msgs/Odometry for ``odom``: pose [x, y, yaw] in ``frame_id``, twist (v, w) in the child (robot) frame.

    ``stamp_s`` is the ROS time of the header (default: the reading's own stamp).
    Covariances stay zero, as the TurtleBot3 sends them.
    """
    x, y, yaw = (float(value) for value in odom.pose)
    message = default_message("nav_msgs/Odometry", profile)
    message["header"] = header_message(odom.stamp_s if stamp_s is None else stamp_s, frame_id, profile)
    message["child_frame_id"] = child_frame_id
    message["pose"]["pose"]["position"].update(x=x, y=y)
    message["pose"]["pose"]["orientation"] = yaw_quaternion(yaw)
    message["twist"]["twist"]["linear"]["x"] = float(odom.v_mps)
    message["twist"]["twist"]["angular"]["z"] = float(odom.w_radps)
    return message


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


# ----- /imu -----------------------------------------------------------------------------------------------
def imu_message(imu: Imu, profile: Profile, stamp_s: float | None = None, linear_acceleration_mps2=(0.0, 0.0, GRAVITY_MPS2), frame_id: str = "imu_link") -> dict:
    """A sensor_msgs/Imu for ``imu``: orientation from its yaw, gyro rate about +z, and the specific force [m/s^2]."""
    ax, ay, az = (float(value) for value in linear_acceleration_mps2)
    message = default_message("sensor_msgs/Imu", profile)
    message["header"] = header_message(imu.stamp_s if stamp_s is None else stamp_s, frame_id, profile)
    message["orientation"] = yaw_quaternion(imu.yaw_rad)
    message["angular_velocity"]["z"] = float(imu.yaw_rate_radps)
    message["linear_acceleration"].update(x=ax, y=ay, z=az)
    return message


def imu_from_message(msg: dict, stamp_s: float) -> Imu:
    """An Imu from a sensor_msgs/Imu message: yaw of the orientation, gyro rate about +z."""
    q = [_number(msg, "orientation", k) for k in ("x", "y", "z", "w")]
    rate = _number(msg, "angular_velocity", "z")
    if not all(math.isfinite(value) for value in (*q, rate)):
        raise MessageError(f"imu must be finite, got orientation {q}, angular_velocity.z {rate}")
    if abs(math.hypot(*q) - 1.0) > 1e-3:
        raise MessageError(f"imu orientation must be a unit quaternion, got {q}")
    return Imu(stamp_s, yaw_from_quaternion(*q), rate)


# ----- /scan ----------------------------------------------------------------------------------------------
def scan_message(
    scan: Scan,
    profile: Profile,
    stamp_s: float | None = None,
    *,
    scan_time_s: float = 0.0,
    invalid_range_m: float = 0.0,
    angle_max_rad: float | None = None,
    intensities=None,
    frame_id: str = "base_scan",
    header_range_m: tuple[float, float] | None = None,
) -> dict:
    """A sensor_msgs/LaserScan for ``scan``, float32 fields rounded as a real message carries them.

    Invalid beams read ``invalid_range_m``: 0.0 (LDS-01), NaN (LDS-02) or inf (Gazebo), which
    travel as null. ``angle_max_rad`` defaults to the last beam's angle (the LDS-01 driver
    writes 2 pi instead); ``intensities`` default to none. ``header_range_m`` is the
    (range_min, range_max) written, when the driver does not write the scan's window (the
    LDS-02's writes 0-100 m); ``time_increment`` is ``scan_time_s`` over the beam count.
    """
    n = len(scan)
    ranges = np.where(scan.valid, scan.ranges_m, invalid_range_m)
    last_angle = scan.angle_min_rad + (n - 1) * scan.angle_increment_rad
    message = default_message("sensor_msgs/LaserScan", profile)
    message.update(
        header=header_message(scan.stamp_s if stamp_s is None else stamp_s, frame_id, profile),
        angle_min=float32(scan.angle_min_rad),
        angle_max=float32(last_angle if angle_max_rad is None else angle_max_rad),
        angle_increment=float32(scan.angle_increment_rad),
        time_increment=float32(scan_time_s / n),
        scan_time=float32(scan_time_s),
        range_min=float32(scan.range_min_m if header_range_m is None else header_range_m[0]),
        range_max=float32(scan.range_max_m if header_range_m is None else header_range_m[1]),
        ranges=float32_list(ranges),
        intensities=[] if intensities is None else float32_list(intensities),
    )
    return message


def scan_from_message(msg: dict, stamp_s: float, lidar_offset_R: tuple[float, float] = BURGER.lidar_offset_R) -> Scan:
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
    except (TypeError, ValueError, OverflowError):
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
        tuple(lidar_offset_R),
    )
