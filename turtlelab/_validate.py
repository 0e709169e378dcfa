"""Argument checks shared by the package: each raises a ConfigError naming the argument."""

from __future__ import annotations

import math
import numbers
import reprlib

import numpy as np

from .errors import ConfigError


def real_number(name: str, value: object) -> float:
    """``value`` as a float; ConfigError unless it is a real number.

    Real numbers are ints, floats, fractions and numpy's integer and floating scalars or 0-d
    arrays. Not numbers, though ``float()`` would take them: text (``"0.1"``, ``b"0.1"``,
    bytearray), booleans (``True`` would be 1.0), complex numbers, and anything whose
    ``float()`` fails (an integer or fraction too large for a float: ``10**400``).
    """
    if type(value) is float or type(value) is np.float64:
        return float(value)  # the common case, answered before the general checks below
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]  # the 0-d array's scalar
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{name} must be a finite number, got {reprlib.repr(value)} ({type(value).__name__}; an int or a float is needed)")
    try:
        return float(value)
    except OverflowError:
        raise ConfigError(f"{name} must be a finite number, got {reprlib.repr(value)}: too large for a float") from None
    except Exception as error:  # a Real whose __float__ fails: its own error, named
        raise ConfigError(f"{name} must be a finite number, got {reprlib.repr(value)} ({type(value).__name__}), whose float() fails: {error!r}") from None


def finite_float(name: str, value: object) -> float:
    """``value`` as a float; ConfigError unless it is a finite real number (see :func:`real_number`)."""
    number = real_number(name, value)
    if not math.isfinite(number):
        raise ConfigError(f"{name} must be a finite number, got {value!r}")
    return number


def positive_float(name: str, value: object) -> float:
    """``value`` as a float; ConfigError unless finite and > 0."""
    number = finite_float(name, value)
    if number <= 0.0:
        raise ConfigError(f"{name} must be > 0, got {value!r}")
    return number


def nonnegative_float(name: str, value: object) -> float:
    """``value`` as a float; ConfigError unless finite and >= 0."""
    number = finite_float(name, value)
    if number < 0.0:
        raise ConfigError(f"{name} must be >= 0, got {value!r}")
    return number


def _vector(name: str, value: object, size: int, what: str) -> np.ndarray:
    """``value`` as a (size,) float array; ConfigError naming ``what`` unless finite and of that size."""
    try:
        vector = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        vector = None
    # a few numbers: math.isfinite on each is several times cheaper than np.isfinite and all()
    if vector is None or vector.shape != (size,) or not all(map(math.isfinite, vector.tolist())):
        # the message is built only on failure: formatting an array costs more than the check
        raise ConfigError(f"{name} must be {what} of {size} finite numbers, got {value!r}")
    return vector


def pose_array(name: str, value: object) -> np.ndarray:
    """``value`` as a (3,) float array [x, y, theta]; ConfigError unless finite and of that shape."""
    return _vector(name, value, 3, "a pose [x, y, theta]")


def point_array(name: str, value: object) -> np.ndarray:
    """``value`` as a (2,) float array [x, y]; ConfigError unless finite and of that shape."""
    return _vector(name, value, 2, "a point [x, y]")


def probability_float(name: str, value: object) -> float:
    """``value`` as a float; ConfigError unless it lies strictly between 0 and 1."""
    number = finite_float(name, value)
    if not 0.0 < number < 1.0:
        raise ConfigError(f"{name} must lie in (0, 1), got {value!r}")
    return number


def integer_at_least(name: str, value: object, minimum: int) -> int:
    """``value`` as an int; ConfigError unless it is an integer (not a bool) >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ConfigError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def points_array(name: str, value: object, *, min_points: int = 0) -> np.ndarray:
    """``value`` as a new (n, 2) float array of [x, y] rows; ConfigError unless finite, of that
    shape, and holding at least ``min_points`` rows."""
    try:
        points = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be an (n, 2) array of finite [x, y] points, got {value!r}") from None
    if points.ndim != 2 or points.shape[1] != 2:
        raise ConfigError(f"{name} must be an (n, 2) array of finite [x, y] points, got shape {points.shape}")
    if not np.all(np.isfinite(points)):
        bad = int(np.sum(~np.all(np.isfinite(points), axis=1)))
        raise ConfigError(f"{name} must hold finite [x, y] points only, got {bad} row(s) with NaN or inf (drop invalid beams first)")
    if points.shape[0] < min_points:
        raise ConfigError(f"{name} must hold at least {min_points} point(s), got {points.shape[0]}")
    return points


def instance_of(name: str, value: object, kind: type, public_name: str):
    """``value`` itself; ConfigError unless it is an instance of ``kind`` (called ``public_name``)."""
    if not isinstance(value, kind):
        raise ConfigError(f"{name} must be a {public_name}, got {reprlib.repr(value)} ({type(value).__name__})")
    return value
