"""Docking: the last stretch of a park, driven on the bay as the scan sees it.

The robot stands in front of a three-sided bay, roughly facing it. A docking step is a
small control law of the robot's pose in the bay frame B (origin at the parked pose, x
into the bay, y to the bay's left):

    pose_BR = (x_B, y_B, theta_B)     x_B < 0 before the parked pose, y_B off the centre line

returning (v, w), or None once parked. :class:`Docker` makes a controller for
``turtlelab.run`` out of such a step: it fits the bay in each new scan
(``turtlelab.bay.locate_bay``, starting from where the map says the bay is), so the
step steers on the bay itself and odometry drift does not reach the parked pose. It is
backend-neutral: the same controller docks the simulated robot and the real one.

``dock_step`` is the package's law: steer to the centre line, slow down on the way in,
stop at the parked pose.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ._validate import pose_array, positive_float
from .bay import check_size, locate_bay
from .frames import relative_pose, wrap_angle
from .spec import LidarSpec, given_lidar, modelled_lidar

__all__ = ["dock_step", "Docker", "DockStep"]

DockStep = Callable[[np.ndarray], "tuple[float, float] | None"]


def dock_step(pose_BR) -> tuple[float, float] | None:
    """The package's docking law: (v [m/s], w [rad/s]) from the robot's pose in the bay frame, None when parked.

        remaining = -x_B                                   distance still to drive [m]
        theta_ref = clip(-atan(k_y y_B), -0.3, 0.3)        head back to the centre line
        v = clip(k_v remaining, 0.04, 0.15)                slow in, never creep below 4 cm/s
        w = k_theta wrap(theta_ref - theta_B)

    with k_y = 8 /m, k_v = 1.5 /s, k_theta = 3 /s; parked once remaining < 5 mm.
    """
    x_B, y_B, theta_B = (float(v) for v in pose_BR)
    remaining = -x_B
    if remaining < 0.005:
        return None
    theta_ref = float(np.clip(-math.atan(8.0 * y_B), -0.3, 0.3))
    v = float(np.clip(1.5 * remaining, 0.04, 0.15))
    return v, 3.0 * wrap_angle(theta_ref - theta_B)


class Docker:
    """A controller for ``turtlelab.run`` that docks with ``step(pose_BR)``.

    bay_guess_W: (3,) the bay's parked pose as the map gives it, in the odometry frame
    bay_size_m: (depth, width) of the bay's clear area [m]
    lidar: the LiDAR whose noise model gates the bay fits; None (the default): the robot's
        (``obs.lidar`` at the first step), the LDS-01 if the robot does not say which it carries
    still_s: a step that commands (0, 0) for this long without returning None ends the run
        (``stalled`` is then True): a docking step must say when it is done

    The bay is fitted in the first scan within +-10 cm and +-0.15 rad of the guess, then
    refined on every other new scan. ``bay_W`` is the current estimate, ``poses_BR`` the
    inputs the step was given.
    """

    def __init__(self, step: DockStep, bay_guess_W, bay_size_m, *, lidar: LidarSpec | None = None, still_s: float = 2.0):
        if not callable(step):
            raise TypeError(f"step must be a function pose_BR -> (v, w) or None, got {step!r}")
        self.step = step
        self.bay_W = pose_array("bay_guess_W", bay_guess_W)
        self.bay_size_m = check_size(bay_size_m)
        self._lidar_given = given_lidar(lidar)
        self.lidar = modelled_lidar(self._lidar_given)
        self.still_s = positive_float("still_s", still_s)
        self.fixes = 0
        self.stalled = False
        self.poses_BR: list[np.ndarray] = []
        self._scans = 0
        self._last_stamp = -math.inf
        self._still_since: float | None = None

    def _perceive(self, obs) -> None:
        scan = obs.scan
        if scan.stamp_s <= self._last_stamp:
            return
        self._last_stamp = scan.stamp_s
        self._scans += 1
        if self.fixes and self._scans % 2:
            return  # refine on every other scan: the bay barely moves between two
        gate = max(0.02, 3.0 * float(self.lidar.range_sigma_m(0.5)))
        first = self.fixes == 0
        fix = locate_bay(
            scan.points_world(obs.pose),
            self.bay_W,
            self.bay_size_m,
            window_m=0.10 if first else 0.05,
            window_rad=0.15 if first else 0.05,
            gate_m=gate,
            coarse=first,
        )
        if fix is not None:
            self.bay_W = fix.pose
            self.fixes += 1

    def __call__(self, obs):
        self.lidar = modelled_lidar(self._lidar_given, obs)  # the robot says which LiDAR it carries
        self._perceive(obs)
        pose_BR = relative_pose(self.bay_W, obs.pose)
        self.poses_BR.append(pose_BR)
        command = self.step(pose_BR.copy())
        if command is None:
            return None
        v, w = (float(c) for c in command)
        if abs(v) < 1e-3 and abs(w) < 1e-3:
            self._still_since = obs.t_s if self._still_since is None else self._still_since
            if obs.t_s - self._still_since >= self.still_s - 1e-9:
                self.stalled = True
                obs.note("stalled", still_s=self.still_s)
                return None
        else:
            self._still_since = None
        return v, w
