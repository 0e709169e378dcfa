"""The real TurtleBot3 backend: rosbridge v2 through roslibpy.

``turtlelab.connect("ros", host="192.168.1.20")`` (or ``TURTLELAB_BACKEND=ros`` with
``TURTLELAB_ROS_HOST``) gives a :class:`RosRobot`, which meets the same contract as the
simulator and wraps every command in a safety layer (see :mod:`turtlelab.robot.ros_robot`).
roslibpy is imported only when connecting; without it the error names
``pip install "turtlelab[ros]"``.
"""

from .connect import HOST_ENV, PORT_ENV, PROFILE_ENV, BeyondSpecWarning, SimulatorOptionWarning, connect_ros
from .link import RobotConnectionError, RosbridgeLink
from ..errors import MessageError
from ..ros.profiles import PROFILES, Profile
from .ros_robot import RosRobot, SafetyStopError, SensorTimeoutError

__all__ = [
    "connect_ros",
    "RosRobot",
    "RosbridgeLink",
    "Profile",
    "PROFILES",
    "SafetyStopError",
    "SensorTimeoutError",
    "RobotConnectionError",
    "MessageError",
    "SimulatorOptionWarning",
    "BeyondSpecWarning",
    "HOST_ENV",
    "PORT_ENV",
    "PROFILE_ENV",
]
