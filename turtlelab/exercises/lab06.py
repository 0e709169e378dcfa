"""Lab 06's exercises: the report's proportional offset on a path point, and a docking step graded by outcome."""

from __future__ import annotations

import math

import numpy as np

from ..offsets import SearchBox
from ._core import Case, Exercise, Mistake
from ._outcome import OutcomeExercise, OutcomeMistake, RunResult, StudentError

__all__ = ["EXERCISES", "shifted_target", "DOCKING_RUNS", "DOCKING_REQUIRED"]


# ----- 6.1 the proportional offset applied to a path point --------------------------------------
def shifted_target(target_W, pose_WR, closest_R, parking_mode, box=SearchBox()):
    """The point to steer to: ``target_W`` shifted sideways by the report's proportional offset.

    closest_R: (2,) the closest return (x, y) in the robot frame, or None (nothing seen).
    Inside the search box (0 < x < th_x, |y| < th_y) the offset is
        d = -sign(c_y) (th_y - |c_y|),   halved in parking mode,   0 when c_y = 0,
    and the target moves by d along the robot's y axis:  target_W + d (-sin theta, cos theta).
    """
    target = np.asarray(target_W, dtype=float)
    if closest_R is None:
        return target
    c_x, c_y = (float(v) for v in closest_R)
    if not (0.0 < c_x < box.th_x_m and abs(c_y) < box.th_y_m) or c_y == 0.0:
        return target
    d = -math.copysign(box.th_y_m - abs(c_y), c_y) * (0.5 if parking_mode else 1.0)
    theta = float(pose_WR[2])
    return target + d * np.array([-math.sin(theta), math.cos(theta)])


def _toward(target_W, pose_WR, closest_R, parking_mode, box=SearchBox()):
    return 2 * np.asarray(target_W, dtype=float) - shifted_target(target_W, pose_WR, closest_R, parking_mode, box)


def _world_y(target_W, pose_WR, closest_R, parking_mode, box=SearchBox()):
    return shifted_target(target_W, (pose_WR[0], pose_WR[1], 0.0), closest_R, parking_mode, box)


def _not_halved(target_W, pose_WR, closest_R, parking_mode, box=SearchBox()):
    return shifted_target(target_W, pose_WR, closest_R, False, box)


def _constant(target_W, pose_WR, closest_R, parking_mode, box=SearchBox()):
    target = np.asarray(target_W, dtype=float)
    if closest_R is None or not bool(box.contains(closest_R)) or closest_R[1] == 0.0:
        return target
    d = -math.copysign(0.08 if parking_mode else 0.15, closest_R[1])
    theta = float(pose_WR[2])
    return target + d * np.array([-math.sin(theta), math.cos(theta)])


def _behind_too(target_W, pose_WR, closest_R, parking_mode, box=SearchBox()):
    if closest_R is not None and closest_R[0] <= 0.0:
        closest_R = (-closest_R[0], closest_R[1]) if closest_R[0] < 0.0 else (1e-9, closest_R[1])
    return shifted_target(target_W, pose_WR, closest_R, parking_mode, box)


def _by_c_y(target_W, pose_WR, closest_R, parking_mode, box=SearchBox()):
    target = np.asarray(target_W, dtype=float)
    if closest_R is None or not bool(box.contains(closest_R)):
        return target
    d = -float(closest_R[1]) * (0.5 if parking_mode else 1.0)
    theta = float(pose_WR[2])
    return target + d * np.array([-math.sin(theta), math.cos(theta)])


_HEADING_UP = (1.0, 0.5, math.pi / 2)
_CASES_61 = [
    Case(((1.0, 0.3), (0.8, 0.3, 0.0), (0.20, -0.05), False), "obstacle ahead on the right, facing +x"),
    Case(((1.0, 0.3), (0.8, 0.3, 0.0), (0.20, 0.12), False), "obstacle ahead on the left"),
    Case(((1.0, 0.3), (0.8, 0.3, 0.0), (0.20, -0.05), True), "on the right, in parking mode"),
    Case(((1.0, 0.8), _HEADING_UP, (0.10, -0.15), False), "facing +y: the robot's left is -x in the world"),
    Case(((2.5, 0.95), (2.2, 0.95, 0.3), (0.25, 0.02), True), "parking mode, turned by 0.3 rad"),
    Case(((0.0, 0.0), (-0.3, 0.1, math.pi), (0.05, 0.19), False), "facing -x, obstacle near the box's edge"),
    Case(((1.0, 0.3), (0.8, 0.3, 0.0), (0.35, -0.05), False), "beyond th_x: outside the box"),
    Case(((1.0, 0.3), (0.8, 0.3, 0.0), (0.20, 0.25), False), "beyond th_y: outside the box"),
    Case(((1.0, 0.3), (0.8, 0.3, 0.0), (-0.10, 0.05), False), "behind the axle: outside the box"),
    Case(((1.0, 0.3), (0.8, 0.3, 0.0), None, False), "nothing seen"),
    Case(((1.0, 0.3), (0.8, 0.3, 0.0), (0.20, 0.0), False), "dead ahead, c_y = 0: neither side"),
    Case(((1.0, 0.3), (0.8, 0.3, 0.5), (0.30, 0.10), False), "wider box th = (0.40, 0.25)", {"box": SearchBox(0.40, 0.25)}),
]

EXERCISE_6_1 = Exercise(
    "6.1",
    "the proportional offset on a path point",
    reference=shifted_target,
    cases=_CASES_61,
    arg_names=("target_W", "pose_WR", "closest_R", "parking_mode"),
    mistakes=[
        Mistake("toward", "the shift goes toward the obstacle: an obstacle on the right (c_y < 0) must move the target to the left (+y_R), d = -sign(c_y) (th_y - |c_y|).", _toward),
        Mistake("world-y", "the shift is along the world's y axis: it must be along the robot's y axis, (-sin theta, cos theta) in the world.", _world_y),
        Mistake("not-halved", "in parking mode the proportional offset is halved (the report's smaller shift near the goal).", _not_halved),
        Mistake("constant", "that is the constant offset (0.15 m, 0.08 m parking): the proportional one is th_y - |c_y|, what it takes to move the obstacle out of the box sideways.", _constant),
        Mistake("behind", "a return behind the axle (x_R <= 0) is not in the search box, which starts at the axle: 0 < x_R < th_x.", _behind_too),
        Mistake("by-c_y", "the shift is th_y - |c_y| (how far the obstacle sits inside the box's side edge), not c_y itself.", _by_c_y),
    ],
    points=2,
)


# ----- 6.2 a docking step, graded by its outcome ---------------------------------------------------
DOCKING_RUNS = 10
"""Docking scenarios a student's step is graded on."""
DOCKING_REQUIRED = 8
"""Successful runs needed for the points."""


def _reference_dock(pose_BR):
    from ..docking import dock_step

    return dock_step(pose_BR)


def _guarded(step):
    """``step`` with its errors (other than NotImplementedError) and bad answers told in words."""
    from ._core import _show

    def guarded(pose_BR):
        given = np.array(pose_BR, dtype=float)  # kept before the step runs (it may change pose_BR), shown only on an error
        try:
            command = step(pose_BR)
        except NotImplementedError:
            raise
        except Exception as error:  # noqa: BLE001 - a student's bug, reported in words
            raise StudentError(error, f"pose_BR={_show(given)}") from error
        if command is None:
            return None
        try:
            v, w = (float(c) for c in command)
        except (TypeError, ValueError):
            raise StudentError(TypeError(f"returned {command!r}; a step returns (v_mps, w_radps) or None"), f"pose_BR={_show(given)}") from None
        if not (math.isfinite(v) and math.isfinite(w)):
            raise StudentError(ValueError(f"returned ({v}, {w}); v and w must be finite"), f"pose_BR={_show(given)}")
        return v, w

    return guarded


def _run_docking_scenario(step, index: int) -> RunResult:
    from ..sim.docking import run_docking

    result = run_docking(_guarded(step), index)
    return RunResult(result.success, result.kind, result.words)


def _drives_on(pose_BR):
    command = _reference_dock(pose_BR)
    return (0.06, 0.0) if command is None else (max(command[0], 0.06), command[1])


def _never_done(pose_BR):
    command = _reference_dock(pose_BR)
    return (0.0, 0.0) if command is None else command


def _axle_in_bay(pose_BR):
    # stops as soon as the axle is past the entrance, x_B > -depth/2
    return None if pose_BR[0] > -0.15 else _reference_dock(pose_BR)


def _straight_in(pose_BR):
    remaining = -float(pose_BR[0])
    return None if remaining < 0.005 else (float(np.clip(1.5 * remaining, 0.04, 0.15)), 0.0)


EXERCISE_6_2 = OutcomeExercise(
    "6.2",
    "your docking step",
    reference=_reference_dock,
    run_scenario=_run_docking_scenario,
    n_runs=DOCKING_RUNS,
    required=DOCKING_REQUIRED,
    mistakes=[
        OutcomeMistake(
            "drives-on",
            "the robot never stops: return None once the remaining distance -x_B is small (a few mm); before that, slow down as it shrinks.",
            _drives_on,
            ("collision-back",),
        ),
        OutcomeMistake(
            "never-done",
            "the robot stops but your step never says so: return None (not (0, 0)) once parked, so the next part of the run can start.",
            _never_done,
            ("stalled", "timeout"),
        ),
        OutcomeMistake(
            "axle-in-bay",
            "the robot stops with its axle just inside the bay, its rear still outside: the whole footprint must be in, so drive on to x_B = 0, the bay's centre.",
            _axle_in_bay,
            ("outside-entrance",),
        ),
        OutcomeMistake(
            "straight-in",
            "the robot scrapes a side wall: it does not come back to the bay's centre line. Steer on the sideways offset y_B as well as the heading theta_B, e.g. w = k_theta (theta_ref - theta_B) with theta_ref = -atan(k_y y_B).",
            _straight_in,
            ("collision-side", "outside-side"),
        ),
    ],
    points=4,
)

EXERCISES = [EXERCISE_6_1, EXERCISE_6_2]
