"""Lab 07's exercises: the log-odds update along one LiDAR beam, and the share of wall cells a map found."""

from __future__ import annotations

import math

import numpy as np

from ..mapping import OccupancyGrid, traverse_cells, wall_cells
from ..spec import BURGER, LDS01
from ..world import load_world
from ._core import Case, Exercise, Mistake

__all__ = ["EXERCISES", "update_beam", "found_share"]

RANGE_MIN_M = LDS01.range_min_m  # 0.12 m
RANGE_MAX_M = LDS01.range_max_m  # 3.5 m
LIDAR_OFFSET_R = BURGER.lidar_offset_R  # (-0.032, 0): the LiDAR sits 32 mm behind the axle


# ----- 7.1 the log-odds update along one beam ----------------------------------------------------
def _beam_cells(grid, pose_WR, bearing_rad, length_m, offset_R=LIDAR_OFFSET_R, heading=True):
    """(ix, iy) of the cells the beam crosses, from the LiDAR's cell to the cell at ``length_m``."""
    x, y, theta = (float(v) for v in pose_WR)
    turn = theta if heading else 0.0
    c, s = math.cos(turn), math.sin(turn)
    # the LiDAR in the world: p_W = t + R(theta) p_R, with p_R the mount offset
    sensor_W = np.array([x + c * offset_R[0] - s * offset_R[1], y + s * offset_R[0] + c * offset_R[1]])
    angle = turn + float(bearing_rad)
    end_W = sensor_W + length_m * np.array([math.cos(angle), math.sin(angle)])
    # continuous cell units u = (p - origin) / resolution; the cell holding u is floor(u)
    start_u = (sensor_W - grid.origin_m) / grid.resolution_m
    end_u = (end_W - grid.origin_m) / grid.resolution_m
    _, ix, iy = traverse_cells(start_u[None], end_u[None])
    return ix, iy


def _update(grid, ix, iy, hit, *, l_free, l_occ, clamp=True, swap=False):
    log_odds = grid.log_odds.copy()
    ny, nx = log_odds.shape
    inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
    hit_mask = np.zeros(ix.size, dtype=bool)
    if hit:
        hit_mask[-1] = True
    lo, hi = (grid.sensor.l_min, grid.sensor.l_max) if clamp else (-np.inf, np.inf)
    for cells, delta in ((~hit_mask & inside, l_free), (hit_mask & inside, l_occ)):
        rows, cols = (ix[cells], iy[cells]) if swap else (iy[cells], ix[cells])
        # l <- clip(l + delta, l_min, l_max)
        log_odds[rows, cols] = np.clip(log_odds[rows, cols] + delta, lo, hi)
    return log_odds


def update_beam(grid, pose_WR, bearing_rad, range_m):
    """The grid's log-odds (ny, nx) after one LiDAR beam; ``grid`` itself is not changed.

    The beam leaves the LiDAR (32 mm behind the axle) at angle theta + bearing_rad. Every
    cell it crosses before its return gets  l <- clip(l + l_free, l_min, l_max);  the cell
    of the return gets  l <- clip(l + l_occ, l_min, l_max).  Cells outside the grid are
    skipped. An invalid beam (NaN, 0.0, below 0.12 m) changes nothing; a beam with nothing
    within range (inf, or beyond 3.5 m) clears the cells along 3.5 m and marks none occupied.
    """
    r = float(range_m)
    if math.isnan(r) or r < RANGE_MIN_M:
        return grid.log_odds.copy()
    hit = r <= RANGE_MAX_M
    ix, iy = _beam_cells(grid, pose_WR, bearing_rad, r if hit else RANGE_MAX_M)
    return _update(grid, ix, iy, hit, l_free=grid.sensor.l_free, l_occ=grid.sensor.l_occ)


def _mistake_71(*, offset=LIDAR_OFFSET_R, heading=True, clamp=True, hit_free=False, max_range_hit=False, probabilities=False, skip_first=False, invalid_hits=False, swap=False):
    """A wrong beam update, written as the reference with one thing changed."""

    def update(grid, pose_WR, bearing_rad, range_m):
        r = float(range_m)
        if math.isnan(r) or (r < RANGE_MIN_M and not invalid_hits):  # invalid_hits: 0.0 taken as a return
            return grid.log_odds.copy()
        hit = r <= RANGE_MAX_M or max_range_hit
        ix, iy = _beam_cells(grid, pose_WR, bearing_rad, min(r, RANGE_MAX_M), offset, heading)
        if skip_first:
            ix, iy = ix[1:], iy[1:]
        s = grid.sensor
        l_free, l_occ = (s.p_miss, s.p_hit) if probabilities else (s.l_free, s.l_occ)
        return _update(grid, ix, iy, hit and not hit_free, l_free=l_free, l_occ=l_occ, clamp=clamp, swap=swap)

    return update


def _grid(shape=(48, 48), resolution_m=0.05, origin_m=(-1.2, -1.2), prior=None):
    """A grid for a case, its log-odds read-only: the update must return a new array."""
    grid = OccupancyGrid(shape, resolution_m, origin_m)
    if prior is not None:
        grid.log_odds = prior(grid)
    grid.log_odds.setflags(write=False)
    return grid


def _saturated(grid):
    """Free cells already at l_min along +x, the cells around x = 0.55 m at l_max."""
    l = np.zeros(grid.shape)
    s = grid.sensor
    l[23:25, 20:34] = s.l_min
    l[22:26, 34:37] = s.l_max
    return l


def _mixed(grid):
    return np.random.default_rng(7).uniform(-1.5, 1.5, grid.shape)


_SMALL = _grid()
_WIDE = _grid((160, 160), 0.05, (-4.0, -4.0))
_CASES_71 = [
    Case((_SMALL, (0.01, 0.0, 0.0), 0.0, 0.5), "straight ahead, a return at 0.5 m"),
    Case((_SMALL, (0.2, -0.3, math.pi / 2), 0.3, 0.7), "facing +y, beam 0.3 rad to the left"),
    Case((_SMALL, (0.0, 0.1, 2.5), -1.0, 0.45), "turned by 2.5 rad: the LiDAR offset turns too"),
    Case((_grid(prior=_mixed), (-0.3, 0.2, -0.7), 0.9, 0.8), "a map that already holds evidence"),
    Case((_grid(prior=_saturated), (0.01, 0.0, 0.0), 0.0, 0.55), "cells already at the clip bounds"),
    Case((_SMALL, (0.3, 0.3, math.pi / 4), 0.0, 0.6), "diagonal: through grid corners"),
    Case((_SMALL, (0.8, 0.0, 0.0), 0.1, 1.2), "the return lies outside the grid"),
    Case((_WIDE, (0.01, 0.0, 0.2), 0.0, math.inf), "inf: nothing within range"),
    Case((_WIDE, (0.01, 0.0, -0.4), 1.0, 4.2), "beyond 3.5 m: nothing within range"),
    Case((_SMALL, (0.01, 0.0, 0.0), 0.0, 0.0), "0.0: the LDS-01's invalid return"),
    Case((_SMALL, (0.01, 0.0, 0.0), 0.5, math.nan), "NaN: an invalid return"),
    Case((_SMALL, (0.01, 0.0, 0.0), 0.0, 0.08), "0.08 m: below the 0.12 m minimum"),
]


def _changed(before: np.ndarray, after: np.ndarray) -> str:
    diff = np.asarray(after, dtype=float) - before
    lowered, raised = int(np.count_nonzero(diff < -1e-9)), int(np.count_nonzero(diff > 1e-9))
    if not (lowered or raised):
        return "no cell changed"
    words = f"{lowered} cells lowered, {raised} raised"
    if 0 < raised <= 2:
        cells = ", ".join(f"(iy={iy}, ix={ix}) to {after[iy, ix]:.3f}" for iy, ix in np.argwhere(diff > 1e-9))
        words += f": {cells}"
    return words


class _GridExercise(Exercise):
    """Exercise 7.1: a wrong map is told by what changed, and the first cell that differs."""

    def _report(self, case, expected, got=None, error=None, mistake=None):
        report = super()._report(case, expected, got, error, mistake)
        grid = case.args[0]
        got_array = None if error is not None else np.asarray(got, dtype=float) if got is not None else None
        lines = []
        for line in report.text.splitlines():
            if line.startswith("  expected:"):
                line = f"  expected: {_changed(grid.log_odds, expected)}"
            elif line.startswith("  got:") and got_array is not None:
                if got_array.shape != grid.shape:
                    line = f"  got:      an array of shape {got_array.shape}, not the grid's {grid.shape}"
                else:
                    wrong = np.argwhere(~np.isclose(got_array, expected, atol=1e-6, equal_nan=True))
                    first = f"; first wrong cell (iy={wrong[0][0]}, ix={wrong[0][1]}): {got_array[tuple(wrong[0])]:.3f} instead of {expected[tuple(wrong[0])]:.3f}" if len(wrong) else ""
                    line = f"  got:      {_changed(grid.log_odds, got_array)}{first}"
            lines.append(line)
        return type(report)(report.exercise_id, report.passed, report.done, "\n".join(lines), report.mistake)


EXERCISE_7_1 = _GridExercise(
    "7.1",
    "the log-odds update along one beam",
    reference=update_beam,
    cases=_CASES_71,
    arg_names=("grid", "pose_WR", "bearing_rad", "range_m"),
    mistakes=[
        Mistake("no-clamp", "clip every updated cell to [l_min, l_max] (grid.sensor.l_min, l_max): without it a cell seen a thousand times can never change its mind.", _mistake_71(clamp=False)),
        Mistake("hit-free", "the cell of the return is occupied: add l_occ there, not l_free (it is the last cell of the beam).", _mistake_71(hit_free=True)),
        Mistake("max-range-occupied", "a beam with nothing within range (inf, or beyond 3.5 m) hit nothing: clear the cells along 3.5 m, mark none occupied.", _mistake_71(max_range_hit=True)),
        Mistake("probabilities", "add log-odds, not probabilities: l_free = logit(p_miss) = -0.405 and l_occ = logit(p_hit) = +0.847 (grid.sensor.l_free, l_occ).", _mistake_71(probabilities=True)),
        Mistake("no-offset", "the beam starts at the LiDAR, 32 mm behind the axle (BURGER.lidar_offset_R), turned with the robot: p_W = t + R(theta) (-0.032, 0).", _mistake_71(offset=(0.0, 0.0))),
        Mistake("no-heading", "the beam's direction in the world is theta + bearing_rad, and the LiDAR offset turns with the robot too: add the pose's heading.", _mistake_71(heading=False)),
        Mistake("skips-sensor-cell", "off by one cell: the LiDAR's own cell is the first cell of the beam and is free too (traverse_cells starts there).", _mistake_71(skip_first=True)),
        Mistake("invalid-not-skipped", "skip invalid beams (NaN, 0.0, below 0.12 m): the LDS-01 reports a failed measurement as 0.0, which is no return at the sensor.", _mistake_71(invalid_hits=True)),
        Mistake("rows-columns", "the arrays are indexed [iy, ix] (row = y, row 0 at the bottom): you indexed [ix, iy].", _mistake_71(swap=True)),
    ],
    points=3,
)


# ----- 7.2 the share of the walls a map found ---------------------------------------------------
def found_share(grid, world):
    """The share of the true wall cells that have an occupied map cell within one cell (8 neighbours).

        found = |{wall cells w : some occupied cell o with |o_ix - w_ix| <= 1 and |o_iy - w_iy| <= 1}| / |{wall cells}|

    Wall cells: ``wall_cells(grid, world)``; occupied: ``grid.occupied()`` (P > 0.65).
    NaN when the grid holds no wall cell.
    """
    walls = wall_cells(grid, world)
    occupied = grid.occupied()
    n_walls = int(walls.sum())
    if n_walls == 0:
        return math.nan
    # grow the occupied cells by one cell in all 8 directions
    ny, nx = occupied.shape
    padded = np.pad(occupied, 1)
    near = np.zeros_like(occupied)
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            near |= padded[dy : dy + ny, dx : dx + nx]
    return float(np.count_nonzero(walls & near) / n_walls)


def _exact_cells(grid, world):
    walls = wall_cells(grid, world)
    return float(np.count_nonzero(walls & grid.occupied()) / walls.sum()) if walls.any() else math.nan


def _four_neighbours(grid, world):
    walls, occupied = wall_cells(grid, world), grid.occupied()
    if not walls.any():
        return math.nan
    near = occupied.copy()
    near[1:] |= occupied[:-1]
    near[:-1] |= occupied[1:]
    near[:, 1:] |= occupied[:, :-1]
    near[:, :-1] |= occupied[:, 1:]
    return float(np.count_nonzero(walls & near) / walls.sum())


def _over_occupied(grid, world):
    share = found_share(grid, world)
    n_occupied = int(grid.occupied().sum())
    return share * int(wall_cells(grid, world).sum()) / n_occupied if n_occupied else math.nan


def _half_threshold(grid, world):
    relaxed = grid.copy()
    relaxed.log_odds = np.where(grid.log_odds > 0.0, 10.0, grid.log_odds)  # every P > 0.5 counted occupied
    return found_share(relaxed, world)


def _zero_when_empty(grid, world):
    share = found_share(grid, world)
    return 0.0 if math.isnan(share) else share


def _case_grid(world, mask_of):
    """A grid over ``world`` whose occupied cells are ``mask_of(walls)``: l = 3 there, -2 elsewhere."""
    grid = OccupancyGrid.covering(world.bounds, resolution_m=0.05)
    occupied = mask_of(wall_cells(grid, world))
    grid.log_odds = np.where(occupied, 3.0, -2.0)
    grid.log_odds.setflags(write=False)
    return grid


def _cases_72():
    room = load_world("parking")
    square = load_world("square")
    third = _case_grid(room, lambda w: w & (np.arange(w.shape[1]) < w.shape[1] // 3))
    faint = _case_grid(room, lambda w: w)
    faint_l = np.where(faint.log_odds > 0, 0.4, faint.log_odds)  # P = 0.60: above one half, below 0.65
    faint_l[: faint_l.shape[0] // 2] = faint.log_odds[: faint_l.shape[0] // 2]
    faint = faint.copy()
    faint.log_odds = faint_l
    far = OccupancyGrid((20, 20), 0.05, (20.0, 20.0))
    return [
        Case((_case_grid(room, lambda w: w), room), "the map holds exactly the walls"),
        Case((_case_grid(room, lambda w: np.roll(w, 1, axis=1)), room), "every wall drawn one cell to the right"),
        Case((_case_grid(room, lambda w: np.roll(np.roll(w, 1, axis=0), 1, axis=1)), room), "every wall drawn one cell off diagonally"),
        Case((_case_grid(square, lambda w: np.roll(w, 3, axis=0) | np.eye(*w.shape, dtype=bool)), square), "walls three cells off, plus a false diagonal"),
        Case((third, room), "only the walls of the room's left third"),
        Case((faint, room), "half the walls seen faintly (P = 0.6)"),
        Case((_case_grid(room, lambda w: np.zeros_like(w)), room), "an empty map"),
        Case((far, room), "a grid far from every wall: no wall cells"),
    ]


EXERCISE_7_2 = Exercise(
    "7.2",
    "the share of the walls a map found",
    reference=found_share,
    cases=_cases_72(),
    arg_names=("grid", "world"),
    mistakes=[
        Mistake("exact-cell", "a wall drawn one cell off still counts as found: look for an occupied cell within one cell (grow the occupied mask by one cell first).", _exact_cells),
        Mistake("four-neighbours", "within one cell means the 8 neighbours, diagonals included (|d_ix| <= 1 and |d_iy| <= 1), not only the 4 beside it.", _four_neighbours),
        Mistake("over-occupied", "divide by the number of true wall cells (the share of the walls found), not by the number of occupied cells.", _over_occupied),
        Mistake("half-threshold", "a cell is occupied above P = 0.65 (grid.occupied(), map_server's threshold), not above one half.", _half_threshold),
        Mistake("zero-when-empty", "with no wall cell in the grid the share is undefined: return NaN (math.nan), not 0.", _zero_when_empty),
    ],
    points=2,
)

EXERCISES = [EXERCISE_7_1, EXERCISE_7_2]
