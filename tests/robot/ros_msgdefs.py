"""Rosbridge JSON messages built from, and checked against, the official message definitions.

The definitions come from the ``rosbags`` typestores of Noetic, Humble and Jazzy. On the
wire rosbridge spells a ROS 1 time {secs, nsecs} (the typestore normalises it to
{sec, nanosec}); that renaming is applied here.
"""

from __future__ import annotations

import math

import pytest

typesys = pytest.importorskip("rosbags.typesys", reason="the message-definition oracle needs rosbags (the test extra)")

STORES = {
    "noetic": typesys.Stores.ROS1_NOETIC,
    "humble": typesys.Stores.ROS2_HUMBLE,
    "jazzy": typesys.Stores.ROS2_JAZZY,
}
_NUMBER_TYPES = {"float32", "float64"}
_INT_TYPES = {"int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "byte", "char"}


def _store(profile: str):
    return typesys.get_typestore(STORES[profile])


def _full(type_name: str) -> str:
    package, _, message = type_name.rpartition("/")
    return type_name if "/msg/" in type_name else f"{package.split('/')[0]}/msg/{message}"


def _fields(store, type_name: str, ros1: bool) -> list[tuple[str, tuple]]:
    name = _full(type_name)
    if name == "builtin_interfaces/msg/Time" and ros1:
        return [("secs", (1, ("int32", 0))), ("nsecs", (1, ("uint32", 0)))]
    return [(field, (int(kind), detail)) for field, (kind, detail) in store.fielddefs[name][1]]


def example(profile: str, type_name: str, **overrides) -> dict:
    """A message of ``type_name`` with every field at its zero value, then ``overrides`` merged in."""
    store, ros1 = _store(profile), profile == "noetic"

    def build(name):
        return {field: value(spec) for field, spec in _fields(store, name, ros1)}

    def value(spec):
        kind, detail = spec
        if kind == 1:  # BASE
            base = detail[0]
            return {"string": "", "bool": False}.get(base, 0 if base in _INT_TYPES else 0.0)
        if kind == 2:  # NAME
            return build(detail)
        if kind == 3:  # ARRAY of fixed length
            return [value(detail[0]) for _ in range(detail[1])]
        return []  # SEQUENCE

    message = build(type_name)
    _merge(message, overrides)
    return message


def _merge(target: dict, overrides: dict) -> None:
    for key, new in overrides.items():
        if key not in target:
            raise KeyError(f"{key!r} is no field of this message")
        if isinstance(new, dict) and isinstance(target[key], dict):
            _merge(target[key], new)
        else:
            target[key] = new


def shape_errors(profile: str, type_name: str, message: object) -> list[str]:
    """Every way ``message`` differs from the definition of ``type_name`` (empty: it matches)."""
    store, ros1 = _store(profile), profile == "noetic"
    errors: list[str] = []

    def check(name, msg, path):
        if not isinstance(msg, dict):
            errors.append(f"{path or 'message'}: expected an object of {name}, got {msg!r}")
            return
        fields = dict(_fields(store, name, ros1))
        for extra in sorted(set(msg) - set(fields)):
            errors.append(f"{path}{extra}: no such field in {name}")
        for missing in sorted(set(fields) - set(msg)):
            errors.append(f"{path}{missing}: missing (field of {name})")
        for field, spec in fields.items():
            if field in msg:
                check_value(spec, msg[field], f"{path}{field}")

    def check_value(spec, value, path):
        kind, detail = spec
        if kind == 1:
            base = detail[0]
            if base in _NUMBER_TYPES:
                ok = value is None or (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value))
            elif base in _INT_TYPES:
                ok = isinstance(value, int) and not isinstance(value, bool)
            elif base == "bool":
                ok = isinstance(value, bool)
            else:
                ok = isinstance(value, str)
            if not ok:
                errors.append(f"{path}: {value!r} is not a JSON {base}")
        elif kind == 2:
            check(detail, value, f"{path}.")
        else:
            length = detail[1] if kind == 3 else None
            if not isinstance(value, list) or (length and len(value) != length):
                errors.append(f"{path}: expected a list{f' of {length}' if length else ''}, got {value!r}")
            else:
                for i, item in enumerate(value):
                    check_value(detail[0], item, f"{path}[{i}]")

    check(type_name, message, "")
    return errors
