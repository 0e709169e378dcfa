"""The package's figures, in one place (matplotlib).

Each ``plot_*`` function draws on the axes ``ax`` it is given (or on a new figure's) and
returns the axes; each ``draw_*`` function fills a whole figure it is given.

- ``world``: the room, the robot, a scan.
"""

from __future__ import annotations

from .world import new_axes, plot_robot, plot_scan, plot_trace, plot_world

__all__ = [
    # the room, the robot, a scan
    "new_axes",
    "plot_world",
    "plot_robot",
    "plot_scan",
    # a run
    "plot_trace",
]
