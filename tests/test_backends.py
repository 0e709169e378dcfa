import subprocess
import sys

import pytest

import turtlelab
from turtlelab.errors import ConfigError
from turtlelab.sim import SimRobot


def test_default_is_the_simulator(monkeypatch):
    monkeypatch.delenv("TURTLELAB_BACKEND", raising=False)
    robot = turtlelab.connect(world="square", seed=0)
    assert isinstance(robot, SimRobot) and robot.world.name == "square"


def test_environment_picks_the_backend(monkeypatch):
    monkeypatch.setenv("TURTLELAB_BACKEND", "sim")
    assert isinstance(turtlelab.connect(), SimRobot)
    monkeypatch.setenv("TURTLELAB_BACKEND", "gazebo")
    with pytest.raises(ConfigError, match=r"unknown backend 'gazebo'; allowed: 'ros', 'sim' \(from the TURTLELAB_BACKEND environment variable\)"):
        turtlelab.connect()


def test_unknown_backend_suggests_a_close_match():
    with pytest.raises(ConfigError, match=r"unknown backend 'simm'; allowed: 'ros', 'sim'. Did you mean 'sim'\?"):
        turtlelab.connect("simm")


def test_unknown_option_lists_the_allowed_ones():
    with pytest.raises(ConfigError, match=r"unknown option for the 'sim' backend 'wrld'; allowed: .*'world'.*Did you mean 'world'"):
        turtlelab.connect("sim", wrld="parking")


def test_import_stays_light():
    code = "import sys, turtlelab; print(sorted(m for m in ('roslibpy', 'ipywidgets', 'websockets', 'matplotlib.pyplot') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_subpackages_load_on_first_use():
    assert turtlelab.sim.SimRobot is SimRobot
    with pytest.raises(AttributeError, match="has no attribute 'nope'"):
        turtlelab.nope  # noqa: B018
