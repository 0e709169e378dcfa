"""Worlds seen from lab code that runs on either backend.

A world file plays two parts. For the simulator it *is* the world: walls, posts and boxes
the rays hit. For a lab on the real robot it is the *map of the room*: where the posts
stand, where the goals and the parking bay are. So::

    room = turtlelab.load_world("square")    # the map, on either backend (a file read as data)
    world = turtlelab.sim_world(robot)       # the simulated world; None on a real robot

and a cell that needs what only a simulator knows (the ground truth, the exact shapes the
rays hit) says so with ``if world is not None:``. Nothing here imports the simulator until
a world file is read.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from .contract import ContractError, Robot
from .errors import ConfigError

if TYPE_CHECKING:  # pragma: no cover - for the annotations only
    from .sim.world import World

__all__ = ["load_world", "sim_world"]


def load_world(name_or_path: str | Path) -> World:
    """A world file by shipped name ("square", "parking") or path: the map of the lab's room.

    The same loader the simulator uses (``turtlelab.sim.load_world``); on a real robot the
    result is data only: landmarks, goals and bays measured in the lab's frame.
    """
    from .sim.world import load_world as _load_world  # a world file is data; nothing is simulated

    return _load_world(name_or_path)


def sim_world(robot: Robot) -> World | None:
    """The world ``robot`` is simulated in, or None when it is a real robot.

    None exactly when there is no ground truth either (``robot.true_pose()`` is None), so
    one test guards every simulator-only check of a lab.
    """
    if not isinstance(robot, Robot):
        raise ConfigError(f"robot must be a turtlelab.Robot (from turtlelab.connect()), got {type(robot).__name__} {robot!r}")
    if robot.true_pose() is None:
        return None
    world = getattr(robot, "world", None)
    if world is None:
        raise ContractError(f"{type(robot).__name__} reports a ground-truth pose but has no .world; a simulator gives both")
    return world
