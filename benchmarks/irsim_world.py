"""The same world in ir-sim: a turtlelab World, Burger and LDS-01 written as an ir-sim YAML scene.

ir-sim (PyPI ``ir-sim``) reads its scenes from YAML. This module translates, shape by shape:

    turtlelab                       ir-sim
    Wall (arena walls too)          obstacle, shape linestring through both ends (world frame)
    Box (center, size, heading)     obstacle, shape rectangle (length, width) at state [cx, cy, heading]
    Circle                          obstacle, shape circle at state [cx, cy, 0] (ir-sim buffers it to a 64-gon)
    Bay with walls                  obstacle, shape linestring entrance-right -> back -> entrance-left
    Burger footprint                robot, shape polygon (the same 4 corners, robot frame), kinematics diff
    LDS-01                          robot sensor lidar2d: 360 beams 1 deg apart, 0.12-3.5 m, mounted 32 mm behind

ir-sim spreads ``number`` beams over ``angle_range`` inclusive of both ends (increment =
range / (number - 1)), so 360 beams 1 deg apart need an angle range of 359 deg; its beams
then run from -179.5 deg to +179.5 deg, ours from 0 deg to 359 deg: the same directions up
to half a degree, which changes no cost.
"""

from __future__ import annotations

import contextlib
import io
import math
import tempfile
from pathlib import Path

import numpy as np
import yaml

from turtlelab.world import World
from turtlelab.spec import BURGER, LAB_LIMITS, LDS01, LidarSpec, Limits, RobotSpec


def _xy(values) -> list[float]:
    return [float(v) for v in values]


def scene(
    world: World,
    start_pose,
    *,
    step_time_s: float = 0.1,
    spec: RobotSpec = BURGER,
    lidar: LidarSpec = LDS01,
    limits: Limits = LAB_LIMITS,
    with_lidar: bool = True,
) -> dict:
    """The ir-sim scene (a dict ready for yaml.safe_dump) equivalent to ``world`` with a Burger at ``start_pose``.

    ``with_lidar=False`` leaves the LiDAR off the robot (ir-sim casts every sensor on every step).
    """
    obstacles = []
    for wall in world.walls:
        obstacles.append({"shape": {"name": "linestring", "vertices": [_xy(wall.start_W), _xy(wall.end_W)]}, "state": [0.0, 0.0, 0.0]})
    for box in world.boxes:
        length, width = box.size_m
        obstacles.append(
            {"shape": {"name": "rectangle", "length": float(length), "width": float(width)}, "state": [*_xy(box.center_W), float(box.heading_rad)]}
        )
    for circle in world.circles:
        obstacles.append({"shape": {"name": "circle", "radius": float(circle.radius_m)}, "state": [*_xy(circle.center_W), 0.0]})
    for bay in world.bays.values():
        segments = bay.segments()
        if len(segments):
            vertices = [_xy(segments[0, 0])] + [_xy(s[1]) for s in segments]
            obstacles.append({"shape": {"name": "linestring", "vertices": vertices}, "state": [0.0, 0.0, 0.0]})

    x_min, y_min, x_max, y_max = world.bounds
    increment_deg = math.degrees(lidar.angle_increment_rad)
    robot = {
        "kinematics": {"name": "diff"},
        "shape": {"name": "polygon", "vertices": [_xy(p) for p in spec.footprint_m]},
        "state": _xy(start_pose),
        "vel_min": [-limits.max_linear_mps, -limits.max_angular_radps],
        "vel_max": [limits.max_linear_mps, limits.max_angular_radps],
        "sensors": [] if not with_lidar else [
            {
                "name": "lidar2d",
                "range_min": float(lidar.range_min_m),
                "range_max": float(lidar.range_max_m),
                "angle_range": math.radians(increment_deg * (lidar.n_beams - 1)),
                "number": int(lidar.n_beams),
                "scan_time": float(lidar.period_s),
                "noise": False,
                "offset": [*_xy(spec.lidar_offset_R), 0.0],
            }
        ],
    }
    return {
        "world": {
            "width": float(x_max - x_min),
            "height": float(y_max - y_min),
            "offset": [float(x_min), float(y_min)],
            "step_time": float(step_time_s),
            "sample_time": float(step_time_s),
            "collision_mode": "stop",
            "control_mode": "auto",
        },
        "robot": [robot],
        "obstacle": obstacles,
    }


def make_env(world: World, start_pose, *, step_time_s: float = 0.1, with_lidar: bool = True, seed: int = 0, directory: Path | None = None):
    """A headless ir-sim environment (no figure, no window, no keyboard) of ``world``."""
    with contextlib.redirect_stdout(io.StringIO()):  # ir-sim prints its matplotlib backend attempts on import
        import irsim

    folder = Path(directory) if directory is not None else Path(tempfile.mkdtemp(prefix="irsim_scene_"))
    path = folder / f"{world.name}{'' if with_lidar else '_no_lidar'}.yaml"
    path.write_text(yaml.safe_dump(scene(world, start_pose, step_time_s=step_time_s, with_lidar=with_lidar)), encoding="utf-8")
    return irsim.make(str(path), headless=True, log_level="WARNING", seed=seed)


def irsim_beam_angles_rad(lidar: LidarSpec = LDS01) -> np.ndarray:
    """The sensor-frame beam angles ir-sim uses for ``lidar`` (see the module docstring)."""
    half = 0.5 * lidar.angle_increment_rad * (lidar.n_beams - 1)
    return np.linspace(-half, half, lidar.n_beams)
