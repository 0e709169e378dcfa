"""The package's figures, in one place (matplotlib).

Each ``plot_*`` function draws on the axes ``ax`` it is given (or on a new figure's) and
returns the axes; each ``draw_*`` function fills a whole figure it is given.

- ``world``: the room, the robot, a scan.
- ``runs``: the path of a run; lab 02's move_to run and lab 03's square.
- ``parking``: lab 05's search box and offset on a scan; lab 06's parking runs and sweep.
- ``ekf``: lab 04's localisation run: covariance ellipses, errors, NEES (loaded on first
  use: it imports the EKF, and with it filterpy and scipy).
"""

from __future__ import annotations

import importlib

from .parking import plot_offset, plot_offsets_over_time, plot_parking_run, plot_sweep
from .runs import draw_move_to, draw_square, plot_trace
from .world import new_axes, plot_robot, plot_scan, plot_world

__all__ = [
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
    "plot_parking_run",
    "plot_offsets_over_time",
    "plot_sweep",
    # localisation (lazy)
    "covariance_ellipse",
    "plot_localisation",
    "plot_errors",
    "plot_nees",
]

_LAZY = {name: "ekf" for name in ("covariance_ellipse", "plot_localisation", "plot_errors", "plot_nees")}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'turtlelab.plotting' has no attribute {name!r}")
