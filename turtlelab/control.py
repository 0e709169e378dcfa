"""The report's P-controller that drives the robot to a point (section 3.1).

The goal is taken into the robot frame,  ^R p = R_z(theta)^T (^I p - ^I Q),  then

    theta_e = atan2(y_R, x_R)            heading error to the goal
    v = K_x * max(x_R, 0)                forward speed, proportional to the error ahead
    w = K_theta * theta_e                turn rate, proportional to the heading error

and both are clamped to the limits. The report used v = K_x x_R; for a goal behind the
robot (x_R < 0) that backs away while turning and oscillates, so here the robot turns in
place until the goal is ahead of it. ``max(x_R, 0)`` is continuous, so the switch from
turning in place to driving has no jump that could chatter. Arrival: within
``tolerance_m`` (the report's 0.02 m look-ahead), where the command is zero.

Why it converges (no saturation): with d the distance and theta_e the heading error,

    d'       = -v cos(theta_e)                      = -K_x d cos^2(theta_e)
    theta_e' = -w + v sin(theta_e) / d              = -K_theta theta_e + K_x sin(theta_e) cos(theta_e)

and since |sin(t) cos(t)| <= |t|, theta_e decays to 0 whenever K_theta > K_x, and then d
decays at the rate K_x. With K_theta < K_x, theta_e settles at a non-zero angle and the
robot spirals in instead of heading straight for the goal: lab 02 shows it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from ._validate import finite_float, instance_of, nonnegative_float, point_array, pose_array, positive_float
from .errors import ConfigError
from .frames import world_to_robot
from .kinematics import unicycle_to_wheels, wheel_speeds_to_angular
from .spec import BURGER, LAB_LIMITS, Limits

__all__ = ["Gains", "MoveToCommand", "move_to", "move_to_controller", "p_law_controller"]


@dataclass(frozen=True)
class Gains:
    """P-gains of ``move_to``: k_x [1/s] on the distance ahead, k_theta [1/s] on the heading error.

    Both must be finite and >= 0 (a zero gain is allowed, so a slider can show what it does:
    with k_x = 0 the robot only turns). ``tolerance_m`` > 0 is the arrival radius [m].
    """

    k_x: float = 0.8
    k_theta: float = 2.5
    tolerance_m: float = 0.02

    def __post_init__(self):
        # stored as floats, so Gains("1", 2) fails here and not later inside move_to
        object.__setattr__(self, "k_x", nonnegative_float("k_x", self.k_x))
        object.__setattr__(self, "k_theta", nonnegative_float("k_theta", self.k_theta))
        object.__setattr__(self, "tolerance_m", positive_float("tolerance_m", self.tolerance_m))


class MoveToCommand(NamedTuple):
    """One step of ``move_to``: the clamped command and what it was computed from.

    ``command[:2]`` is ``(v_mps, w_radps)``, ready for ``robot.drive``.
    """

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

    @property
    def wheels_radps(self) -> tuple[float, float]:
        """(phi_dot_left, phi_dot_right) wheel angular speeds [rad/s] of the Burger's 33 mm wheels."""
        return wheel_speeds_to_angular(*self.wheels_mps, BURGER.wheel_radius_m)


def move_to(goal_W, pose_WR, gains: Gains = Gains(), limits: Limits = LAB_LIMITS) -> MoveToCommand:
    """The P-control command that drives the robot at ``pose_WR`` toward the point ``goal_W``.

    goal_W: (2,) goal [x, y] in the world frame [m]
    pose_WR: (3,) robot pose [x, y, theta] in the world frame [m, m, rad]
    gains, limits: the P-gains and the velocity envelope the command is clamped to

    Returns the command (v [m/s], w [rad/s]) and its pieces; at the goal (closer than
    ``gains.tolerance_m``) the command is zero and ``arrived`` is True.
    """
    goal = point_array("goal_W", goal_W)
    pose = pose_array("pose_WR", pose_WR)
    instance_of("gains", gains, Gains, "turtlelab.Gains")
    instance_of("limits", limits, Limits, "turtlelab.Limits")
    # ^R p = R_z(theta)^T (^I p - ^I Q)
    x_R, y_R = world_to_robot(goal, pose).tolist()
    distance = math.hypot(x_R, y_R)
    if distance < gains.tolerance_m:
        return MoveToCommand(0.0, 0.0, True, distance, 0.0, limits.half_track_m)
    # theta_e = atan2(y_R, x_R)
    theta_e = math.atan2(y_R, x_R)
    # v = K_x max(x_R, 0): never backs up; a goal behind is turned toward first
    v = gains.k_x * max(x_R, 0.0)
    # w = K_theta theta_e
    w = gains.k_theta * theta_e
    v, w = limits.clamp(finite_float("v", v), finite_float("w", w))
    return MoveToCommand(v, w, False, distance, theta_e, limits.half_track_m)


def move_to_controller(goal_W, gains: Gains = Gains(), limits: Limits = LAB_LIMITS):
    """A controller for ``turtlelab.run``: ``move_to`` on the odometry pose, None once arrived.

    It notes an "arrived" event with the remaining distance, so the trace says how it ended::

        trace = run(robot, move_to_controller((1.0, 0.5)))
    """
    goal = point_array("goal_W", goal_W)
    move_to(goal, (0.0, 0.0, 0.0), gains, limits)  # checks gains and limits now, not mid-run

    def control(obs):
        step = move_to(goal, obs.pose, gains, limits)
        if step.arrived:
            obs.note("arrived", goal=goal.tolist(), distance_m=step.distance_m)
            return None
        return step.v_mps, step.w_radps

    return control


def p_law_controller(p_law, goal_W, gains: Gains = Gains(), limits: Limits = LAB_LIMITS):
    """A controller for ``turtlelab.run`` from a P-law written as a plain function (lab 02's exercise).

    ``p_law(goal_W, pose_WR, k_x, k_theta, v_max_mps, w_max_radps) -> (v_mps, w_radps)`` is
    called on the odometry pose with these gains and body limits; the run ends, with an
    "arrived" event, once the goal is closer than ``gains.tolerance_m``, as with
    ``move_to_controller``. The robot's ``drive`` still keeps each wheel within its limit.
    """
    if not callable(p_law):
        raise ConfigError(f"p_law must be a function (goal_W, pose_WR, k_x, k_theta, v_max_mps, w_max_radps) -> (v, w), got {p_law!r}")
    goal = point_array("goal_W", goal_W)
    move_to(goal, (0.0, 0.0, 0.0), gains, limits)  # checks gains and limits now, not mid-run

    def control(obs):
        distance = math.hypot(*(goal - obs.pose[:2]))
        if distance < gains.tolerance_m:
            obs.note("arrived", goal=goal.tolist(), distance_m=distance)
            return None
        v, w = p_law(goal, obs.pose, gains.k_x, gains.k_theta, limits.max_linear_mps, limits.max_angular_radps)
        return finite_float("v from p_law", v), finite_float("w from p_law", w)

    return control
