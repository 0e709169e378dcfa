"""Messages as bytes, the way ROS itself carries them: ROS 1 serialisation on Noetic, CDR on ROS 2.

rosbridge JSON (the dicts of :mod:`turtlelab.ros.messages`) is what a rosbridge client
sees; a bag on disk and Foxglove's ``cbor-raw`` subscription hold the message as the ROS
middleware serialises it. The `rosbags <https://ternaris.gitlab.io/rosbags/>`_ typestores
of each distribution know every field's type and do the serialising; this module only
maps between their message objects and rosbridge's dicts:

* :func:`serialize` / :func:`deserialize`: dict <-> bytes (ROS 1 on Noetic, CDR with its
  4-byte header on ROS 2), through :func:`to_ros` / :func:`from_ros`;
* :func:`typedef_full_text`: the definition text with every dependency, as rosapi's
  ``topics_and_raw_types`` gives it (``gendeps --cat``: the type first, then
  ``MSG: pkg/Type`` blocks separated by lines of ``=``);
* :func:`ros_type_name`: ``pkg/msg/Type``, the typestores' spelling of ``pkg/Type``.

rosbags is an optional dependency (``pip install "turtlelab[bags]"``), imported on first use.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from ..errors import MessageError, MissingExtraError
from .profiles import Profile

__all__ = ["typestore", "ros_type_name", "typedef_full_text", "to_ros", "from_ros", "serialize", "deserialize"]

# ROS 1 packages the Noetic typestore lacks; their .msg text, as in the package
_EXTRA_ROS1_TYPES = {
    "tf2_msgs/msg/TFMessage": "geometry_msgs/TransformStamped[] transforms\n",
}
_DTYPES = {
    "bool": np.bool_, "byte": np.uint8, "char": np.uint8, "octet": np.uint8,
    "int8": np.int8, "uint8": np.uint8, "int16": np.int16, "uint16": np.uint16,
    "int32": np.int32, "uint32": np.uint32, "int64": np.int64, "uint64": np.uint64,
    "float32": np.float32, "float64": np.float64,
}  # fmt: skip
_TIME_TYPES = ("builtin_interfaces/msg/Time", "builtin_interfaces/msg/Duration")
# Nodetype values of rosbags.interfaces (kept as numbers so this module loads without rosbags)
_BASE, _NAME, _ARRAY, _SEQUENCE = 1, 2, 3, 4


def _typesys():
    try:
        from rosbags import typesys
    except ImportError:
        raise MissingExtraError("rosbags", "bags", "serialising ROS messages (bags, Foxglove's cbor-raw)") from None
    return typesys


@functools.lru_cache(maxsize=None)
def _store(name: str, ros_version: int):
    typesys = _typesys()
    stores = {"noetic": typesys.Stores.ROS1_NOETIC, "humble": typesys.Stores.ROS2_HUMBLE, "jazzy": typesys.Stores.ROS2_JAZZY}
    if name not in stores:  # a profile of another distribution: the nearest store of its ROS version
        name = "noetic" if ros_version == 1 else "jazzy"
    store = typesys.get_typestore(stores[name])
    if ros_version == 1:
        extra = {}
        for type_name, text in _EXTRA_ROS1_TYPES.items():
            extra.update(typesys.get_types_from_msg(text, type_name))
        store.register(extra)
    return store


def typestore(profile: Profile):
    """The rosbags typestore of ``profile``'s distribution (built once)."""
    return _store(profile.name, profile.ros_version)


def ros_type_name(canonical: str) -> str:
    """``pkg/msg/Type`` for ``pkg/Type`` (a name with ``/msg/`` passes through)."""
    package, _, message = canonical.rpartition("/")
    return canonical if package.endswith("/msg") else f"{package}/msg/{message}"


def _known(type_name: str, profile: Profile) -> str:
    name = ros_type_name(type_name)
    if name not in typestore(profile).fielddefs:
        raise MessageError(f"{type_name} is not a message type of ROS {profile.name}")
    return name


def typedef_full_text(canonical: str, profile: Profile) -> str:
    """The full definition text of ``canonical`` on ``profile``, dependencies appended, as rosapi gives it."""
    text, _ = typestore(profile).generate_msgdef(_known(canonical, profile), ros_version=profile.ros_version)
    return text


# ----- dict <-> message object ----------------------------------------------------------------------
def to_ros(message: dict[str, Any], canonical: str, profile: Profile):
    """The typestore's message object for a rosbridge dict (null floats are NaN, a ROS 1 time {secs, nsecs})."""
    return _build(message, _known(canonical, profile), typestore(profile), [])


def _build(value, type_name: str, store, path: list[str]):
    if not isinstance(value, dict):
        raise MessageError(f"{'.'.join(path) or type_name} must be an object of type {type_name}, got {type(value).__name__}")
    if type_name in _TIME_TYPES:
        sec = value.get("sec", value.get("secs", 0))
        nanosec = value.get("nanosec", value.get("nsecs", 0))
        return store.types[type_name](sec=int(sec), nanosec=int(nanosec))
    _, fields = store.fielddefs[type_name]
    unknown = set(value) - {name for name, _ in fields}
    if unknown:
        raise MessageError(f"{type_name} has no field {'.'.join(path + [sorted(unknown)[0]])}")
    kwargs = {name: _field(value.get(name), spec, store, path + [name]) for name, spec in fields}
    return store.types[type_name](**kwargs)


def _field(value, spec, store, path):
    kind, detail = spec
    if kind == _NAME:
        return _build({} if value is None else value, detail, store, path)
    if kind in (_ARRAY, _SEQUENCE):
        (inner_kind, inner_detail), _ = detail
        items = [] if value is None else value
        if inner_kind == _BASE and inner_detail[0] in _DTYPES:
            numbers = [math.nan if v is None else v for v in items]
            return np.asarray(numbers, dtype=_DTYPES[inner_detail[0]])
        return [_field(item, (inner_kind, inner_detail), store, path) for item in items]
    base = detail[0]
    if base == "string":
        return "" if value is None else str(value)
    if base == "bool":
        return bool(value)
    if base in ("float32", "float64"):
        return math.nan if value is None else float(value)
    return 0 if value is None else int(value)


def from_ros(obj, profile: Profile) -> dict[str, Any]:
    """The rosbridge dict of a typestore message object: the inverse of :func:`to_ros`."""
    return _dict(obj, typestore(profile), profile)


def _dict(obj, store, profile: Profile):
    type_name = obj.__msgtype__
    if type_name in _TIME_TYPES:
        return dict(zip(profile.time_keys, (int(obj.sec), int(obj.nanosec))))
    _, fields = store.fielddefs[type_name]
    return {name: _value(getattr(obj, name), spec, store, profile) for name, spec in fields}


def _value(value, spec, store, profile):
    kind, detail = spec
    if kind == _NAME:
        return _dict(value, store, profile)
    if kind in (_ARRAY, _SEQUENCE):
        (inner_kind, inner_detail), _ = detail
        if isinstance(value, np.ndarray):
            return value.tolist()
        return [_value(item, (inner_kind, inner_detail), store, profile) for item in value]
    return value.item() if isinstance(value, np.generic) else value


# ----- bytes ----------------------------------------------------------------------------------------
def serialize(message: dict[str, Any], canonical: str, profile: Profile) -> bytes:
    """``message`` serialised as ``profile``'s middleware carries it: ROS 1 on Noetic, CDR on ROS 2."""
    store, name = typestore(profile), _known(canonical, profile)
    obj = to_ros(message, canonical, profile)
    data = store.serialize_ros1(obj, name) if profile.ros_version == 1 else store.serialize_cdr(obj, name)
    return bytes(data)


def deserialize(data: bytes, canonical: str, profile: Profile) -> dict[str, Any]:
    """The rosbridge dict of serialised ``data``: the inverse of :func:`serialize`."""
    store, name = typestore(profile), _known(canonical, profile)
    obj = store.deserialize_ros1(data, name) if profile.ros_version == 1 else store.deserialize_cdr(data, name)
    return from_ros(obj, profile)
