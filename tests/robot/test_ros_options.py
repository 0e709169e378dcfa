"""connect("ros", ...) options: checked with errors that name the option, the value and what is allowed."""

from __future__ import annotations

import sys
import warnings

import numpy as np
import pytest

import turtlelab
from turtlelab import ConfigError, MissingExtraError
from turtlelab.robot import connect as connect_module
from turtlelab.robot.connect import BeyondSpecWarning, SimulatorOptionWarning, _host, _port, _profile, _start_pose


@pytest.fixture(autouse=True)
def clean_env(monkeypatch):
    for name in ("TURTLELAB_ROS_HOST", "TURTLELAB_ROS_PORT", "TURTLELAB_ROS_PROFILE", "TURTLELAB_BACKEND"):
        monkeypatch.delenv(name, raising=False)


@pytest.fixture
def made(monkeypatch):
    """The options connect() hands to RosRobot, recorded instead of connecting."""
    options = {}

    class Recorder:
        def __init__(self, link, **given):
            options.update(given)

    monkeypatch.setattr(connect_module, "RosRobot", Recorder)
    return options


@pytest.mark.parametrize("value", ["ws://robot:9090", "robot:9090/x", "", "my robot", 12])
def test_bad_hosts(value):
    with pytest.raises(ConfigError, match=r"host must be a host name or IP address .* got"):
        _host(value)


def test_hosts_and_ports_from_arguments_and_environment(monkeypatch):
    assert (_host(None), _port(None)) == ("127.0.0.1", 9090)
    monkeypatch.setenv("TURTLELAB_ROS_HOST", "192.168.1.20")
    monkeypatch.setenv("TURTLELAB_ROS_PORT", "9091")
    assert (_host(None), _port(None)) == ("192.168.1.20", 9091)
    assert (_host("turtlebot.local"), _port(9092)) == ("turtlebot.local", 9092)  # arguments win
    monkeypatch.setenv("TURTLELAB_ROS_HOST", "a robot")
    with pytest.raises(ConfigError, match=r"host \(from TURTLELAB_ROS_HOST\) must be a host name"):
        _host(None)
    monkeypatch.setenv("TURTLELAB_ROS_PORT", "ninety")
    with pytest.raises(ConfigError, match=r"port \(from TURTLELAB_ROS_PORT\) must be a TCP port.*'ninety'"):
        _port(None)


@pytest.mark.parametrize("value", [0, 65536, -1, 9090.5, True, "x"])
def test_bad_ports(value):
    with pytest.raises(ConfigError, match="must be a TCP port, an integer in 1..65535"):
        _port(value)


def test_profiles(monkeypatch):
    assert _profile(None) is None and _profile("auto") is None
    assert _profile("jazzy").name == "jazzy"
    monkeypatch.setenv("TURTLELAB_ROS_PROFILE", "foxy")
    with pytest.raises(ConfigError, match=r"unknown ROS profile 'foxy'; allowed: 'humble', 'jazzy', 'noetic' \(from TURTLELAB_ROS_PROFILE\)"):
        _profile(None)


@pytest.mark.parametrize(
    "option, value, message",
    [
        ("connect_timeout_s", 0, "connect_timeout_s must be > 0"),
        ("deadman_s", float("nan"), "deadman_s must be a finite number"),
        ("deadman_s", 0.05, "deadman_s must exceed the 0.1 s re-publish period"),
        ("odom_timeout_s", -1, "odom_timeout_s must be > 0"),
        ("scan_timeout_s", "soon", "scan_timeout_s must be a finite number"),
        ("limits", (0.2, 2.0), "limits must be a turtlelab.Limits"),
        ("start", (1.0, 2.0), r"start must be a pose \[x, y, theta\]"),
    ],
)
def test_bad_options_fail_before_connecting(option, value, message):
    with pytest.raises(ConfigError, match=message):
        turtlelab.connect("ros", **{option: value})


def test_unknown_options_list_the_allowed_ones():
    with pytest.raises(ConfigError, match=r"unknown option for the 'ros' backend 'prot'.*Did you mean 'port'"):
        turtlelab.connect("ros", prot=9090)


def test_the_backend_switch_reads_the_environment(monkeypatch):
    monkeypatch.setenv("TURTLELAB_BACKEND", "ros")
    monkeypatch.setenv("TURTLELAB_ROS_PORT", "0")
    with pytest.raises(ConfigError, match=r"port \(from TURTLELAB_ROS_PORT\)"):
        turtlelab.connect(world="square")


def test_start_poses_from_worlds():
    np.testing.assert_allclose(_start_pose("square", None), [0.75, 0.75, 0.0])  # the world's start
    np.testing.assert_allclose(_start_pose("square", "B"), [1.75, 1.75, 0.0])
    np.testing.assert_allclose(_start_pose(None, [1, 2, 4.0]), [1, 2, 4.0 - 2 * np.pi])
    assert _start_pose(None, None) is None
    with pytest.raises(ConfigError, match=r"start 'Z' is no goal or bay of world 'square'; allowed: \['A', 'B', 'C', 'D'\]"):
        _start_pose("square", "Z")
    with pytest.raises(ConfigError, match="pass world= too"):
        _start_pose(None, "A")


def test_simulator_options_warn_once_and_say_the_real_room_is_used(made):
    with pytest.warns(SimulatorOptionWarning) as caught:
        turtlelab.connect("ros", world="square", seed=1, noise=False)
    assert len(caught) == 1
    text = str(caught[0].message)
    assert "real room" in text and "world='square'" in text and "seed=1" in text and "[0.75, 0.75, 0.0]" in text
    np.testing.assert_allclose(made["start"], [0.75, 0.75, 0.0])


def test_the_clock_timeout_comes_from_the_option_else_the_environment(monkeypatch, made):
    monkeypatch.delenv("TURTLELAB_ROS_CLOCK_TIMEOUT", raising=False)
    turtlelab.connect("ros")
    assert made["clock_timeout_s"] == 0.5
    monkeypatch.setenv("TURTLELAB_ROS_CLOCK_TIMEOUT", "3")
    turtlelab.connect("ros")
    assert made["clock_timeout_s"] == 3.0
    turtlelab.connect("ros", clock_timeout_s=0.2)  # the argument wins
    assert made["clock_timeout_s"] == 0.2
    monkeypatch.setenv("TURTLELAB_ROS_CLOCK_TIMEOUT", "soon")
    with pytest.raises(ConfigError, match=r"clock_timeout_s \(from TURTLELAB_ROS_CLOCK_TIMEOUT\) must be a number of seconds > 0, got 'soon'"):
        turtlelab.connect("ros")
    monkeypatch.setenv("TURTLELAB_ROS_CLOCK_TIMEOUT", "0")
    with pytest.raises(ConfigError, match=r"clock_timeout_s \(from TURTLELAB_ROS_CLOCK_TIMEOUT\) must be a number of seconds > 0, got '0'"):
        turtlelab.connect("ros")


def test_lidar_names_the_robots_lidar_from_the_option_else_the_environment(monkeypatch, made):
    from turtlelab.spec import LDS01, LDS02

    monkeypatch.delenv("TURTLELAB_LIDAR", raising=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the LiDAR a robot carries is no simulator option: no warning
        turtlelab.connect("ros", lidar="lds02")
        assert made["lidar"] is LDS02
        turtlelab.connect("ros")
        assert made["lidar"] is None  # not said: the scan consumers fall back to the LDS-01
        monkeypatch.setenv("TURTLELAB_LIDAR", "lds02")
        turtlelab.connect("ros")
        assert made["lidar"] is LDS02
        turtlelab.connect("ros", lidar="lds01")  # the argument wins
        assert made["lidar"] is LDS01
    with pytest.raises(ConfigError, match=r"unknown lidar 'lds3'"):
        turtlelab.connect("ros", lidar="lds3")


def test_a_missing_roslibpy_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "roslibpy", None)  # what an uninstalled package looks like to import
    with pytest.raises(MissingExtraError, match=r'pip install "turtlelab\[ros\]"'):
        turtlelab.connect("ros", connect_timeout_s=0.5)


def test_importing_turtlelab_does_not_import_roslibpy():
    import subprocess

    code = "import sys, turtlelab, turtlelab.robot; print(sorted(m for m in ('roslibpy', 'websockets', 'ipywidgets', 'autobahn') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.strip() == "[]"


def test_limits_beyond_the_spec_warn_that_the_firmware_caps_them(monkeypatch):
    monkeypatch.setattr(connect_module, "RosRobot", lambda link, **options: options)
    with pytest.warns(BeyondSpecWarning, match=r"limits 0.5 m/s, 2.5 rad/s are beyond the Burger's spec .* firmware caps its speed anyway"):
        options = turtlelab.connect("ros", limits=turtlelab.Limits(0.5, 2.5, beyond_spec=True))
    assert options["limits"].max_linear_mps == 0.5  # passed on as asked: the firmware has the last word
    turtlelab.connect("ros", limits=turtlelab.Limits(0.22, 2.84))  # the spec itself: no warning (warnings are errors here)
