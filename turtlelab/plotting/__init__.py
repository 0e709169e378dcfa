"""The package's figures, in one place (matplotlib).

Every figure is made by :func:`new_figure`, a :class:`LabFigure` that Jupyter shows as an
image whatever the kernel's matplotlib backend: leave it (or ``ax.figure``) as a cell's value.
Each ``plot_*`` function draws on the axes ``ax`` it is given (or on a new figure's) and
returns the axes; each ``draw_*`` function fills a whole figure it is given.

- ``figure``: the figure that shows itself.
- ``world``: the room, the robot, a scan.
- ``runs``: the path of a run; lab 02's move_to run and lab 03's square.
- ``parking``: lab 05's search box and offset on a scan; lab 06's parking runs and sweep.
- ``maps``: lab 07's occupancy grids with a key for their grey levels.
- ``ekf``: lab 04's localisation run: covariance ellipses, errors, NEES (loaded on first
  use: it imports the EKF, and with it filterpy and scipy).
"""

from __future__ import annotations

import importlib

from .figure import LabFigure, new_figure
from .maps import plot_map, plot_maps
from .parking import draw_offset, plot_offset, plot_offset_cases, plot_offsets_over_time, plot_parking_run, plot_sweep
from .runs import draw_move_to, draw_square, plot_trace
from .world import new_axes, plot_robot, plot_scan, plot_world

__all__ = [
    # the figure
    "new_figure",
    "LabFigure",
    # the room, the robot, a scan
    "new_axes",
    "plot_world",
    "plot_robot",
    "plot_scan",
    # runs
    "plot_trace",
    "draw_move_to",
    "draw_square",
    # obstacle offsets and parking
    "plot_offset",
    "draw_offset",
    "plot_offset_cases",
    "plot_parking_run",
    "plot_offsets_over_time",
    "plot_sweep",
    # occupancy grids
    "plot_map",
    "plot_maps",
    # localisation (lazy)
    "covariance_ellipse",
    "plot_localisation",
    "plot_errors",
    "plot_nees",
    "draw_ekf_tuning",
]

_LAZY = {name: "ekf" for name in ("covariance_ellipse", "plot_localisation", "plot_errors", "plot_nees", "draw_ekf_tuning")}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'turtlelab.plotting' has no attribute {name!r}")
