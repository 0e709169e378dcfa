"""Exact grid traversal of many beams at once (Amanatides & Woo, 1987), vectorised in numpy.

A beam runs from s to e, both in continuous cell units u = (p - origin) / resolution, so the
cell holding u is floor(u). Along the beam  u(t) = s + t (e - s),  0 <= t <= 1,  it enters a
new cell each time it crosses a vertical grid line x = k or a horizontal one y = k:

    t_x,k = (k - s_x) / (e_x - s_x),        t_y,k = (k - s_y) / (e_y - s_y)

A beam crosses |floor(e_x) - floor(s_x)| vertical and |floor(e_y) - floor(s_y)| horizontal
lines, so it visits exactly that many cells plus one: every cell the segment passes
through, 4-connected, none skipped (unlike Bresenham's 8-connected line, which cuts
corners). All crossings of all beams are put in one array, sorted by (beam, t), and a
cumulative sum of the unit steps gives each visited cell. No Python loop over beams.

Where a beam passes exactly through a grid corner (t_x = t_y) it steps x first, visiting
one of the two cells that touch the beam only at that corner.
"""

from __future__ import annotations

import numpy as np

__all__ = ["traverse_cells"]


def _crossings(start: np.ndarray, end: np.ndarray):
    """Crossings of grid lines along one axis: (beam index, t, step of +-1) for each."""
    cell_start = np.floor(start).astype(np.int64)
    cell_end = np.floor(end).astype(np.int64)
    count = np.abs(cell_end - cell_start)
    step = np.sign(cell_end - cell_start)
    beam = np.repeat(np.arange(start.size), count)
    # k-th crossing (k = 1..count) of each beam: the line at cell_start + k (stepping up)
    # or cell_start - k + 1 (stepping down)
    first = np.cumsum(count) - count
    k = np.arange(beam.size) - np.repeat(first, count) + 1
    line = cell_start[beam] + np.where(step[beam] > 0, k, 1 - k)
    t = (line - start[beam]) / (end[beam] - start[beam])
    return beam, t, step[beam], cell_start


def traverse_cells(start_u: np.ndarray, end_u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every cell each beam passes through, in order from its start cell to its end cell.

    start_u, end_u: (n, 2) beam ends in continuous cell units (x, y).
    Returns ``(beam, ix, iy)``: flat (m,) arrays, one row per visited cell, grouped by beam
    and ordered along it; the first row of a beam is the cell of its start, the last the
    cell of its end. Cells may lie outside any particular grid; the caller clips.
    """
    start_u = np.asarray(start_u, dtype=float).reshape(-1, 2)
    end_u = np.asarray(end_u, dtype=float).reshape(-1, 2)
    n = start_u.shape[0]
    beam_x, t_x, step_x, ix0 = _crossings(start_u[:, 0], end_u[:, 0])
    beam_y, t_y, step_y, iy0 = _crossings(start_u[:, 1], end_u[:, 1])

    # one event per crossing, plus one "start" event per beam at t = -1 (no step)
    beam = np.concatenate([np.arange(n), beam_x, beam_y])
    t = np.concatenate([np.full(n, -1.0), t_x, t_y])
    axis = np.concatenate([np.zeros(n, np.int8), np.ones(beam_x.size, np.int8), np.full(beam_y.size, 2, np.int8)])
    dx = np.concatenate([np.zeros(n, np.int64), step_x, np.zeros(beam_y.size, np.int64)])
    dy = np.concatenate([np.zeros(n, np.int64), np.zeros(beam_x.size, np.int64), step_y])
    order = np.lexsort((axis, t, beam))  # by beam, then t, then x before y at a corner
    beam, dx, dy = beam[order], dx[order], dy[order]

    # cell after each event = start cell + the steps taken so far within the beam
    cum_x, cum_y = np.cumsum(dx), np.cumsum(dy)
    is_first = np.r_[True, beam[1:] != beam[:-1]]
    base = np.flatnonzero(is_first)
    group = np.cumsum(is_first) - 1
    # subtract the running total reached before each beam's first event
    offset_x = (cum_x - dx)[base][group]
    offset_y = (cum_y - dy)[base][group]
    ix = ix0[beam] + cum_x - offset_x
    iy = iy0[beam] + cum_y - offset_y
    return beam, ix, iy
