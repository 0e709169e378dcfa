"""Lab 02's exercises: the report's P-law with its limits, the wheel speeds, the wheel limit.

References: ``turtlelab.control.move_to`` (the P-law), ``turtlelab.kinematics`` (the
wheels) and ``turtlelab.Limits.clamp`` (the wheel limit).
"""

from __future__ import annotations

import math

from ..control import Gains, move_to
from ..frames import world_to_robot
from ..kinematics import unicycle_to_wheels, wheel_speeds_to_angular
from ..spec import BURGER, Limits
from ._core import Case, Exercise, Mistake

__all__ = ["EXERCISES", "p_control_reference", "wheel_speeds_reference", "limit_wheels_reference"]

PI = math.pi
L_M = BURGER.half_track_m  # 0.080 m, half the wheel separation
R_M = BURGER.wheel_radius_m  # 0.033 m
TOLERANCE_M = Gains().tolerance_m  # 0.02 m, the report's look-ahead


# ----- 2.1 the P-law ------------------------------------------------------------------------------
def p_control_reference(goal_W, pose_WR, k_x, k_theta, v_max_mps, w_max_radps):
    """(v, w) of ``move_to`` with body limits only (v and w clamped each; the wheel limit is exercise 2.3)."""
    body_only = Limits(v_max_mps, w_max_radps, L_M, max_wheel_mps=v_max_mps + L_M * w_max_radps, beyond_spec=True)  # arithmetic, not a robot
    step = move_to(goal_W, pose_WR, Gains(k_x, k_theta, TOLERANCE_M), body_only)
    return step.v_mps, step.w_radps


def _clip(value, limit):
    return min(max(value, -limit), limit)


def _p_law(goal_W, pose_WR, k_x, k_theta, v_max, w_max, *, v_rule="ahead", clamp_v=True, clamp_w="both", unwrapped=False, stop=True, swap_gains=False):
    """The P-law with switches that make the listed mistakes."""
    x_R, y_R = world_to_robot(goal_W, pose_WR)
    distance = math.hypot(x_R, y_R)
    if stop and distance < TOLERANCE_M:
        return 0.0, 0.0
    if unwrapped:  # bearing in the world minus heading, never wrapped
        theta_e = math.atan2(goal_W[1] - pose_WR[1], goal_W[0] - pose_WR[0]) - pose_WR[2]
    else:
        theta_e = math.atan2(y_R, x_R)
    if swap_gains:
        k_x, k_theta = k_theta, k_x
    v = {"ahead": k_x * max(x_R, 0.0), "signed": k_x * x_R, "distance": k_x * distance}[v_rule]
    w = k_theta * theta_e
    if clamp_v:
        v = _clip(v, v_max)
    if clamp_w == "both":
        w = _clip(w, w_max)
    elif clamp_w == "upper":
        w = min(w, w_max)
    return float(v), float(w)


_ORIGIN = (0.0, 0.0, 0.0)
_DEFAULT = (0.8, 2.5, 0.16, 2.5)  # k_x, k_theta, v_max, w_max


def _seam_goal(pose, bearing_rad, distance_m):
    return (pose[0] + distance_m * math.cos(bearing_rad), pose[1] + distance_m * math.sin(bearing_rad))


_POSE_SEAM_L = (1.0, 1.0, 3.0)
_POSE_SEAM_R = (0.0, 0.0, -3.0)
P_CONTROL = Exercise(
    "2.1",
    "the P-law with its limits",
    reference=p_control_reference,
    cases=[
        Case(((0.1, 0.05), _ORIGIN, *_DEFAULT), "close, ahead-left: nothing saturates"),
        Case(((0.15, -0.02), _ORIGIN, *_DEFAULT), "close, ahead-right: nothing saturates"),
        Case(((2.0, 0.0), _ORIGIN, *_DEFAULT), "2 m straight ahead: v saturates, w is zero"),
        Case(((0.05, 0.2), _ORIGIN, *_DEFAULT), "close, far to the left: w saturates, v does not"),
        Case(((0.5, 1.0), _ORIGIN, *_DEFAULT), "ahead-left, 1.1 m: v and w both saturate"),
        Case(((0.4, -1.5), (0.2, 0.3, 0.1), *_DEFAULT), "far to the right: v and w both saturate, w negative"),
        Case(((-1.0, 0.1), _ORIGIN, *_DEFAULT), "behind, a little left: turn in place to the left"),
        Case(((-1.0, -0.3), _ORIGIN, *_DEFAULT), "behind and to the right: turn in place to the right"),
        Case(((-0.05, 0.3), _ORIGIN, *_DEFAULT), "just behind the axle, to the left"),
        Case(((1.4, 2.6), (2.6, 1.2, 0.0), *_DEFAULT), "lab 02's start and goal"),
        Case((_seam_goal(_POSE_SEAM_L, -3.0, 0.1), _POSE_SEAM_L, *_DEFAULT), "heading 3.0 rad, goal at bearing -3.0 rad: 0.28 rad to the left, across ±π"),
        Case((_seam_goal(_POSE_SEAM_R, 3.0, 0.1), _POSE_SEAM_R, *_DEFAULT), "heading -3.0 rad, goal at bearing 3.0 rad: 0.28 rad to the right, across ±π"),
        Case(((0.3, 0.6), (0.5, -0.5, PI / 2), *_DEFAULT), "facing +y, goal ahead and a little left"),
        Case(((0.01, 0.0), _ORIGIN, *_DEFAULT), "1 cm ahead: arrived, so stand still"),
        Case(((0.005, 0.012), _ORIGIN, *_DEFAULT), "1.3 cm ahead-left: arrived"),
        Case(((0.0, 0.0), _ORIGIN, *_DEFAULT), "the goal is where the robot stands"),
        Case(((0.6, 0.4), _ORIGIN, 0.0, 2.5, 0.16, 2.5), "k_x = 0: only turns"),
        Case(((0.3, 0.3), _ORIGIN, 3.0, 0.3, 0.16, 2.5), "k_x = 3, k_theta = 0.3"),
        Case(((1.0, 0.8), _ORIGIN, 0.8, 2.5, 0.08, 1.0), "other limits: 0.08 m/s, 1 rad/s"),
        Case(((-0.5, -0.5), (0.1, 0.1, 0.5), 0.8, 2.5, 0.08, 1.0), "other limits, goal behind-right"),
    ],
    arg_names=("goal_W", "pose_WR", "k_x", "k_theta", "v_max_mps", "w_max_radps"),
    mistakes=[
        Mistake(
            "v-not-clamped",
            "clamp v too: v = K_x max(x_R, 0) asks for far more than v_max_mps when the goal is far, so limit it to [-v_max_mps, v_max_mps].",
            lambda *a: _p_law(*a, clamp_v=False),
        ),
        Mistake(
            "w-not-clamped",
            "clamp ω too, not only v: K_θ θ_e reaches 2.5 π rad/s for a goal behind; limit it to [-w_max_radps, w_max_radps].",
            lambda *a: _p_law(*a, clamp_w="none"),
        ),
        Mistake(
            "nothing-clamped",
            "the command must respect the limits: clamp v to ±v_max_mps and ω to ±w_max_radps (e.g. min(max(w, -w_max), w_max)).",
            lambda *a: _p_law(*a, clamp_v=False, clamp_w="none"),
        ),
        Mistake(
            "w-clamped-above-only",
            "ω can be negative (a turn to the right): clamp it on both sides, min(max(w, -w_max_radps), w_max_radps).",
            lambda *a: _p_law(*a, clamp_w="upper"),
        ),
        Mistake(
            "backs-up",
            "for a goal behind (x_R < 0) the robot must not back away: use v = K_x max(x_R, 0), so it turns in place first.",
            lambda *a: _p_law(*a, v_rule="signed"),
        ),
        Mistake(
            "v-from-distance",
            "v is proportional to x_R, how far the goal lies AHEAD, not to the distance: a goal to the side or behind gives no forward speed.",
            lambda *a: _p_law(*a, v_rule="distance"),
        ),
        Mistake(
            "heading-error-unwrapped",
            "the heading error must lie in (-π, π]: compute it in the robot frame, θ_e = atan2(y_R, x_R), or wrap the difference of angles.",
            lambda *a: _p_law(*a, unwrapped=True),
        ),
        Mistake(
            "no-arrival",
            "closer than 0.02 m the robot has arrived: return (0.0, 0.0) there.",
            lambda *a: _p_law(*a, stop=False),
        ),
        Mistake(
            "gains-swapped",
            "K_x multiplies x_R (the forward speed) and K_θ multiplies θ_e (the turn rate), not the other way round.",
            lambda *a: _p_law(*a, swap_gains=True),
        ),
    ],
    points=3,
)


# ----- 2.2 the wheel speeds -----------------------------------------------------------------------
def wheel_speeds_reference(v_mps, w_radps):
    """(phi_dot_left, phi_dot_right) [rad/s] of the Burger's wheels for body velocities (v, w)."""
    return wheel_speeds_to_angular(*unicycle_to_wheels(v_mps, w_radps, L_M), R_M)


def _wheels(v, w, *, half_track=L_M, sign=1.0, radius="divide"):
    left, right = v - sign * half_track * w, v + sign * half_track * w
    if radius == "divide":
        return left / R_M, right / R_M
    if radius == "multiply":
        return left * R_M, right * R_M
    return left, right


WHEEL_SPEEDS = Exercise(
    "2.2",
    "wheel speeds from v and ω",
    reference=wheel_speeds_reference,
    cases=[
        Case((0.1, 0.0), "straight ahead: both wheels alike"),
        Case((0.0, 1.0), "turning in place to the left"),
        Case((0.0, -2.5), "turning in place to the right, at the limit"),
        Case((0.16, 1.2), "an arc to the left"),
        Case((0.1, -1.0), "an arc to the right"),
        Case((-0.1, 0.5), "backing up while turning left"),
        Case((0.0, 0.0), "standing still"),
        Case((0.22, -2.84), "the spec sheet's limits"),
    ],
    arg_names=("v_mps", "w_radps"),
    mistakes=[
        Mistake(
            "left-right-swapped",
            "turning left (ω > 0) the RIGHT wheel runs faster: r φ̇_r = v + L ω and r φ̇_l = v - L ω; return (left, right).",
            lambda v, w: _wheels(v, w, sign=-1.0),
        ),
        Mistake(
            "full-track",
            "L is HALF the wheel separation: 0.080 m, not the 0.160 m between the wheels.",
            lambda v, w: _wheels(v, w, half_track=2 * L_M),
        ),
        Mistake(
            "surface-speeds",
            "v ± L ω is the wheel's surface speed in m/s; divide by the wheel radius r = 0.033 m to get φ̇ in rad/s.",
            lambda v, w: _wheels(v, w, radius="none"),
        ),
        Mistake(
            "times-radius",
            "r φ̇ = v ± L ω, so φ̇ = (v ± L ω) / r: divide by r = 0.033 m, do not multiply.",
            lambda v, w: _wheels(v, w, radius="multiply"),
        ),
    ],
    points=1,
)


# ----- 2.3 the wheel limit ------------------------------------------------------------------------
def limit_wheels_reference(v_mps, w_radps, max_wheel_mps):
    """(v, w) scaled down together until neither wheel is faster than ``max_wheel_mps`` (``Limits.clamp``)."""
    # body limits that never bind, so only the wheel limit acts
    wheel_only = Limits(abs(v_mps) + 1.0, abs(w_radps) + 1.0, L_M, max_wheel_mps=max_wheel_mps, beyond_spec=True)
    return wheel_only.clamp(v_mps, w_radps)


def _clip_each_wheel(v, w, max_wheel):
    left, right = _clip(v - L_M * w, max_wheel), _clip(v + L_M * w, max_wheel)
    return 0.5 * (left + right), (right - left) / (2 * L_M)


def _scale_v_only(v, w, max_wheel):
    fastest = abs(v) + L_M * abs(w)
    if fastest <= max_wheel:
        return v, w
    return math.copysign(max(max_wheel - L_M * abs(w), 0.0), v), w


def _scaled(v, w, max_wheel, *, use_abs=True, always=False):
    fastest = abs(v) + L_M * abs(w) if use_abs else v + L_M * w
    if fastest == 0.0 or (fastest <= max_wheel and not always):
        return v, w
    scale = max_wheel / fastest
    return v * scale, w * scale


LIMIT_WHEELS = Exercise(
    "2.3",
    "the wheel limit",
    reference=limit_wheels_reference,
    cases=[
        Case((0.1, 0.5, 0.2), "well inside the limit: unchanged"),
        Case((0.1, 1.25, 0.2), "the outer wheel exactly at its limit: unchanged"),
        Case((0.25, 0.0, 0.2), "straight ahead, too fast"),
        Case((0.0, 3.0, 0.2), "turning in place, too fast"),
        Case((0.16, 2.5, 0.2), "the lab limits together: the outer wheel would need 0.36 m/s"),
        Case((0.16, -2.5, 0.2), "the same to the right"),
        Case((-0.16, 1.0, 0.2), "backing up while turning, too fast"),
        Case((0.22, -1.5, 0.22), "the spec sheet's wheel limit"),
        Case((0.0, 0.0, 0.2), "standing still"),
    ],
    arg_names=("v_mps", "w_radps", "max_wheel_mps"),
    mistakes=[
        Mistake(
            "clipped-each-wheel",
            "clipping each wheel on its own changes the ratio ω / v, so the robot drives another arc: scale v and ω by the SAME factor.",
            _clip_each_wheel,
        ),
        Mistake(
            "scaled-v-only",
            "slow down the turn too: multiply BOTH v and ω by max_wheel_mps / (|v| + L |ω|), which keeps the arc.",
            _scale_v_only,
        ),
        Mistake(
            "no-abs",
            "the fastest wheel runs at |v| + L |ω| whatever the signs: take absolute values, or a turn to the right or backing up escapes the limit.",
            lambda v, w, m: _scaled(v, w, m, use_abs=False),
        ),
        Mistake(
            "always-scaled",
            "only a command that is too fast is scaled: when |v| + L |ω| <= max_wheel_mps, return (v, ω) unchanged.",
            lambda v, w, m: _scaled(v, w, m, always=True),
        ),
    ],
    points=2,
)

EXERCISES = [P_CONTROL, WHEEL_SPEEDS, LIMIT_WHEELS]
