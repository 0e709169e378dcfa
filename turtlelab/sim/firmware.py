"""The TurtleBot3's motor firmware as the virtual robot models it: what a /cmd_vel becomes.

Per profile (:mod:`turtlelab.ros.profiles`), in the order the real robot applies them:

1. the ROS 2 node truncates each command toward zero to its resolution (0.01 m/s, 0.01 rad/s);
2. the firmware clamps the body velocities, |v| <= max_linear_mps and |w| <= max_angular_radps;
3. the ROS 2 motor driver clamps each wheel on its own, r phi_l = v - L w, r phi_r = v + L w,
   so a large v + w loses its curvature;
4. the ROS 1 firmware stops the robot ``cmd_timeout_s`` after the last command; ROS 2 never does.

A command that is not finite (NaN or inf: JSON has neither, but Python's parser accepts the
tokens) is refused and the robot stops, as a safe firmware would.
"""

from __future__ import annotations

import math

from ..errors import MessageError
from ..kinematics import unicycle_to_wheels, wheels_to_unicycle
from ..ros.profiles import Profile
from ..spec import BURGER, Limits, RobotSpec

__all__ = ["Firmware", "truncate_toward_zero"]


def truncate_toward_zero(value: float, step: float) -> float:
    """``value`` truncated toward zero to a multiple of ``step`` (the 1e-9 absorbs float noise: 0.29 stays 0.29)."""
    return math.copysign(math.floor(abs(value) / step + 1e-9) * step, value)


class Firmware:
    """The command path of one profile's TurtleBot3, for a robot of geometry ``spec``."""

    def __init__(self, profile: Profile, spec: RobotSpec = BURGER):
        self.profile = profile
        self.spec = spec

    @property
    def limits(self) -> Limits:
        """The envelope for the simulated robot: the firmware's own, so it never clamps further than :meth:`execute`."""
        p, half_track_m = self.profile, self.spec.half_track_m
        body_wheel_max_mps = p.max_wheel_mps or (p.max_linear_mps + half_track_m * p.max_angular_radps)
        return Limits(p.max_linear_mps, p.max_angular_radps, half_track_m, body_wheel_max_mps)

    def execute(self, v_mps: float, w_radps: float) -> tuple[float, float]:
        """The (v [m/s], w [rad/s]) the wheels carry out for a command; MessageError (robot to stop) if it is not finite."""
        if not (math.isfinite(v_mps) and math.isfinite(w_radps)):
            raise MessageError(f"a velocity command must be finite, got linear.x {v_mps}, angular.z {w_radps}")
        p = self.profile
        v, w = v_mps, w_radps
        if p.command_step:
            v, w = truncate_toward_zero(v, p.command_step), truncate_toward_zero(w, p.command_step)
        v = min(max(v, -p.max_linear_mps), p.max_linear_mps)
        w = min(max(w, -p.max_angular_radps), p.max_angular_radps)
        if p.max_wheel_mps:
            # r phi_l = v - L w,  r phi_r = v + L w, each limited alone
            wheels_mps = unicycle_to_wheels(v, w, self.spec.half_track_m)
            if max(abs(wheels_mps[0]), abs(wheels_mps[1])) > p.max_wheel_mps:
                v_left, v_right = (min(max(x, -p.max_wheel_mps), p.max_wheel_mps) for x in wheels_mps)
                v, w = wheels_to_unicycle(v_left, v_right, self.spec.half_track_m)
        return float(v), float(w)

    def moving_s(self, dt_s: float, now_s: float, last_command_s: float) -> float:
        """How much of the next ``dt_s`` the robot still drives its command: all of it, unless the ROS 1 timeout falls inside."""
        timeout_s = self.profile.cmd_timeout_s
        if timeout_s is None:
            return dt_s
        return min(dt_s, max(0.0, last_command_s + timeout_s - now_s))
