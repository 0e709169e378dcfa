"""Drive through a list of goals with ``move_to``: the course the localisation lab runs.

A small stand-in for the trajectory follower of lab 03: it steers by a pose the caller
chooses (the odometry by default, as the report did, or a filter's estimate), notes an
"arrived" event at each goal and ends after the last one.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .._validate import point_array
from ..control import Gains, move_to
from ..errors import ConfigError

__all__ = ["drive_through"]


def drive_through(goals_W: Sequence, gains: Gains = Gains(), *, steer_by: Callable | None = None):
    """A ``run`` controller that visits ``goals_W`` (points [x, y] or (name, point) pairs) in order.

    ``steer_by(obs)`` gives the pose to steer by; default: the odometry pose.
    """
    named = []
    for i, goal in enumerate(goals_W):
        if isinstance(goal, tuple) and len(goal) == 2 and isinstance(goal[0], str):
            named.append((goal[0], point_array(f"goals_W[{i}]", goal[1])))
        else:
            named.append((str(i), point_array(f"goals_W[{i}]", goal)))
    if not named:
        raise ConfigError("goals_W must hold at least one goal, got none")
    pose_of = steer_by if steer_by is not None else (lambda obs: obs.odometry.pose)
    remaining = list(named)

    def controller(obs):
        while remaining:
            name, goal = remaining[0]
            step = move_to(goal, np.asarray(pose_of(obs), dtype=float), gains)
            if not step.arrived:
                return step.v_mps, step.w_radps
            obs.note("arrived", goal=name)
            remaining.pop(0)
        return None

    return controller
