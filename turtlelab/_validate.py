"""Argument checks shared by the package: each raises a ConfigError naming the argument."""

from __future__ import annotations

import math

import numpy as np

from .errors import ConfigError


def finite_float(name: str, value: object) -> float:
    """``value`` as a float; ConfigError unless it is a finite real number."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a finite number, got {value!r}") from None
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


def pose_array(name: str, value: object) -> np.ndarray:
    """``value`` as a (3,) float array [x, y, theta]; ConfigError unless finite and of that shape."""
    try:
        pose = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a pose [x, y, theta] of 3 finite numbers, got {value!r}") from None
    if pose.shape != (3,) or not np.all(np.isfinite(pose)):
        raise ConfigError(f"{name} must be a pose [x, y, theta] of 3 finite numbers, got {value!r}")
    return pose


def point_array(name: str, value: object) -> np.ndarray:
    """``value`` as a (2,) float array [x, y]; ConfigError unless finite and of that shape."""
    try:
        point = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a point [x, y] of 2 finite numbers, got {value!r}") from None
    if point.shape != (2,) or not np.all(np.isfinite(point)):
        raise ConfigError(f"{name} must be a point [x, y] of 2 finite numbers, got {value!r}")
    return point
