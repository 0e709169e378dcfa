"""The 2D simulator: exact ray casting, contact and the simulated Burger (worlds: ``turtlelab.world``)."""

from .noise import SimNoise
from .raycast import cast_rays
from .robot import SUBSTEP_S, SimRobot

__all__ = ["SimRobot", "SimNoise", "SUBSTEP_S", "cast_rays"]
