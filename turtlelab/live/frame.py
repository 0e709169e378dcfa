"""What a live view shows at one moment, read from any robot, and how it goes on the wire.

A :class:`Frame` is plain numbers: the robot's time, its odometry pose, the ground truth
where the backend knows it, the command last sent and the scan, in the robot frame and in
the world. The world points are the robot-frame points taken through the odometry pose at
the scan's time (the revolution is up to 0.2 s old: a turning robot has turned since),

    p_W = R(theta) p_R + (x, y),        (x, y, theta) = pose_WR from odometry at scan.stamp_s,

so on the simulator a scan that sits off the walls shows the odometry's drift from the truth.
Frames are read with ``peek_scan()``: looking changes nothing in the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..contract import Event, Robot
from ..errors import TurtlelabError
from ..frames import interpolate_pose, robot_to_world

__all__ = ["Frame", "read_frame", "world_shapes", "event_text"]


@dataclass(frozen=True)
class Frame:
    """One moment of a robot, in numbers (see the module docstring).

    t_s: the robot's clock [s]; odometry_WR, true_WR: poses (3,) [m, m, rad] (true_WR None
    where unknown); command: the (v [m/s], w [rad/s]) last sent; scan_R, scan_W: (k, 2)
    valid returns in the robot frame and in the world [m] (empty without a scan); scan_stamp_s:
    the revolution's time; scan_pose_WR: the odometry pose scan_W was drawn from; problem: why
    a reading failed (a silent topic), or "".
    """

    t_s: float
    odometry_WR: np.ndarray
    true_WR: np.ndarray | None
    command: tuple[float, float]
    scan_R: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    scan_W: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    scan_stamp_s: float = math.nan
    scan_pose_WR: np.ndarray | None = None
    problem: str = ""


def read_frame(robot: Robot, *, with_scan: bool = True, recent=None) -> Frame:
    """The robot's state now, read without changing it (a sensor that fails is named in ``problem``).

    recent: (times (k,), odometry poses (k, 3)) noted lately, to find the pose at the scan's
    time (``frames.interpolate_pose``); without them the scan is drawn from the pose now.
    """
    command = tuple(float(c) for c in robot.last_command)
    try:
        t_s = float(robot.time())
        odometry_WR = robot.odometry().pose
        true_WR = robot.true_pose()
        if not with_scan:
            return Frame(t_s, odometry_WR, true_WR, command)
        scan = robot.peek_scan()
    except TurtlelabError as error:  # a silent topic on a real robot: show why, keep watching
        return Frame(math.nan, np.full(3, math.nan), None, command, problem=str(error))
    scan_pose_WR = odometry_WR
    if recent is not None and len(recent[0]) and recent[0][-1] >= scan.stamp_s:
        scan_pose_WR = interpolate_pose(*recent, scan.stamp_s)
    scan_R = scan.points_robot()
    return Frame(t_s, odometry_WR, true_WR, command, scan_R, robot_to_world(scan_R, scan_pose_WR), scan.stamp_s, scan_pose_WR)


def world_shapes(world) -> dict:
    """The world's shapes as plain lists for the front end: segments, circles, bays, goals, bounds."""
    if world is None:
        return {}
    return {
        "name": world.name,
        "segments": np.asarray(world.segments, dtype=float).reshape(-1, 4).round(4).tolist(),
        "circles": np.asarray(world.circle_array, dtype=float).reshape(-1, 3).round(4).tolist(),
        "bays": [np.asarray(bay.corners(), dtype=float).round(4).tolist() for bay in world.bays.values()],
        "goals": [[name, *np.asarray(goal.position_W, dtype=float).round(4).tolist()] for name, goal in world.goals.items()],
        "bounds": [float(b) for b in world.bounds],
    }


def event_text(event: Event) -> str:
    """An event in a short line: 'collision', 'deadman: no new command for 0.5 s (deadman)'."""
    reason = event.detail.get("reason")
    return f"{event.kind}: {reason}" if reason else event.kind
