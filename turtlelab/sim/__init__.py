"""The 2D simulator: worlds, exact ray casting and collisions, and the simulated Burger."""

from ..shapes import Bay, Box, Circle, Goal, Wall
from .noise import SimNoise
from .raycast import cast_rays
from .robot import SUBSTEP_S, SimRobot
from .world import World, load_world, world_names

__all__ = [
    "SimRobot",
    "SimNoise",
    "SUBSTEP_S",
    "World",
    "load_world",
    "world_names",
    "Wall",
    "Box",
    "Circle",
    "Goal",
    "Bay",
    "cast_rays",
]
