"""load_world and sim_world: the map of the room on either backend, the simulated world or None."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import turtlelab
from turtlelab import ConfigError, ContractError, Odometry, Robot
from turtlelab.sim import SimRobot


class _RobotWithoutTruth(Robot):
    """The smallest contract robot: stands still at the origin, knows no ground truth."""

    def odometry(self):
        return Odometry(pose=np.zeros(3), v_mps=0.0, w_radps=0.0, stamp_s=0.0)

    def scan(self):  # pragma: no cover - not read here
        raise NotImplementedError

    def imu(self):  # pragma: no cover - not read here
        raise NotImplementedError

    def time(self):
        return 0.0

    def _send_command(self, v_mps, w_radps):  # pragma: no cover - never driven here
        pass

    def _advance(self, dt_s):  # pragma: no cover - never driven here
        pass


class _TruthWithoutWorld(_RobotWithoutTruth):
    def true_pose(self):
        return np.zeros(3)


@pytest.mark.parametrize("name", ["empty", "square", "parking"])
def test_the_simulator_lives_in_the_world_load_world_reads(name):
    room, simulated = turtlelab.load_world(name), SimRobot(name, seed=0).world
    assert room.name == simulated.name
    assert np.array_equal(room.segments, simulated.segments)
    assert np.array_equal(room.circle_array, simulated.circle_array)
    assert sorted(room.goals) == sorted(simulated.goals) and sorted(room.bays) == sorted(simulated.bays)


def test_pose_of_names_the_start_goals_and_bays():
    room = turtlelab.load_world("parking")
    assert np.array_equal(room.pose_of(None), room.start_pose)
    bay = next(iter(room.bays.values()))
    assert np.array_equal(room.pose_of(bay.name), bay.pose)
    with pytest.raises(ConfigError, match=r"start 'nowhere' is no goal or bay of world 'parking'; allowed: \["):
        room.pose_of("nowhere")


def test_load_world_names_the_shipped_worlds_on_a_typo():
    with pytest.raises(ConfigError, match=r"unknown world 'sqare'.*Did you mean 'square'"):
        turtlelab.load_world("sqare")


def test_sim_world_is_the_world_the_robot_is_simulated_in():
    robot = turtlelab.connect("sim", world="square", seed=0)
    world = turtlelab.sim_world(robot)
    assert world is robot.world and world.name == "square"
    assert turtlelab.sim_world(SimRobot(world, seed=1)) is world


def test_sim_world_is_none_without_ground_truth():
    robot = _RobotWithoutTruth()
    assert robot.true_pose() is None and turtlelab.sim_world(robot) is None


def test_sim_world_refuses_what_is_no_robot():
    with pytest.raises(ConfigError, match=r"robot must be a turtlelab.Robot.*got World"):
        turtlelab.sim_world(turtlelab.load_world("square"))


def test_a_backend_with_truth_but_no_world_breaks_the_contract():
    with pytest.raises(ContractError, match=r"_TruthWithoutWorld reports a ground-truth pose but has no .world"):
        turtlelab.sim_world(_TruthWithoutWorld())


def test_importing_turtlelab_does_not_import_the_simulator():
    code = "import sys, turtlelab; print(sorted(m for m in sys.modules if m.startswith('turtlelab.sim')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
