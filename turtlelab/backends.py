"""The backend switch: ``connect()`` gives a Robot on the simulator or on the real TurtleBot3.

The backend comes from the ``backend`` argument, else the TURTLELAB_BACKEND environment
variable, else "sim". So one notebook runs unchanged in class (``TURTLELAB_BACKEND=ros``)
and in CI (the default simulator).
"""

from __future__ import annotations

import importlib
import inspect
import os

from .contract import Robot
from .errors import ConfigError, unknown_name_error

__all__ = ["connect", "BACKENDS", "BACKEND_ENV"]

BACKEND_ENV = "TURTLELAB_BACKEND"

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

    sim options: world, start, seed, noise, limits (see ``turtlelab.sim.SimRobot``).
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
    return factory(**options)
