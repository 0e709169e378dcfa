"""The broad phase and the swept contact test change no result of an ordinary seeded run.

``SimRobot`` once computed the clearance to the world on every ``sleep`` and tested the
footprint only at the end of each 10 ms step, bisecting the step that touched; now it keeps
a lower bound on the clearance (the last clearance minus the distance driven since) and
tests the whole arc of every step (swept). The robot below is the first version, kept as
the oracle: where the first version saw every contact (these runs drive into the box and
the wall at lab speeds), every pose, odometry reading, scan and event of a seeded run must
agree bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from turtlelab.control import move_to
from turtlelab.kinematics import integrate_pose
from turtlelab.sim import SimRobot
from turtlelab.footprint import clearance_m, footprint_collides


class FirstSimRobot(SimRobot):
    """SimRobot with the first broad phase: the clearance computed on every step."""

    def _first_contact(self, poses, v_true, w_true, h):
        radius = self.spec.bounding_radius_m
        travel = float(np.sum(np.abs(v_true) * h + radius * np.abs(w_true) * h))
        if not self._in_contact and clearance_m(self.world, self._pose_true[:2]) > radius + travel:
            return None
        previous = self._pose_true
        for k, pose in enumerate(poses):
            if footprint_collides(self.world, pose, self.spec):
                return k, self._bisect_contact(previous, v_true[k], w_true[k], h)
            previous = pose
        return None

    def _bisect_contact(self, free_pose, v, w, h):
        """The last free pose along the arc from ``free_pose`` (free) to its end (touching), to 2^-16 of the step."""
        free, touching = 0.0, 1.0
        for _ in range(16):
            mid = 0.5 * (free + touching)
            if footprint_collides(self.world, integrate_pose(free_pose, v, w, mid * h), self.spec):
                touching = mid
            else:
                free = mid
        return integrate_pose(free_pose, v, w, free * h)


def drive_to_each(robot, goals, steps_per_goal=150):
    for goal in goals:
        for _ in range(steps_per_goal):
            cmd = move_to(goal, robot.odometry().pose)
            if cmd.arrived:
                break
            robot.drive(cmd.v_mps, cmd.w_radps)
            robot.sleep(0.1)
            yield


def scenario_loop(robot):
    """Around the parking world's box and circle, reading the LiDAR at 5 Hz."""
    yield from drive_to_each(robot, [(0.7, 0.45), (1.5, 0.45), (1.75, 1.2), (0.6, 1.2)])


def scenario_crash(robot):
    """Straight into the box, on into the wall, turning against it, then away; placed and reset on the way."""
    robot.place((0.5, 0.22, 0.0))
    for v, w, n in [(0.16, 0.0, 60), (0.16, 1.5, 20), (-0.16, 0.0, 10), (0.0, 2.5, 10), (0.16, -0.3, 80)]:
        for _ in range(n):
            robot.drive(v, w)
            robot.sleep(0.1)
            yield
    robot.reset(seed=5)
    robot.drive(0.16, 0.2)
    for _ in range(30):
        robot.sleep(0.05)
        yield


def record(robot_type, scenario, seed=2):
    robot = robot_type("parking", seed=seed)
    rows, scans, events = [], [], []
    for k, _ in enumerate(scenario(robot)):
        rows.append(np.concatenate([robot.true_pose(), robot.odometry().pose, [robot.imu().yaw_rad, robot.time()]]))
        if k % 2 == 0:
            scans.append(robot.scan().ranges_m.copy())
        events += [(e.stamp_s, e.kind, repr(e.detail)) for e in robot.pop_events()]
    return np.array(rows), np.array(scans), events


@pytest.mark.parametrize("scenario", [scenario_loop, scenario_crash], ids=["loop", "crash"])
def test_seeded_runs_repeat_bit_for_bit_with_the_first_broad_phase(scenario):
    rows, scans, events = record(SimRobot, scenario)
    rows_first, scans_first, events_first = record(FirstSimRobot, scenario)
    assert rows.shape == rows_first.shape and len(rows) > 100
    assert np.array_equal(rows.view(np.uint64), rows_first.view(np.uint64))
    assert np.array_equal(scans.view(np.uint64), scans_first.view(np.uint64))
    assert events == events_first
    if scenario is scenario_crash:
        assert any(kind == "collision" for _, kind, _ in events)  # the run did touch the box and the wall


def test_the_bound_is_asked_of_the_grid_then_computed_afresh_when_it_falls_short(monkeypatch):
    import turtlelab.sim.robot as sim_robot
    from turtlelab.sim.robot import _ClearanceGrid

    asked, computed = [], []
    lower_bound_m = _ClearanceGrid.lower_bound_m
    monkeypatch.setattr(_ClearanceGrid, "lower_bound_m", lambda grid, x, y: asked.append((x, y)) or lower_bound_m(grid, x, y))
    monkeypatch.setattr(sim_robot, "clearance_m", lambda world, p: computed.append(1) or clearance_m(world, p))
    robot = SimRobot("parking", seed=1, noise=False)
    margin_m = robot.spec.bounding_radius_m + 0.016  # a step of 0.1 s at 0.16 m/s, straight
    robot.place((1.5, 0.8, 0.0))  # open floor: 0.529 m from the circle, the nearest shape
    robot.drive(0.16, 0.0)
    robot.sleep(0.1)
    assert (len(asked), len(computed)) == (1, 0)  # the grid's bound (0.529 m less at most 3.5 cm) beats the margin
    robot.sleep(0.1)
    assert (len(asked), len(computed)) == (1, 0)  # remembered, less the 0.016 m driven
    for _ in range(30):
        robot.sleep(0.1)
    assert 1 < len(asked) < 31 and 0 < len(computed) <= len(asked) - 1  # near the wall the grid falls short: computed afresh
    before = len(asked), len(computed)
    robot.place((1.5, 0.8, 0.0))  # a jump: the bound is forgotten (and the robot stopped)
    robot.drive(0.16, 0.0)
    robot.sleep(0.1)
    assert (len(asked), len(computed)) == (before[0] + 1, before[1])
    # the bound is now the grid's b - 0.016 m; each step of 0.016 m lowers it by that much and it answers
    # alone while it beats the margin: then the grid is asked again, at the new position
    bound_after = lower_bound_m(_ClearanceGrid(robot.world), 1.5, 0.8) - 0.016 * np.arange(1, 100)  # the robot's grid: the same numbers
    trusted = int(np.argmax(bound_after <= margin_m))  # steps until it falls short
    assert trusted >= 5  # the bound answers alone for several steps
    for _ in range(trusted):
        robot.sleep(0.1)
    assert len(asked) == before[0] + 1
    robot.sleep(0.1)
    assert len(asked) == before[0] + 2


def test_the_grid_bounds_the_clearance_from_below_and_nearly():
    from turtlelab.sim.robot import _ClearanceGrid
    from turtlelab.world import load_world

    for name in ["parking", "square"]:
        world = load_world(name)
        grid = _ClearanceGrid(world)
        x_min, y_min, x_max, y_max = world.bounds
        points = np.random.default_rng(0).uniform((x_min - 0.3, y_min - 0.3), (x_max + 0.3, y_max + 0.3), (2000, 2))
        bounds = np.array([grid.lower_bound_m(x, y) for x, y in points.tolist()])
        clearances = np.array([clearance_m(world, p) for p in points])
        inside = np.isfinite(bounds)
        assert inside.mean() > 0.5 and (bounds[~inside] == -np.inf).all()  # no bound off the grid
        assert (bounds <= clearances).all()  # a lower bound everywhere
        assert (clearances[inside] - bounds[inside] <= 2.0 * 0.05 / np.sqrt(2.0) + 1e-12).all()  # and within a cell's diagonal
        uppers = np.array([grid.upper_bound_m(x, y) for x, y in points.tolist()])
        assert (uppers[~inside] == np.inf).all() and np.isfinite(uppers[inside]).all()
        assert (uppers >= clearances).all()  # an upper bound everywhere
        assert (uppers[inside] - clearances[inside] <= 2.0 * 0.05 / np.sqrt(2.0) + 1e-12).all()  # within a cell's diagonal
