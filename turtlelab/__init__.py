"""turtlelab: a mobile-robotics course lab for the TurtleBot3 Burger.

The same lab code drives a fast 2D simulator (the default) or the real robot::

    import turtlelab
    from turtlelab import move_to, Gains

    with turtlelab.connect(world="square", seed=1) as robot:
        pose = robot.odometry().pose
        robot.drive(*move_to((1.0, 0.5), pose)[:2])
        robot.sleep(0.1)
"""

from __future__ import annotations

import importlib

from .backends import connect
from .bag import BagError, Recorder, load_bag, save_bag
from .contract import ContractError, Event, Robot, RobotClosedError, check_robot, check_seed_determinism
from .control import Gains, MoveToCommand, move_to, move_to_controller
from .data import data_dir, data_path
from .errors import (
    ConfigError,
    MissingExtraError,
    TurtlelabError,
    WorldFileError,
)
from .frames import (
    compose,
    inverse,
    relative_pose,
    robot_to_world,
    rotation,
    world_to_robot,
    wrap_angle,
)
from .kinematics import integrate_pose, unicycle_to_wheels, wheels_to_unicycle
from .offsets import SearchBox, closest_point, scan_offset
from .readings import Imu, Odometry, Scan
from .run import Observation, Trace, run
from .shapes import Bay, Box, Circle, Goal, Wall
from .spec import BURGER, LAB_LIMITS, LDS01, LDS02, SPEC_LIMITS, LidarSpec, Limits, RobotSpec
from .trajectory import (
    WaypointFollower,
    WaypointResult,
    follow,
    polyline_waypoints,
    square_waypoints,
)
from .world import World, load_world, sim_world, world_names

__version__ = "0.1.0"

__all__ = [
    # the backend switch and the contract
    "connect",
    "Robot",
    "check_robot",
    "check_seed_determinism",
    "Event",
    # readings
    "Odometry",
    "Imu",
    "Scan",
    # the report's obstacle offsets (lab 05)
    "closest_point",
    "SearchBox",
    "scan_offset",
    # the robot's numbers
    "BURGER",
    "LDS01",
    "LDS02",
    "LAB_LIMITS",
    "SPEC_LIMITS",
    "Limits",
    "RobotSpec",
    "LidarSpec",
    # frames and kinematics
    "wrap_angle",
    "rotation",
    "world_to_robot",
    "robot_to_world",
    "compose",
    "inverse",
    "relative_pose",
    "unicycle_to_wheels",
    "wheels_to_unicycle",
    "integrate_pose",
    # control and runs
    "move_to",
    "Gains",
    "MoveToCommand",
    "run",
    "Trace",
    "Observation",
    "move_to_controller",
    # recorded runs: ROS bags (rosbag2/MCAP, rosbag1)
    "Recorder",
    "save_bag",
    "load_bag",
    "BagError",
    # trajectories
    "square_waypoints",
    "polyline_waypoints",
    "WaypointFollower",
    "WaypointResult",
    "follow",
    # worlds: the map of the room on either backend, the simulated world or None
    "load_world",
    "sim_world",
    "world_names",
    "World",
    "Wall",
    "Box",
    "Circle",
    "Goal",
    "Bay",
    # files
    "data_dir",
    "data_path",
    # errors
    "TurtlelabError",
    "ConfigError",
    "WorldFileError",
    "MissingExtraError",
    "RobotClosedError",
    "ContractError",
    # submodules loaded on first use
    "sim",
    "live",
    "plotting",
    "localisation",
    "mapping",
]

# Heavy or backend-specific parts load on first attribute access (turtlelab.sim, turtlelab.plotting,
# turtlelab.localisation, which imports filterpy and scipy; turtlelab.live, which imports anywidget).
_LAZY_SUBMODULES = {"sim", "live", "plotting", "robot", "localisation", "mapping"}


def __getattr__(name: str):
    if name in _LAZY_SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'turtlelab' has no attribute {name!r}")
