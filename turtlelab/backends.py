"""The backend switch: ``connect()`` gives a Robot on the simulator or on the real TurtleBot3.

The backend comes from the ``backend`` argument, else the TURTLELAB_BACKEND environment
variable, else "sim". So one notebook runs unchanged in class (``TURTLELAB_BACKEND=ros``)
and in CI (the default simulator). Likewise the simulator's LiDAR: the ``lidar`` option,
else TURTLELAB_LIDAR ("lds01" or "lds02"), else the LDS-01; a real robot's scans carry
their own LiDAR's geometry, so the ros backend does not read it.
"""

from __future__ import annotations

import importlib
import inspect
import os

from .contract import Robot
from .errors import ConfigError, unknown_name_error

__all__ = ["connect", "BACKENDS", "BACKEND_ENV", "LIDAR_ENV"]

BACKEND_ENV = "TURTLELAB_BACKEND"
LIDAR_ENV = "TURTLELAB_LIDAR"

# backend name -> "module:factory"; the module is imported only when that backend is used
BACKENDS = {
    "sim": "turtlelab.sim.robot:SimRobot",
    "ros": "turtlelab.robot:connect_ros",
}


def _factory(name: str):
    module_name, attribute = BACKENDS[name].split(":")
    return getattr(importlib.import_module(module_name), attribute)


def _option_names(factory) -> list[str]:
    parameters = inspect.signature(factory).parameters.values()
    if any(p.kind is p.VAR_KEYWORD for p in parameters):
        return []  # the factory checks its own options
    return [p.name for p in parameters if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]


def connect(backend: str | None = None, **options) -> Robot:
    """A robot on ``backend`` ("sim" or "ros"), configured by keyword ``options``.

    sim options: world, start, seed, noise, limits, lidar (see ``turtlelab.sim.SimRobot``;
    lidar also from TURTLELAB_LIDAR, on the ros backend too: there it names the robot's LiDAR).
    An unknown backend or option is a ConfigError that lists what is allowed.
    """
    if backend is None:
        source = f"the {BACKEND_ENV} environment variable"
        backend = os.environ.get(BACKEND_ENV, "").strip() or "sim"
    else:
        source = "backend"
    if not isinstance(backend, str) or backend not in BACKENDS:
        error = unknown_name_error("backend", backend, BACKENDS)
        raise ConfigError(f"{error} (from {source})" if source != "backend" else str(error))
    factory = _factory(backend)
    allowed = _option_names(factory)
    for key in options:
        if allowed and key not in allowed:
            raise unknown_name_error(f"option for the {backend!r} backend", key, allowed)
    if "lidar" not in options and os.environ.get(LIDAR_ENV, "").strip():
        from .spec import lidar_named

        try:
            options["lidar"] = lidar_named(os.environ[LIDAR_ENV].strip())
        except ConfigError as error:
            raise ConfigError(f"{error} (from the {LIDAR_ENV} environment variable)") from None
    return factory(**options)
