"""The report's P-controller that drives the robot to a point (section 3.1).

The goal is taken into the robot frame,  ^R p = R_z(theta)^T (^I p - ^I Q),  then

    theta_e = atan2(y_R, x_R)            heading error to the goal
    v = K_x * max(x_R, 0)                forward speed, proportional to the error ahead
    w = K_theta * theta_e                turn rate, proportional to the heading error

and both are clamped to the limits. The report used v = K_x x_R; for a goal behind the
robot (x_R < 0) that backs away while turning and oscillates, so here the robot turns in
place until the goal is ahead of it. Arrival: within ``tolerance_m`` (the report's 0.02 m
look-ahead), where the command is zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from ._validate import finite_float, nonnegative_float, point_array, pose_array, positive_float
from .frames import world_to_robot
from .kinematics import unicycle_to_wheels
from .spec import LAB_LIMITS, Limits

__all__ = ["Gains", "MoveToCommand", "move_to"]


@dataclass(frozen=True)
class Gains:
    """P-gains of ``move_to``: k_x [1/s] on the distance ahead, k_theta [1/s] on the heading error."""

    k_x: float = 0.8
    k_theta: float = 2.5
    tolerance_m: float = 0.02

    def __post_init__(self):
        nonnegative_float("k_x", self.k_x)
        nonnegative_float("k_theta", self.k_theta)
        positive_float("tolerance_m", self.tolerance_m)


class MoveToCommand(NamedTuple):
    """One step of ``move_to``: the clamped command and what it was computed from."""

    v_mps: float
    w_radps: float
    arrived: bool
    distance_m: float  # to the goal
    heading_error_rad: float  # theta_e = atan2(y_R, x_R)
    half_track_m: float

    @property
    def wheels_mps(self) -> tuple[float, float]:
        """(v_left, v_right) wheel surface speeds [m/s]:  r phi_l = v - L w,  r phi_r = v + L w."""
        return unicycle_to_wheels(self.v_mps, self.w_radps, self.half_track_m)


def move_to(goal_W, pose_WR, gains: Gains = Gains(), limits: Limits = LAB_LIMITS) -> MoveToCommand:
    """The P-control command that drives the robot at ``pose_WR`` toward the point ``goal_W``."""
    goal = point_array("goal_W", goal_W)
    pose = pose_array("pose_WR", pose_WR)
    if not isinstance(gains, Gains):
        raise TypeError(f"gains must be a turtlelab.Gains, got {gains!r}")
    x_R, y_R = world_to_robot(goal, pose)
    distance = math.hypot(x_R, y_R)
    if distance < gains.tolerance_m:
        return MoveToCommand(0.0, 0.0, True, distance, 0.0, limits.half_track_m)
    theta_e = math.atan2(y_R, x_R)
    v = gains.k_x * max(x_R, 0.0)
    w = gains.k_theta * theta_e
    v, w = limits.clamp(finite_float("v", v), finite_float("w", w))
    return MoveToCommand(v, w, False, distance, theta_e, limits.half_track_m)
