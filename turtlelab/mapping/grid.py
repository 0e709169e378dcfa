"""An occupancy grid in log-odds, updated from LiDAR scans by exact ray traversal.

Each cell holds the log-odds of being occupied,  l = log(p / (1 - p)),  0 = unknown. A
scan taken at pose_WR updates, for every valid beam, the cells it passes through (free)
and the cell of its return (occupied), with the inverse sensor model of Thrun, Burgard
and Fox (Probabilistic Robotics, ch. 9):

    l <- clip(l + l_free, l_min, l_max)     cells a beam passed through
    l <- clip(l + l_occ,  l_min, l_max)     cells holding a return

Each cell is updated at most once per scan, and a cell that holds a return is not also
cleared by a neighbouring beam (as OctoMap does): many beams fan out of the sensor, and
counting every one of them would clear the cells near the robot far faster than those
far away. The clip bounds keep the map able to change its mind (a door opens).

Beams without a valid return are skipped entirely. The LDS-01 reports "nothing within
3.5 m" and "measurement failed" with the same 0.0, so a beam without a return cannot be
trusted to have travelled to its maximum range; clearing along it would erase walls on
every dropout.

Frames: the grid is axis-aligned in the world frame W. Cell (iy, ix) covers
x in [x0 + ix res, x0 + (ix + 1) res), y in [y0 + iy res, y0 + (iy + 1) res), with
(x0, y0) = ``origin_m``; arrays are indexed [iy, ix], row 0 at the bottom (smallest y).
The beams start at the LiDAR (32 mm behind the axle on the Burger, ``Scan.lidar_offset_R``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._validate import nonnegative_float, point_array, pose_array, positive_float, probability_float
from ..errors import ConfigError
from ..frames import robot_to_world
from ..readings import Scan
from .raytrace import traverse_cells

__all__ = ["SensorModel", "OccupancyGrid", "UpdateStats", "logit", "probability"]


def logit(p):
    """l = log(p / (1 - p)), the log-odds of a probability."""
    p = np.asarray(p, dtype=float)
    return np.log(p) - np.log1p(-p)


def probability(log_odds):
    """p = 1 / (1 + exp(-l)), the probability of a log-odds."""
    return 1.0 / (1.0 + np.exp(-np.asarray(log_odds, dtype=float)))


@dataclass(frozen=True)
class SensorModel:
    """The inverse sensor model, as probabilities (OctoMap's defaults).

    p_hit: P(occupied | a return in the cell), > 0.5
    p_miss: P(occupied | a beam passed through), < 0.5
    p_min, p_max: the clip bounds on a cell's probability
    """

    p_hit: float = 0.7
    p_miss: float = 0.4
    p_min: float = 0.12
    p_max: float = 0.97

    def __post_init__(self):
        for name in ("p_hit", "p_miss", "p_min", "p_max"):
            probability_float(name, getattr(self, name))
        if not self.p_hit > 0.5:
            raise ConfigError(f"p_hit must be > 0.5 (a return is evidence of an obstacle), got {self.p_hit!r}")
        if not self.p_miss < 0.5:
            raise ConfigError(f"p_miss must be < 0.5 (a beam passing through is evidence of free space), got {self.p_miss!r}")
        if not self.p_min < 0.5 < self.p_max:
            raise ConfigError(f"the clip bounds must satisfy p_min < 0.5 < p_max, got p_min={self.p_min!r}, p_max={self.p_max!r}")

    @property
    def l_occ(self) -> float:
        return float(logit(self.p_hit))

    @property
    def l_free(self) -> float:
        return float(logit(self.p_miss))

    @property
    def l_min(self) -> float:
        return float(logit(self.p_min))

    @property
    def l_max(self) -> float:
        return float(logit(self.p_max))


class UpdateStats(NamedTuple):
    """What one scan update changed."""

    n_beams: int  # valid beams used
    n_free: int  # cells updated as free
    n_occupied: int  # cells updated as occupied
    n_outside: int  # returns that fell outside the grid (their beams still clear what lies inside)


class OccupancyGrid:
    """A log-odds occupancy grid over the rectangle origin_m + [0, nx res) x [0, ny res).

    shape: (ny, nx) cells; resolution_m: cell side [m]; origin_m: world (x, y) of the
    lower-left corner of cell (0, 0) [m]; sensor: the inverse sensor model.
    ``log_odds`` is the (ny, nx) float array of the map, indexed [iy, ix].
    """

    def __init__(self, shape, resolution_m: float = 0.025, origin_m=(0.0, 0.0), sensor: SensorModel = SensorModel()):
        try:
            ny, nx = (int(n) for n in shape)
        except (TypeError, ValueError):
            raise ConfigError(f"shape must be (ny, nx), two positive integers, got {shape!r}") from None
        if ny <= 0 or nx <= 0 or (ny, nx) != tuple(shape):
            raise ConfigError(f"shape must be (ny, nx), two positive integers, got {shape!r}")
        self.resolution_m = positive_float("resolution_m", resolution_m)
        origin = point_array("origin_m", origin_m)
        if not isinstance(sensor, SensorModel):
            raise ConfigError(f"sensor must be a turtlelab.mapping.SensorModel, got {sensor!r}")
        self.origin_m = origin
        self.sensor = sensor
        self.log_odds = np.zeros((ny, nx))

    @classmethod
    def covering(cls, bounds_m, resolution_m: float = 0.025, margin_m: float = 0.2, sensor: SensorModel = SensorModel()) -> OccupancyGrid:
        """A grid over (xmin, ymin, xmax, ymax) plus ``margin_m`` on every side, e.g. ``world.bounds``."""
        try:
            xmin, ymin, xmax, ymax = (float(b) for b in bounds_m)
        except (TypeError, ValueError):
            raise ConfigError(f"bounds_m must be (xmin, ymin, xmax, ymax), got {bounds_m!r}") from None
        if not (xmax > xmin and ymax > ymin and all(map(math.isfinite, (xmin, ymin, xmax, ymax)))):
            raise ConfigError(f"bounds_m must be finite with xmax > xmin and ymax > ymin, got {bounds_m!r}")
        resolution_m = positive_float("resolution_m", resolution_m)
        margin_m = nonnegative_float("margin_m", margin_m)
        nx = math.ceil((xmax - xmin + 2 * margin_m) / resolution_m - 1e-9)
        ny = math.ceil((ymax - ymin + 2 * margin_m) / resolution_m - 1e-9)
        return cls((ny, nx), resolution_m, (xmin - margin_m, ymin - margin_m), sensor)

    # ----- geometry -------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        return self.log_odds.shape

    @property
    def extent_m(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) of the grid, as matplotlib's ``imshow(extent=...)`` wants."""
        ny, nx = self.shape
        x0, y0 = self.origin_m
        return (x0, x0 + nx * self.resolution_m, y0, y0 + ny * self.resolution_m)

    def to_cell_units(self, points_W) -> np.ndarray:
        """u = (p_W - origin) / resolution: continuous cell coordinates (x, y); cell = floor(u)."""
        return (np.asarray(points_W, dtype=float) - self.origin_m) / self.resolution_m

    def cell_of(self, points_W) -> tuple[np.ndarray, np.ndarray]:
        """(ix, iy) integer cells holding ``points_W`` (n, 2); may lie outside the grid."""
        u = np.floor(self.to_cell_units(points_W)).astype(np.int64)
        return u[..., 0], u[..., 1]

    def cell_centers(self) -> np.ndarray:
        """(ny, nx, 2) world (x, y) of every cell's centre [m]."""
        ny, nx = self.shape
        x = self.origin_m[0] + (np.arange(nx) + 0.5) * self.resolution_m
        y = self.origin_m[1] + (np.arange(ny) + 0.5) * self.resolution_m
        return np.stack(np.meshgrid(x, y), axis=-1)

    def inside(self, ix, iy) -> np.ndarray:
        ny, nx = self.shape
        return (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)

    # ----- reading the map ------------------------------------------------------------------
    @property
    def probability(self) -> np.ndarray:
        """(ny, nx) P(occupied) of every cell."""
        return probability(self.log_odds)

    def occupied(self, threshold: float = 0.65) -> np.ndarray:
        """(ny, nx) True where P(occupied) > threshold (map_server's occupied_thresh)."""
        return self.log_odds > logit(probability_float("threshold", threshold))

    def free(self, threshold: float = 0.196) -> np.ndarray:
        """(ny, nx) True where P(occupied) < threshold (map_server's free_thresh)."""
        return self.log_odds < logit(probability_float("threshold", threshold))

    def copy(self) -> OccupancyGrid:
        grid = OccupancyGrid(self.shape, self.resolution_m, self.origin_m, self.sensor)
        grid.log_odds = self.log_odds.copy()
        return grid

    # ----- updating ---------------------------------------------------------------------------
    def update(self, scan: Scan, pose_WR) -> UpdateStats:
        """Insert ``scan`` taken at robot pose ``pose_WR`` [x, y, theta] in W."""
        if not isinstance(scan, Scan):
            raise ConfigError(f"scan must be a turtlelab.Scan, got {type(scan).__name__}")
        pose = pose_array("pose_WR", pose_WR)
        sensor_W = robot_to_world(np.asarray(scan.lidar_offset_R, dtype=float), pose)
        hits_W = scan.points_world(pose)
        return self.update_points(sensor_W, hits_W)

    def update_points(self, sensor_W, hits_W) -> UpdateStats:
        """Insert beams from the sensor position ``sensor_W`` (2,) to the returns ``hits_W`` (n, 2) in W."""
        hits_W = np.asarray(hits_W, dtype=float).reshape(-1, 2)
        sensor_W = np.asarray(sensor_W, dtype=float).reshape(2)
        if not (np.all(np.isfinite(hits_W)) and np.all(np.isfinite(sensor_W))):
            raise ConfigError("sensor_W and hits_W must be finite; drop invalid beams first (Scan.points_world does)")
        ny, nx = self.shape
        if hits_W.shape[0] == 0:
            return UpdateStats(0, 0, 0, 0)
        start_u = np.broadcast_to(self.to_cell_units(sensor_W), hits_W.shape)
        end_u = self.to_cell_units(hits_W)
        beam, ix, iy = traverse_cells(start_u, end_u)
        # the last cell of each beam holds its return; all the others it only passed through
        is_last = np.r_[beam[1:] != beam[:-1], True]
        inside = self.inside(ix, iy)
        flat = iy * nx + ix
        # each cell once: the cells holding a return, and those only passed through
        is_hit = np.zeros(ny * nx, bool)
        is_hit[flat[is_last & inside]] = True
        is_free = np.zeros(ny * nx, bool)
        is_free[flat[~is_last & inside]] = True
        hit_cells = np.flatnonzero(is_hit)
        free_cells = np.flatnonzero(is_free & ~is_hit)
        s = self.sensor
        cells = self.log_odds.flat  # flat indexing writes through to the map
        # l <- clip(l + l_free, l_min, l_max),   l <- clip(l + l_occ, l_min, l_max)
        cells[free_cells] = np.clip(cells[free_cells] + s.l_free, s.l_min, s.l_max)
        cells[hit_cells] = np.clip(cells[hit_cells] + s.l_occ, s.l_min, s.l_max)
        n_outside = int(np.count_nonzero(is_last & ~inside))
        return UpdateStats(hits_W.shape[0], free_cells.size, hit_cells.size, n_outside)

    def __repr__(self) -> str:
        ny, nx = self.shape
        return f"OccupancyGrid({ny}x{nx} cells of {self.resolution_m} m, origin {self.origin_m.tolist()})"
