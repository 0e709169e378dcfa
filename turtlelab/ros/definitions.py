"""The ROS message and service types the TurtleBot3 speaks, as field lists, and rosbridge's rules for them.

The types are written out below as in their ``.msg`` files. From those this module

* builds a message with every field at its default (:func:`default_message`), for the
  builders of :mod:`turtlelab.ros.messages` to fill in;
* checks and completes incoming messages exactly the way rosbridge's ``populate_instance``
  does (:func:`populate`): an unknown field fails the whole message, an int is accepted in
  a float field, any other type mismatch fails, missing fields keep their defaults;
* encodes NaN and +-inf as JSON ``null`` (:func:`jsonable`: JSON has neither).

The profile says how a distribution spells what differs: time is ``{secs, nsecs}`` on
ROS 1 and ``{sec, nanosec}`` on ROS 2 (which accepts both on input); ROS 1's Header also
carries ``seq``; type names are in :meth:`Profile.type_name`. Names here are canonical,
``pkg/Type``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import MessageError
from .profiles import Profile

__all__ = [
    "MESSAGES",
    "SERVICES",
    "default_message",
    "populate",
    "populate_service_args",
    "jsonable",
    "float32",
    "float32_list",
    "field_types",
    "rosout_type",
    "log_level",
]

# ----- definitions: (field, type); "T[]" a sequence, "T[n]" a fixed array, "time" builtin time -----
MESSAGES: dict[str, tuple[tuple[str, str], ...]] = {
    "std_msgs/Header": (("stamp", "time"), ("frame_id", "string")),  # ROS 1: seq uint32 first
    "std_msgs/String": (("data", "string"),),
    "std_msgs/Bool": (("data", "bool"),),
    "std_msgs/Float64": (("data", "float64"),),
    "std_msgs/Empty": (),
    "rosgraph_msgs/Clock": (("clock", "time"),),
    "geometry_msgs/Vector3": (("x", "float64"), ("y", "float64"), ("z", "float64")),
    "geometry_msgs/Point": (("x", "float64"), ("y", "float64"), ("z", "float64")),
    "geometry_msgs/Quaternion": (("x", "float64"), ("y", "float64"), ("z", "float64"), ("w", "float64")),
    "geometry_msgs/Pose": (("position", "geometry_msgs/Point"), ("orientation", "geometry_msgs/Quaternion")),
    "geometry_msgs/PoseWithCovariance": (("pose", "geometry_msgs/Pose"), ("covariance", "float64[36]")),
    "geometry_msgs/Twist": (("linear", "geometry_msgs/Vector3"), ("angular", "geometry_msgs/Vector3")),
    "geometry_msgs/TwistStamped": (("header", "std_msgs/Header"), ("twist", "geometry_msgs/Twist")),
    "geometry_msgs/TwistWithCovariance": (("twist", "geometry_msgs/Twist"), ("covariance", "float64[36]")),
    "nav_msgs/Odometry": (
        ("header", "std_msgs/Header"),
        ("child_frame_id", "string"),
        ("pose", "geometry_msgs/PoseWithCovariance"),
        ("twist", "geometry_msgs/TwistWithCovariance"),
    ),
    "sensor_msgs/Imu": (
        ("header", "std_msgs/Header"),
        ("orientation", "geometry_msgs/Quaternion"),
        ("orientation_covariance", "float64[9]"),
        ("angular_velocity", "geometry_msgs/Vector3"),
        ("angular_velocity_covariance", "float64[9]"),
        ("linear_acceleration", "geometry_msgs/Vector3"),
        ("linear_acceleration_covariance", "float64[9]"),
    ),
    "sensor_msgs/LaserScan": (
        ("header", "std_msgs/Header"),
        ("angle_min", "float32"),
        ("angle_max", "float32"),
        ("angle_increment", "float32"),
        ("time_increment", "float32"),
        ("scan_time", "float32"),
        ("range_min", "float32"),
        ("range_max", "float32"),
        ("ranges", "float32[]"),
        ("intensities", "float32[]"),
    ),
    "sensor_msgs/JointState": (
        ("header", "std_msgs/Header"),
        ("name", "string[]"),
        ("position", "float64[]"),
        ("velocity", "float64[]"),
        ("effort", "float64[]"),
    ),
    "geometry_msgs/Transform": (("translation", "geometry_msgs/Vector3"), ("rotation", "geometry_msgs/Quaternion")),
    "geometry_msgs/TransformStamped": (("header", "std_msgs/Header"), ("child_frame_id", "string"), ("transform", "geometry_msgs/Transform")),
    "tf2_msgs/TFMessage": (("transforms", "geometry_msgs/TransformStamped[]"),),
    # /rosout: ROS 1's log message, and ROS 2's (see rosout_type)
    "rosgraph_msgs/Log": (
        ("header", "std_msgs/Header"),
        ("level", "byte"),
        ("name", "string"),
        ("msg", "string"),
        ("file", "string"),
        ("function", "string"),
        ("line", "uint32"),
        ("topics", "string[]"),
    ),
    "rcl_interfaces/Log": (
        ("stamp", "time"),
        ("level", "uint8"),
        ("name", "string"),
        ("msg", "string"),
        ("file", "string"),
        ("function", "string"),
        ("line", "uint32"),
    ),
    "sensor_msgs/BatteryState": (
        ("header", "std_msgs/Header"),
        ("voltage", "float32"),
        ("temperature", "float32"),
        ("current", "float32"),
        ("charge", "float32"),
        ("capacity", "float32"),
        ("design_capacity", "float32"),
        ("percentage", "float32"),
        ("power_supply_status", "uint8"),
        ("power_supply_health", "uint8"),
        ("power_supply_technology", "uint8"),
        ("present", "bool"),
        ("cell_voltage", "float32[]"),
        ("cell_temperature", "float32[]"),
        ("location", "string"),
        ("serial_number", "string"),
    ),
}

# service type -> (request fields, response fields); ROS 1 rosapi's package is "rosapi"
SERVICES: dict[str, tuple[tuple[tuple[str, str], ...], tuple[tuple[str, str], ...]]] = {
    "std_srvs/Empty": ((), ()),
    "std_srvs/Trigger": ((), (("success", "bool"), ("message", "string"))),
    "std_srvs/SetBool": ((("data", "bool"),), (("success", "bool"), ("message", "string"))),
    "rosapi/Topics": ((), (("topics", "string[]"), ("types", "string[]"))),
    "rosapi/TopicType": ((("topic", "string"),), (("type", "string"),)),
    "rosapi/Services": ((), (("services", "string[]"),)),
    "rosapi/ServiceType": ((("service", "string"),), (("type", "string"),)),
    "rosapi/TopicsAndRawTypes": ((), (("topics", "string[]"), ("types", "string[]"), ("typedefs_full_text", "string[]"))),
    "rosapi/Nodes": ((), (("nodes", "string[]"),)),
    "rosapi/NodeDetails": ((("node", "string"),), (("subscribing", "string[]"), ("publishing", "string[]"), ("services", "string[]"))),
}

# a log record's level on /rosout: ROS 1 (rosgraph_msgs/Log) counts in powers of two, ROS 2 in tens
_LOG_LEVELS = {1: {"DEBUG": 1, "INFO": 2, "WARN": 4, "ERROR": 8, "FATAL": 16}, 2: {"DEBUG": 10, "INFO": 20, "WARN": 30, "ERROR": 40, "FATAL": 50}}


def rosout_type(profile: Profile) -> str:
    """The type of /rosout: rosgraph_msgs/Log on ROS 1, rcl_interfaces/Log on ROS 2 (how Foxglove tells them apart)."""
    return "rosgraph_msgs/Log" if profile.ros_version == 1 else "rcl_interfaces/Log"


def log_level(name: str, profile: Profile) -> int:
    """The /rosout level of "DEBUG", "INFO", "WARN", "ERROR" or "FATAL" on ``profile``."""
    return _LOG_LEVELS[profile.ros_version][name]

_INTS = {"int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "byte", "char", "octet"}
_FLOATS = {"float32", "float64"}
_PRIMITIVES = _INTS | _FLOATS | {"bool", "string"}


def _fields(type_name: str, profile: Profile) -> tuple[tuple[str, str], ...]:
    fields = MESSAGES[type_name]
    if type_name == "std_msgs/Header" and profile.ros_version == 1:
        fields = (("seq", "uint32"),) + fields
    return fields


def field_types(type_name: str, profile: Profile) -> tuple[tuple[str, str], ...]:
    """The (field, type) pairs of ``type_name`` on ``profile`` (ROS 1's Header has ``seq`` first)."""
    return _fields(type_name, profile)


def _split_array(field_type: str) -> tuple[str, int | None] | None:
    """("float64", 9) for "float64[9]", ("float32", None) for "float32[]", None for a scalar."""
    if not field_type.endswith("]"):
        return None
    base, size = field_type[:-1].split("[")
    return base, (int(size) if size else None)


# ----- building messages ---------------------------------------------------------------------------
def _default(field_type: str, profile: Profile) -> Any:
    array = _split_array(field_type)
    if array is not None:
        base, size = array
        return [] if size is None else [_default(base, profile) for _ in range(size)]
    if field_type == "time":
        return dict.fromkeys(profile.time_keys, 0)
    if field_type in _FLOATS:
        return 0.0
    if field_type in _INTS:
        return 0
    if field_type == "bool":
        return False
    if field_type == "string":
        return ""
    return default_message(field_type, profile)


def default_message(type_name: str, profile: Profile) -> dict[str, Any]:
    """A ``type_name`` message with every field at its default (zeros, empty, false)."""
    return {name: _default(ftype, profile) for name, ftype in _fields(type_name, profile)}


def float32(value: float) -> float:
    """``value`` rounded to float32, as a float32 message field carries it."""
    return float(np.float32(value))


def float32_list(values) -> list[float]:
    return np.asarray(values, dtype=np.float32).astype(float).tolist()


def jsonable(value: Any) -> Any:
    """``value`` with every NaN and +-inf replaced by None (JSON null), as rosbridge does."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, list):
        return [jsonable(v) for v in value]
    return value


# ----- incoming messages (rosbridge's populate_instance) ---------------------------------------------
def populate(value: Any, type_name: str, profile: Profile) -> dict[str, Any]:
    """The full ``type_name`` message for a client's JSON ``value``; MessageError if it does not fit.

    Like rosbridge: unknown fields fail, ints are cast to float in float fields, other
    mismatches fail, absent fields keep their defaults. A given Header gets the current
    stamp unless the message sets one (the caller fills "now").
    """
    return _populate_message(value, type_name, type_name, [], profile)


def _mismatch(root: str, stack: list[str], expected: str, got: Any) -> MessageError:
    found = type(got).__name__
    if not stack:
        return MessageError(f"Expected a JSON object for type {root} but received a {found}")
    return MessageError(f"{root} message requires a {expected} for field {'.'.join(stack)}, but got a {found}")


def _populate_message(value, type_name, root, stack, profile) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise _mismatch(root, stack, type_name, value)
    fields = dict(_fields(type_name, profile))
    out = default_message(type_name, profile)
    for name, item in value.items():
        if name not in fields:
            raise MessageError(f"Message type {root} does not have a field {'.'.join(stack + [name])}")
        out[name] = _populate_field(item, fields[name], root, stack + [name], profile)
    return out


def _populate_field(value, field_type, root, stack, profile):
    array = _split_array(field_type)
    if array is not None:
        base, size = array
        if not isinstance(value, list):
            raise _mismatch(root, stack, field_type, value)
        if size is not None and len(value) != size:
            raise MessageError(f"{root} message requires {size} values for field {'.'.join(stack)}, but got {len(value)}")
        return [_populate_field(v, base, root, stack, profile) for v in value]
    if field_type == "time":
        if not isinstance(value, dict):
            raise _mismatch(root, stack, "time", value)
        sec = value.get("sec", value.get("secs", 0))
        nsec = value.get("nanosec", value.get("nsecs", 0))
        for part in (sec, nsec):
            if isinstance(part, bool) or not isinstance(part, int):
                raise _mismatch(root, stack, "int32", part)
        return dict(zip(profile.time_keys, (sec, nsec)))
    if field_type in _PRIMITIVES:
        # an int in a float field is what JSON gives for 1.0: accepted (bool is an int in Python, as in rosbridge)
        if field_type in _FLOATS and isinstance(value, int):
            try:
                return float(value)
            except OverflowError:  # an integer beyond any float, such as 10**400
                raise MessageError(f"{root} message requires a {field_type} for field {'.'.join(stack)}, but got an integer of {value.bit_length()} bits") from None
        if field_type in _FLOATS and isinstance(value, float):
            return value
        if field_type in _INTS and isinstance(value, int) and not isinstance(value, bool):
            return value
        if field_type == "bool" and isinstance(value, bool):
            return value
        if field_type == "string" and isinstance(value, str):
            return value
        raise _mismatch(root, stack, field_type, value)
    return _populate_message(value, field_type, root, stack, profile)


def populate_service_args(args: Any, service_type: str, profile: Profile) -> dict[str, Any]:
    """The request of ``service_type`` from call_service ``args``: a dict, or a list in field order."""
    request_fields = SERVICES[service_type][0]
    if isinstance(args, list):
        if len(args) > len(request_fields):
            raise MessageError(f"{service_type} request takes {len(request_fields)} arguments, got {len(args)}")
        args = {name: item for (name, _), item in zip(request_fields, args)}
    if args is None:
        args = {}
    if not isinstance(args, dict):
        raise MessageError(f"Expected a JSON object or list for the arguments of {service_type} but received a {type(args).__name__}")
    fields = dict(request_fields)
    out = {name: _default(ftype, profile) for name, ftype in request_fields}
    for name, item in args.items():
        if name not in fields:
            raise MessageError(f"Message type {service_type}Request does not have a field {name}")
        out[name] = _populate_field(item, fields[name], f"{service_type}Request", [name], profile)
    return out
