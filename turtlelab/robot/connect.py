"""``connect_ros``: the ros backend's options, checked, with their environment variables.

=================  ===========================  =========  ==============================================
option             environment variable         default    meaning
=================  ===========================  =========  ==============================================
host               TURTLELAB_ROS_HOST           127.0.0.1  where rosbridge_server runs (the robot)
port               TURTLELAB_ROS_PORT           9090       its WebSocket port
profile            TURTLELAB_ROS_PROFILE        detected   noetic, humble or jazzy (None: ask rosapi)
connect_timeout_s                               5.0        give up connecting (and waiting for sensors)
deadman_s                                       0.5        a command expires this long after the last drive/sleep
odom_timeout_s                                  0.5        stop when /odom is silent this long
scan_timeout_s                                  1.0        stop when /scan is silent this long
use_sim_time       TURTLELAB_ROS_SIM_TIME       auto       follow /clock: auto (when the robot publishes it), 1 or 0
clock_timeout_s    TURTLELAB_ROS_CLOCK_TIMEOUT  0.5        stop when the followed /clock is silent this long (wall time)
ground_truth       TURTLELAB_ROS_GROUND_TRUTH   0          simulator only: true_pose() and collisions from /sim/*
limits                                          LAB        the velocity envelope
lidar              TURTLELAB_LIDAR              None       the robot's LiDAR, "lds01" or "lds02" (``robot.lidar``)
=================  ===========================  =========  ==============================================

An argument wins over its environment variable. Simulator options are accepted so a lab
runs unchanged with ``TURTLELAB_BACKEND=ros``: ``world`` and ``start`` say where the robot
stands in the lab's frame (odometry is reported in that frame), ``seed`` and ``noise`` have
nothing to act on. A warning says so once per connect, since the real room is used. ``lidar``
simulates nothing either (each scan carries its own LiDAR's beams and window): it says which
LiDAR the robot carries, so the scan consumers take its noise model (``robot.lidar``; None
when not given).
The world is kept as the map of the room (``robot.world``).

Time follows ``/clock`` when the robot publishes it, as ROS nodes do with ``use_sim_time``:
only a simulator publishes it (the virtual TurtleBot3, Gazebo), and its time is then the
robot's, whatever its speed; keeping wall time against a simulator running ten times faster
would let the robot drive 5 s of its time on a 0.5 s deadman. A real TurtleBot3 publishes
no ``/clock``, so nothing changes there. ``use_sim_time=False`` keeps wall time anyway;
``True`` refuses a robot without ``/clock``.

``ground_truth`` (off by default) asks a simulator behind rosbridge for what only it knows: the
true pose on ``/sim/ground_truth`` and collisions on ``/sim/events``, with ``world`` as the map
they refer to; the robot is then carried to ``start`` on ``/sim/place``. A real robot offers
none of it, and ``true_pose()`` stays None there, so a lab's guarded judgements
(``sim_world(robot)``) are skipped.
"""

from __future__ import annotations

import os
import re
import warnings

import numpy as np

from .._validate import pose_array, positive_float
from ..errors import ConfigError
from ..frames import wrap_angle
from ..spec import LAB_LIMITS, SPEC_MAX_ANGULAR_RADPS, SPEC_MAX_LINEAR_MPS, Limits, lidar_named
from ..world import World, load_world
from .link import RosbridgeLink
from ..ros.profiles import profile_named
from .ros_robot import RosRobot

__all__ = ["connect_ros", "SimulatorOptionWarning", "BeyondSpecWarning", "HOST_ENV", "PORT_ENV", "PROFILE_ENV", "SIM_TIME_ENV", "GROUND_TRUTH_ENV", "CLOCK_TIMEOUT_ENV"]

HOST_ENV = "TURTLELAB_ROS_HOST"
PORT_ENV = "TURTLELAB_ROS_PORT"
PROFILE_ENV = "TURTLELAB_ROS_PROFILE"
SIM_TIME_ENV = "TURTLELAB_ROS_SIM_TIME"
GROUND_TRUTH_ENV = "TURTLELAB_ROS_GROUND_TRUTH"
CLOCK_TIMEOUT_ENV = "TURTLELAB_ROS_CLOCK_TIMEOUT"
_SIM_TIME_WORDS = {"auto": None, "1": True, "true": True, "yes": True, "0": False, "false": False, "no": False}

_HOST_PATTERN = re.compile(r"^[A-Za-z0-9.\-:\[\]]+$")  # a name, IPv4 or bracketed IPv6, no scheme or path


class SimulatorOptionWarning(UserWarning):
    """A simulator option was given to the ros backend, where the real world is used."""


class BeyondSpecWarning(UserWarning):
    """Limits beyond the Burger's spec were given to the ros backend, whose firmware caps them."""


def _from_env(value, name: str, env: str):
    """(value, source): the argument if given, else the environment variable, else None."""
    if value is not None:
        return value, name
    raw = os.environ.get(env, "").strip()
    return (raw or None), f"{name} (from {env})"


def _host(value) -> str:
    host, source = _from_env(value, "host", HOST_ENV)
    if host is None:
        return "127.0.0.1"
    if not isinstance(host, str) or not _HOST_PATTERN.match(host):
        raise ConfigError(
            f"{source} must be a host name or IP address such as '192.168.1.20' or 'turtlebot.local' "
            f"(no 'ws://' and no port), got {host!r}"
        )
    return host


def _clock_timeout(value) -> float:
    """The wall seconds a followed /clock may stay silent: the argument, else its environment variable, else 0.5."""
    timeout, source = _from_env(value, "clock_timeout_s", CLOCK_TIMEOUT_ENV)
    if timeout is None:
        return 0.5
    try:
        return positive_float(source, float(timeout))
    except (TypeError, ValueError):
        raise ConfigError(f"{source} must be a number of seconds > 0, got {timeout!r}") from None


def _port(value) -> int:
    port, source = _from_env(value, "port", PORT_ENV)
    if port is None:
        return 9090
    try:
        number = int(port)
        ok = not isinstance(port, bool) and float(port) == number and 1 <= number <= 65535
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ConfigError(f"{source} must be a TCP port, an integer in 1..65535 (rosbridge's default is 9090), got {port!r}")
    return number


def _profile(value):
    name, source = _from_env(value, "profile", PROFILE_ENV)
    if name is None or (isinstance(name, str) and name.lower() == "auto"):
        return None
    try:
        return profile_named(name)
    except ConfigError as error:
        raise ConfigError(f"{error} (from {PROFILE_ENV})" if source != "profile" else str(error)) from None


def _switch(name: str, value, env: str, meaning: str) -> bool | None:
    """True, False or None (auto) from the argument, else its environment variable."""
    if value is not None:
        if not isinstance(value, bool):
            raise ConfigError(f"{name} must be None ({meaning}), True or False, got {value!r}")
        return value
    raw = os.environ.get(env, "").strip().lower()
    if raw and raw not in _SIM_TIME_WORDS:
        raise ConfigError(f"{env} must be one of {sorted(_SIM_TIME_WORDS)}, got {raw!r}")
    return _SIM_TIME_WORDS.get(raw)


def _start_pose(world, start) -> np.ndarray | None:
    """The lab-frame pose the robot stands at: ``start`` (a pose or a goal/bay name) or the world's start."""
    if world is None and start is None:
        return None
    if isinstance(start, str) or (start is None and world is not None):
        if world is None:
            raise ConfigError(f"start={start!r} names a place of a world; pass world= too, or a pose [x, y, theta]")
        world = world if isinstance(world, World) else load_world(world)
        return world.pose_of(start)
    pose = pose_array("start", start)
    pose[2] = wrap_angle(pose[2])
    return pose


def connect_ros(
    host: str | None = None,
    port: int | None = None,
    profile: str | None = None,
    *,
    limits: Limits = LAB_LIMITS,
    connect_timeout_s: float = 5.0,
    deadman_s: float = 0.5,
    odom_timeout_s: float = 0.5,
    scan_timeout_s: float = 1.0,
    use_sim_time: bool | None = None,
    clock_timeout_s: float | None = None,
    ground_truth: bool | None = None,
    world=None,
    start=None,
    seed=None,
    noise=None,
    lidar=None,
) -> RosRobot:
    """A :class:`RosRobot` connected to rosbridge at ``host:port`` (see the module docstring).

    Raises ConfigError for a bad option, RobotConnectionError when rosbridge cannot be
    reached within ``connect_timeout_s`` or the robot's topics stay silent, and
    MissingExtraError when roslibpy is not installed.
    """
    host, port, chosen = _host(host), _port(port), _profile(profile)
    timeouts = {
        "connect_timeout_s": positive_float("connect_timeout_s", connect_timeout_s),
        "deadman_s": positive_float("deadman_s", deadman_s),
        "odom_timeout_s": positive_float("odom_timeout_s", odom_timeout_s),
        "scan_timeout_s": positive_float("scan_timeout_s", scan_timeout_s),
        "clock_timeout_s": _clock_timeout(clock_timeout_s),
    }
    sim_time = _switch("use_sim_time", use_sim_time, SIM_TIME_ENV, "auto: follow /clock when the robot publishes it")
    truth = bool(_switch("ground_truth", ground_truth, GROUND_TRUTH_ENV, "off"))
    republish_period_s = 0.1
    if timeouts["deadman_s"] <= republish_period_s:
        raise ConfigError(f"deadman_s must exceed the 0.1 s re-publish period, got {deadman_s!r}")
    if not isinstance(limits, Limits):
        raise ConfigError(f"limits must be a turtlelab.Limits, got {limits!r}")
    if limits.max_linear_mps > SPEC_MAX_LINEAR_MPS or limits.max_angular_radps > SPEC_MAX_ANGULAR_RADPS:
        warnings.warn(
            f"limits {limits.max_linear_mps:g} m/s, {limits.max_angular_radps:g} rad/s are beyond the Burger's spec "
            f"({SPEC_MAX_LINEAR_MPS:g} m/s, {SPEC_MAX_ANGULAR_RADPS:g} rad/s): the robot's firmware caps its speed anyway "
            "(the ROS 2 firmware at about 0.21 m/s and 2.64 rad/s), so commands above that are not driven as sent",
            BeyondSpecWarning,
            stacklevel=3,
        )
    lidar_spec = None if lidar is None else lidar_named(lidar)
    ignored = {k: v for k, v in {"world": world, "start": start, "seed": seed, "noise": noise}.items() if v is not None}
    if isinstance(ignored.get("world"), World):
        ignored["world"] = ignored["world"].name
    if world is not None and not isinstance(world, World):
        world = load_world(world)
    start_pose = _start_pose(world, start)
    if ignored:
        where = (
            f"odometry is reported in the lab's frame, with the robot standing at {np.round(start_pose, 3).tolist()} "
            "[x, y, theta] when connecting: place it there"
            if start_pose is not None
            else "odometry is the robot's own /odom"
        )
        warnings.warn(
            f"the ros backend drives the real robot in the real room: {', '.join(f'{k}={v!r}' for k, v in ignored.items())} "
            f"simulate nothing here; {where}.",
            SimulatorOptionWarning,
            stacklevel=3,
        )
    transport = None if os.environ.get("ROSLIBPY_TRANSPORT") else "asyncio"
    link = RosbridgeLink(host, port, transport=transport)
    return RosRobot(
        link, profile=chosen, limits=limits, start=start_pose, world=world, use_sim_time=sim_time, ground_truth=truth, republish_period_s=republish_period_s,
        lidar=lidar_spec, **timeouts
    )
