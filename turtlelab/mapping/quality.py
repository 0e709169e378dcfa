"""How good a map is, against the true world (which only a simulator knows).

Two shares, each with a tolerance of one cell (a wall drawn one cell off is still found):

    found = |{true wall cells with an occupied map cell within one cell}| / |{true wall cells}|
    false = |{occupied map cells more than one cell from every wall}| / |{occupied map cells}|

A true wall cell is one whose centre lies within half a cell of the world's geometry (a
wall, a box edge, a bay wall, the rim of a circle). A smeared map misses walls (they are
spread over cells that later beams clear again) and draws walls where there are none.

The world is any object with ``segments`` (S, 2, 2) and ``circle_array`` (C, 3) rows
[cx, cy, r], as ``turtlelab.World`` has; nothing here imports the simulator.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._validate import instance_of
from ..errors import ConfigError
from ..geometry import distance_to_shapes_m
from .grid import OccupancyGrid

__all__ = ["MapQuality", "distance_to_world_m", "wall_cells", "map_quality"]


class MapQuality(NamedTuple):
    found_share: float  # share of the true wall cells the map found
    false_share: float  # share of the map's occupied cells that lie on no wall
    n_wall_cells: int
    n_occupied_cells: int

    def __str__(self) -> str:
        return (
            f"{100 * self.found_share:.1f} % of {self.n_wall_cells} wall cells found, "
            f"{100 * self.false_share:.1f} % of {self.n_occupied_cells} occupied cells on no wall"
        )


def distance_to_world_m(points_W, world) -> np.ndarray:
    """Distance [m] from each point (..., 2) to the nearest segment or circle rim of ``world``.

    To a segment a + u (b - a):  u* = clip((p - a).(b - a) / |b - a|^2, 0, 1),  d = |p - a - u* (b - a)|;
    to a circle (c, r):  d = | |p - c| - r |.
    """
    try:
        segments = np.asarray(world.segments, dtype=float).reshape(-1, 2, 2)
        circles = np.asarray(world.circle_array, dtype=float).reshape(-1, 3)
    except AttributeError:
        raise ConfigError(f"world must have .segments and .circle_array (a turtlelab.World), got {type(world).__name__}") from None
    return distance_to_shapes_m(points_W, segments, circles)


def wall_cells(grid: OccupancyGrid, world) -> np.ndarray:
    """(ny, nx) True where the world's geometry passes within half a cell of the cell's centre."""
    return distance_to_world_m(grid.cell_centers(), world) <= 0.5 * grid.resolution_m + 1e-12


def _dilate(mask: np.ndarray) -> np.ndarray:
    """Grow a boolean mask by one cell in all 8 directions."""
    padded = np.pad(mask, 1)
    grown = np.zeros_like(mask)
    ny, nx = mask.shape
    for dy in range(3):
        for dx in range(3):
            grown |= padded[dy : dy + ny, dx : dx + nx]
    return grown


def map_quality(grid: OccupancyGrid, world, *, occupied_threshold: float = 0.65) -> MapQuality:
    """The found and false shares of ``grid`` against ``world`` (see the module docstring)."""
    instance_of("grid", grid, OccupancyGrid, "turtlelab.mapping.OccupancyGrid")
    walls = wall_cells(grid, world)
    occupied = grid.occupied(occupied_threshold)
    n_walls, n_occupied = int(walls.sum()), int(occupied.sum())
    found = np.count_nonzero(walls & _dilate(occupied)) / n_walls if n_walls else float("nan")
    false = np.count_nonzero(occupied & ~_dilate(walls)) / n_occupied if n_occupied else float("nan")
    return MapQuality(float(found), float(false), n_walls, n_occupied)
