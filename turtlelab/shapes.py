"""Shapes of a world (the simulated one, or the map of the room): walls, boxes, circles, goals and parking bays.

All coordinates are in the world frame [m]; headings are [rad]. A name says what it holds:
a point carries its frame (``center_W``: metres in W), a length its unit (``radius_m``). A world's geometry is
flattened once into arrays (segments and circles) that the ray caster and the collision
checker use.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .frames import rotation
from .geometry import polyline_segments

__all__ = ["Wall", "Box", "Circle", "Goal", "Bay"]


@dataclass(frozen=True)
class Wall:
    """A straight wall from ``start_W`` to ``end_W`` [m], of no thickness."""

    start_W: tuple[float, float]
    end_W: tuple[float, float]

    def segments(self) -> np.ndarray:
        return np.array([[self.start_W, self.end_W]], dtype=float)


def _rectangle_corners(center_W, heading_rad: float, length_m: float, width_m: float) -> np.ndarray:
    """(4, 2) corners of a rectangle, counter-clockwise; length runs along the heading."""
    half = 0.5 * np.array([[-length_m, -width_m], [length_m, -width_m], [length_m, width_m], [-length_m, width_m]])
    return half @ rotation(heading_rad).T + np.asarray(center_W, dtype=float)


@dataclass(frozen=True)
class Box:
    """A solid rectangle around ``center_W``: ``size_m`` = (length along the heading, width) [m]."""

    center_W: tuple[float, float]
    size_m: tuple[float, float]
    heading_rad: float = 0.0

    def corners(self) -> np.ndarray:
        return _rectangle_corners(self.center_W, self.heading_rad, *self.size_m)

    def segments(self) -> np.ndarray:
        return polyline_segments(self.corners(), closed=True)


@dataclass(frozen=True)
class Circle:
    """A solid disc (a post, a bin) around ``center_W``, of ``radius_m``."""

    center_W: tuple[float, float]
    radius_m: float


@dataclass(frozen=True)
class Goal:
    """A named point ``position_W`` to drive to; ``heading_rad`` is None when any heading will do."""

    name: str
    position_W: tuple[float, float]
    heading_rad: float | None = None


@dataclass(frozen=True)
class Bay:
    """A parking bay: a clear rectangle ``size_m`` = (depth, width) [m] entered along ``heading_rad``.

    A robot parked in the bay stands at ``center_W`` facing ``heading_rad``. With ``walls`` the
    bay is a three-sided box: a back wall across the far end and two side walls; the open
    side faces -heading, where the robot drives in.
    """

    name: str
    center_W: tuple[float, float]
    size_m: tuple[float, float]
    heading_rad: float = 0.0
    walls: bool = True

    def corners(self) -> np.ndarray:
        """(4, 2) corners of the clear area: back-right, ... counter-clockwise from entrance-right."""
        return _rectangle_corners(self.center_W, self.heading_rad, *self.size_m)

    def segments(self) -> np.ndarray:
        if not self.walls:
            return np.zeros((0, 2, 2))
        entrance_right, back_right, back_left, entrance_left = self.corners()
        return np.array([[entrance_right, back_right], [back_right, back_left], [back_left, entrance_left]])

    @property
    def pose(self) -> np.ndarray:
        """(3,) the parked pose [x, y, theta]."""
        return np.array([self.center_W[0], self.center_W[1], self.heading_rad], dtype=float)

    def contains(self, points_W) -> np.ndarray:
        """True for each (n, 2) point inside the clear area."""
        d = np.asarray(points_W, dtype=float) - np.asarray(self.center_W, dtype=float)
        c, s = np.cos(self.heading_rad), np.sin(self.heading_rad)
        along, across = d @ np.array([c, s]), d @ np.array([-s, c])
        return (np.abs(along) <= 0.5 * self.size_m[0]) & (np.abs(across) <= 0.5 * self.size_m[1])
