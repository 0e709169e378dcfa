"""Exact grid traversal of many beams at once (Amanatides & Woo, 1987), vectorised in numpy.

A beam runs from s to e, both in continuous cell units u = (p - origin) / resolution, so the
cell holding u is floor(u). Along the beam  u(t) = s + t (e - s),  0 <= t <= 1,  it enters a
new cell each time it crosses a vertical grid line x = k or a horizontal one y = k:

    t_x,k = (k - s_x) / (e_x - s_x),        t_y,k = (k - s_y) / (e_y - s_y)

A beam crosses |floor(e_x) - floor(s_x)| vertical and |floor(e_y) - floor(s_y)| horizontal
lines, so it visits exactly that many cells plus one: every cell the segment passes
through, 4-connected, none skipped (unlike Bresenham's 8-connected line, which cuts
corners). The two kinds of crossings of a beam are each in order of t already; merging
them gives the beam's cells: after its k-th x crossing and the j-th y crossing before it, a
beam is in the cell (floor(s_x) + k step_x, floor(s_y) + j step_y). The merge counts, for
each crossing, those of the other kind before it (a binary search over all beams at once,
keys compared as (beam, t)), so no Python loop over beams and no sort.

Where a beam passes exactly through a grid corner (t_x = t_y) it steps x first, visiting
one of the two cells that touch the beam only at that corner.
"""

from __future__ import annotations

import numpy as np

__all__ = ["traverse_cells"]


def _crossings(start: np.ndarray, end: np.ndarray):
    """Crossings of grid lines along one axis: (beam index, t, k = 1..count) of each, and per beam its start cell, step and count."""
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
    return beam, t, k, cell_start, step, count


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
    beam_x, t_x, k_x, ix0, step_x, count_x = _crossings(start_u[:, 0], end_u[:, 0])
    beam_y, t_y, k_y, iy0, step_y, count_y = _crossings(start_u[:, 1], end_u[:, 1])

    # crossings of beams before b: x_before_beam[b], y_before_beam[b]
    x_before_beam = np.cumsum(count_x) - count_x
    y_before_beam = np.cumsum(count_y) - count_y
    # complex numbers compare as (real, imaginary): here (beam, t), both kinds already in that order
    key_x = beam_x + 1j * t_x
    key_y = beam_y + 1j * t_y
    # y crossings of the same beam before each x crossing (at a corner, t_x = t_y, x goes first) ...
    y_done = np.searchsorted(key_y, key_x, side="left") - y_before_beam[beam_x]
    # ... and x crossings of the same beam up to each y crossing
    x_done = np.searchsorted(key_x, key_y, side="right") - x_before_beam[beam_y]

    # beam b's rows start at row_0[b]: its start cell, then its crossings in the merged order
    n_cells = 1 + count_x + count_y
    row_0 = np.cumsum(n_cells) - n_cells
    ix = np.empty(int(n_cells.sum()), np.int64)
    iy = np.empty_like(ix)
    ix[row_0], iy[row_0] = ix0, iy0
    row_x = row_0[beam_x] + k_x + y_done  # after k x crossings and y_done y crossings
    ix[row_x] = ix0[beam_x] + step_x[beam_x] * k_x
    iy[row_x] = iy0[beam_x] + step_y[beam_x] * y_done
    row_y = row_0[beam_y] + k_y + x_done
    ix[row_y] = ix0[beam_y] + step_x[beam_y] * x_done
    iy[row_y] = iy0[beam_y] + step_y[beam_y] * k_y
    return np.repeat(np.arange(n), n_cells), ix, iy
