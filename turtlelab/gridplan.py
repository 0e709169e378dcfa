"""Shortest safe paths on a grid built from LiDAR points: a clearance map and A*.

A differential-drive robot can turn on the spot, so a path of straight segments joined by
turns in place is always drivable within any velocity limits. While it turns in place its
footprint sweeps the circle of its bounding radius R, so a path whose every point keeps a
clearance  c >= R + margin  from every obstacle point is safe for the whole footprint,
both while driving straight and while turning at a corner.

1. Occupancy: every obstacle point marks its cell.
2. Clearance: the Euclidean distance transform gives each cell's distance to the nearest
   occupied cell (``scipy.ndimage.distance_transform_edt``).
3. The cheapest path over the 8-connected free cells (clearance >= required), with step cost
       length * (1 + k / clearance)
   so that among short paths it prefers the ones that keep away from obstacles (Dijkstra's
   algorithm, ``scipy.sparse.csgraph.dijkstra``).
4. The cell path is shortened by dropping every vertex whose neighbours see each other
   through free cells (line of sight sampled at a quarter cell).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._validate import point_array, positive_float
from .errors import ConfigError, TurtlelabError

__all__ = ["ClearanceGrid", "plan_path", "NoPathError"]


class NoPathError(TurtlelabError, RuntimeError):
    """No path keeps the required clearance between the start and the goal.

    Not a bad argument (a ConfigError): the arguments were fine, the map just has no way
    through. Callers that plan on a growing map catch it and try again later.
    """


@dataclass(frozen=True)
class ClearanceGrid:
    """Distance [m] from each cell centre to the nearest obstacle point.

    origin_m: (x, y) of the centre of cell (0, 0); cell_m: cell size; clearance_m: (ny, nx).
    """

    origin_m: np.ndarray
    cell_m: float
    clearance_m: np.ndarray

    @classmethod
    def from_points(cls, points, bounds_m, cell_m: float = 0.025) -> ClearanceGrid:
        """A grid over ``bounds_m`` = (xmin, ymin, xmax, ymax) with obstacles at ``points`` (n, 2)."""
        from scipy.ndimage import distance_transform_edt

        cell_m = positive_float("cell_m", cell_m)
        xmin, ymin, xmax, ymax = (float(b) for b in bounds_m)
        if not (xmax > xmin and ymax > ymin):
            raise ConfigError(f"bounds_m must be (xmin, ymin, xmax, ymax) with max > min, got {bounds_m!r}")
        nx, ny = int(math.ceil((xmax - xmin) / cell_m)) + 1, int(math.ceil((ymax - ymin) / cell_m)) + 1
        free = np.ones((ny, nx), dtype=bool)
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        ij = np.round((points - (xmin, ymin)) / cell_m).astype(int)
        keep = (ij[:, 0] >= 0) & (ij[:, 0] < nx) & (ij[:, 1] >= 0) & (ij[:, 1] < ny)
        free[ij[keep, 1], ij[keep, 0]] = False
        # cells beyond the bounds count as obstacles: pad with a ring of occupied cells
        padded = np.pad(free, 1, constant_values=False)
        clearance = distance_transform_edt(padded)[1:-1, 1:-1] * cell_m
        return cls(np.array([xmin, ymin]), cell_m, clearance)

    @property
    def shape(self) -> tuple[int, int]:
        return self.clearance_m.shape

    def cell_of(self, point_W) -> tuple[int, int]:
        """(row, column) of the cell holding ``point_W``, clipped to the grid."""
        i, j = np.round((np.asarray(point_W, dtype=float) - self.origin_m) / self.cell_m).astype(int)
        ny, nx = self.shape
        return int(np.clip(j, 0, ny - 1)), int(np.clip(i, 0, nx - 1))

    def center_of(self, cell) -> np.ndarray:
        return self.origin_m + self.cell_m * np.array([cell[1], cell[0]], dtype=float)

    def clearance_at(self, points_W) -> np.ndarray:
        """Clearance [m] of the cells holding each point (n, 2)."""
        p = np.asarray(points_W, dtype=float).reshape(-1, 2)
        ij = np.round((p - self.origin_m) / self.cell_m).astype(int)
        ny, nx = self.shape
        return self.clearance_m[np.clip(ij[:, 1], 0, ny - 1), np.clip(ij[:, 0], 0, nx - 1)]

    def segment_clear(self, a_W, b_W, required_m: float) -> bool:
        """True when every point of the segment a -> b keeps ``required_m`` of clearance."""
        return bool(self.segments_clear(a_W, np.asarray(b_W, dtype=float).reshape(1, 2), required_m)[0])

    def segments_clear(self, a_W, b_W, required_m: float) -> np.ndarray:
        """(m,) True where every point of the segment a -> b_k keeps ``required_m`` of clearance.

        a_W: (2,) or (m, 2), b_W: (m, 2). Each segment is sampled every quarter cell or finer:
        n_k = ceil(|b_k - a_k| / (cell / 4)) + 1 samples a + t (b - a), t = i / (n_k - 1); all
        segments at once, the shorter ones repeating their end point up to the longest's count.
        """
        b = np.asarray(b_W, dtype=float).reshape(-1, 2)
        a = np.broadcast_to(np.asarray(a_W, dtype=float), b.shape)
        n = np.maximum(2, np.ceil(np.hypot(*(b - a).T) / (0.25 * self.cell_m)).astype(int) + 1)  # (m,)
        t = np.minimum(np.arange(n.max(initial=2))[None, :] / (n[:, None] - 1), 1.0)  # (m, n_max)
        samples = a[:, None, :] + t[..., None] * (b - a)[:, None, :]
        return np.all(self.clearance_at(samples).reshape(t.shape) >= required_m, axis=1)


_NEIGHBOURS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


def plan_path(grid: ClearanceGrid, start_W, goal_W, required_m: float, *, keep_away: float = 0.05) -> np.ndarray:
    """(k, 2) vertices of a short path from ``start_W`` to ``goal_W`` keeping ``required_m`` clearance.

    The first vertex is the start, the last the goal; consecutive vertices see each other
    through cells of clearance >= ``required_m``. ``keep_away`` [m] weighs clearance
    against length (the k of the step cost). Raises NoPathError when the start or goal
    lack the clearance, or no path exists.

    The cheapest cell path is found by Dijkstra's algorithm (``scipy.sparse.csgraph``, in
    compiled code) on the graph of free cells, each joined to its 8 neighbours by an edge of
    the step cost above; with the straight-line heuristic A* would find a path of the same cost.
    """
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    start, goal = point_array("start_W", start_W), point_array("goal_W", goal_W)
    required_m = positive_float("required_m", required_m)
    clearance = grid.clearance_m
    s, g = grid.cell_of(start), grid.cell_of(goal)
    for name, cell, point in (("start", s, start), ("goal", g, goal)):
        if clearance[cell] < required_m:
            raise NoPathError(
                f"the {name} {point.round(3).tolist()} has {clearance[cell]:.3f} m of clearance, less than the required {required_m:.3f} m"
            )
    ny, nx = clearance.shape
    free = clearance >= required_m
    n = int(np.count_nonzero(free))
    index = np.full((ny + 2, nx + 2), -1, dtype=np.int64)  # node of each free cell, -1 elsewhere and on a ring around the grid
    index[1:-1, 1:-1][free] = np.arange(n)
    keep_factor = np.ones((ny + 2, nx + 2))  # 1 + k / clearance of each free cell
    keep_factor[1:-1, 1:-1][free] = 1.0 + keep_away / clearance[free]

    def shifted(array, dr, dc):  # the value at each node's neighbour (r + dr, c + dc), (n,)
        return array[1 + dr : ny + 1 + dr, 1 + dc : nx + 1 + dc][free]

    # each node's 8 neighbours, in the order of _NEIGHBOURS, which is the order of their node numbers
    neighbour = np.stack([shifted(index, dr, dc) for dr, dc in _NEIGHBOURS], axis=1)  # (n, 8)
    # step cost: length * (1 + k / clearance of the cell stepped into)
    cost = np.stack([grid.cell_m * math.hypot(dr, dc) * shifted(keep_factor, dr, dc) for dr, dc in _NEIGHBOURS], axis=1)
    edge = neighbour >= 0
    # the graph as a sparse matrix, row i holding node i's edges: built as compressed rows directly
    graph = csr_matrix((cost[edge], neighbour[edge], np.concatenate([[0], np.cumsum(np.count_nonzero(edge, axis=1))])), shape=(n, n))
    node = index[1:-1, 1:-1]
    i_start, i_goal = int(node[s]), int(node[g])
    _, parent = dijkstra(graph, indices=i_start, return_predecessors=True)
    if i_goal != i_start and parent[i_goal] < 0:
        raise NoPathError(f"no path from {start.round(3).tolist()} to {goal.round(3).tolist()} keeps {required_m:.3f} m of clearance")
    rows, cols = np.nonzero(free)  # cell of each graph node, in index order
    parent = parent.tolist()
    chain = [i_goal]
    while chain[-1] != i_start:
        chain.append(parent[chain[-1]])
    middle = chain[-2:0:-1]  # the nodes between start and goal, in driving order
    centres = grid.origin_m + grid.cell_m * np.column_stack([cols[middle], rows[middle]]).astype(float)
    points = np.concatenate([start[None, :], centres.reshape(-1, 2), goal[None, :]])
    return _shortcut(grid, points, required_m)


def _shortcut(grid: ClearanceGrid, points: np.ndarray, required_m: float) -> np.ndarray:
    """Greedy line-of-sight simplification: from each kept vertex jump to the farthest visible one
    (the next vertex, a neighbouring cell, when none farther is)."""
    kept = [0]
    while kept[-1] < len(points) - 1:
        i = kept[-1]
        visible = np.flatnonzero(grid.segments_clear(points[i], points[i + 2 :], required_m))  # of vertices i + 2, i + 3, ...
        kept.append(i + 2 + int(visible[-1]) if len(visible) else i + 1)
    return points[kept]
