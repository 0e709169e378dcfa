"""Continuous contact: at any speed the simulator allows, no pose of the footprint overlaps a shape.

The simulator tests the whole arc of every 10 ms step, not only its end. The oracle here is
independent of how it does so: with noise off, the robot drives the commanded arc exactly,
so between two observed poses (one internal step apart) every pose it passed through is
known. Each is sampled densely and tested with the footprint shrunk by 1 mm
(``footprints_touch`` with a margin of -1 mm): nothing may reach more than 1 mm into it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from turtlelab.footprint import footprint_clearance_m, footprint_clearances_m, footprint_collides, footprints_touch
from turtlelab.kinematics import integrate_pose
from turtlelab.shapes import Box, Circle, Wall
from turtlelab.sim import SUBSTEP_S, SimRobot
from turtlelab.spec import BEYOND_SPEC_FACTOR, BURGER, SPEC_MAX_ANGULAR_RADPS, SPEC_MAX_LINEAR_MPS, Limits
from turtlelab.world import World

OVERLAP_M = 1e-3
FASTEST = Limits(BEYOND_SPEC_FACTOR * SPEC_MAX_LINEAR_MPS, BEYOND_SPEC_FACTOR * SPEC_MAX_ANGULAR_RADPS, beyond_spec=True)


def test_the_batch_test_agrees_with_the_single_pose_test_and_its_margin_grows_the_rectangle():
    rng = np.random.default_rng(3)
    world = World("mixed", walls=(Wall((0.0, 0.0), (3.0, 0.4)), Wall((1.0, 2.0), (1.0, 0.8))), boxes=(Box((2.0, 1.5), (0.3, 0.2), 0.4),), circles=(Circle((0.5, 1.5), 0.1),))
    poses = np.column_stack([rng.uniform(-0.3, 3.3, 1000), rng.uniform(-0.3, 2.3, 1000), rng.uniform(-4, 4, 1000)])
    single = np.array([footprint_collides(world, p, BURGER) for p in poses])
    assert 0.1 < single.mean() < 0.9
    np.testing.assert_array_equal(footprints_touch(world, poses, BURGER), single)
    # grown by m, the rectangle holds every point within m of the footprint, and its corners reach m sqrt(2):
    # it touches wherever the clearance (the oracle) is at most m, and nowhere it exceeds m sqrt(2)
    clear = np.array([footprint_clearance_m(world, p, BURGER) for p in poses])
    grown = footprints_touch(world, poses, BURGER, 0.05)
    assert np.all(grown[clear < 0.05 - 1e-9]) and not np.any(grown[clear > 0.05 * math.sqrt(2) + 1e-9])
    assert np.any(grown & (clear > 0.05))  # the corners do reach further
    shrunk = footprints_touch(world, poses, BURGER, -0.02)
    assert not np.any(shrunk & ~single) and np.any(single & ~shrunk)  # shrunk: touching less, never more
    # the batch clearance is the single-pose one, bit for bit, touching poses (0) included
    batch = footprint_clearances_m(world, poses, BURGER)
    np.testing.assert_array_equal(batch.view(np.uint64), clear.view(np.uint64))
    assert np.all((batch == 0.0) == single)


def arc_samples(pose, v, w, end_pose, n=400):
    """Poses along the arc from ``pose`` driving (v, w) for one internal step, up to where ``end_pose`` lies."""
    t = np.linspace(0.0, 1.0, n + 1) * SUBSTEP_S
    x, y, theta = pose
    heading = theta + w * t
    if abs(w * SUBSTEP_S) > 1e-9:  # an arc of radius v / w
        xs, ys = x + v / w * (np.sin(heading) - math.sin(theta)), y - v / w * (np.cos(heading) - math.cos(theta))
    else:
        xs, ys = x + v * t * math.cos(theta), y + v * t * math.sin(theta)
    poses = np.column_stack([xs, ys, heading])
    miss = np.hypot(*(poses[:, :2] - end_pose[:2]).T) + np.abs(np.angle(np.exp(1j * (poses[:, 2] - end_pose[2]))))
    stop = int(np.argmin(miss))  # the robot stopped at a contact, or (stop == n) drove the whole step
    return np.vstack([poses[:stop], end_pose]), float(miss[stop])


@st.composite
def worlds(draw):
    """An arena with random walls, boxes and circles, and a start whose footprint is clear of them."""
    width, height = draw(st.floats(1.0, 5.0)), draw(st.floats(1.0, 5.0))
    coord = lambda top: st.floats(0.0, top)  # noqa: E731
    walls = [Wall((0.0, 0.0), (width, 0.0)), Wall((width, 0.0), (width, height)), Wall((width, height), (0.0, height)), Wall((0.0, height), (0.0, 0.0))]
    for _ in range(draw(st.integers(0, 4))):
        start, end = (draw(coord(width)), draw(coord(height))), (draw(coord(width)), draw(coord(height)))
        if math.dist(start, end) > 1e-3:
            walls.append(Wall(start, end))
    boxes = [Box((draw(coord(width)), draw(coord(height))), (draw(st.floats(0.02, 0.6)), draw(st.floats(0.02, 0.6))), draw(st.floats(-3.1, 3.1))) for _ in range(draw(st.integers(0, 3)))]
    circles = [Circle((draw(coord(width)), draw(coord(height))), draw(st.floats(0.01, 0.3))) for _ in range(draw(st.integers(0, 3)))]
    world = World("random", walls=tuple(walls), boxes=tuple(boxes), circles=tuple(circles))
    for _ in range(50):
        start = np.array([draw(st.floats(0.11, width - 0.11)), draw(st.floats(0.11, height - 0.11)), draw(st.floats(-3.1, 3.1))])
        inside_a_box = any(np.all(np.abs(np.linalg.solve(np.array([[math.cos(b.heading_rad), -math.sin(b.heading_rad)], [math.sin(b.heading_rad), math.cos(b.heading_rad)]]), start[:2] - b.center_W)) <= np.array(b.size_m) / 2) for b in boxes)
        if not inside_a_box and footprint_clearance_m(world, start, BURGER) > 0.0:
            return world, start
    return World("open", walls=tuple(walls[:4])), np.array([width / 2, height / 2, 0.0])


commands = st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.integers(1, 25))  # fractions of the limits, steps


@settings(max_examples=30, deadline=None)
@given(world_start=worlds(), plan=st.lists(commands, min_size=1, max_size=4), fast=st.booleans())
def test_no_pose_along_any_arc_overlaps_a_shape(world_start, plan, fast):
    world, start = world_start
    limits = FASTEST if fast else Limits(SPEC_MAX_LINEAR_MPS, SPEC_MAX_ANGULAR_RADPS)
    robot = SimRobot(world, start=start, noise=False, seed=0, limits=limits)
    pose = robot.true_pose()
    for v_fraction, w_fraction, n_steps in plan:
        v, w = robot.drive(v_fraction * limits.max_linear_mps, w_fraction * limits.max_angular_radps)
        for _ in range(n_steps):
            robot.sleep(SUBSTEP_S)
            end = robot.true_pose()
            passed, miss = arc_samples(pose, v, w, end, n=400)
            spacing = (abs(v) + abs(w)) * SUBSTEP_S / 400  # what the end may lie off the nearest sample
            assert miss < spacing + 1e-9, f"the robot left its commanded arc: {pose} -> {end} with ({v}, {w})"
            deep = footprints_touch(world, passed, BURGER, -OVERLAP_M)
            assert not deep.any(), f"pose {passed[deep][0]} overlaps a shape by more than 1 mm (step from {pose}, command ({v}, {w}))"
            assert 0.0 < end[0] < world.walls[1].start_W[0] and 0.0 < end[1] < world.walls[2].start_W[1]  # still in the arena
            pose = end


@pytest.mark.parametrize("v_mps", [0.22, 5.0, 14.7, 20.0, 22.0])
def test_no_speed_tunnels_through_a_wall_and_contact_stays_exact(v_mps):
    """The issue's reproduction: 20 m/s for 1 s once left a 4 m arena at x = 23."""
    wall = World("one wall", walls=(Wall((3.0, 0.0), (3.0, 4.0)),))
    robot = SimRobot(wall, start=(1.0, 2.0, 0.0), noise=False, seed=0, limits=Limits(v_mps, 2.5, beyond_spec=v_mps > 0.22))
    robot.drive(v_mps, 0.0)
    robot.sleep(max(1.0, 2.5 / v_mps))  # far enough to reach the wall 1.96 m ahead
    nose_x = robot.true_pose()[0] + BURGER.footprint[:, 0].max()
    travel_per_step_m = v_mps * SUBSTEP_S
    assert 3.0 - travel_per_step_m * 2.0**-16 - 1e-12 <= nose_x <= 3.0  # at the wall, to 2^-16 of a step
    assert [e.kind for e in robot.pop_events()] == ["collision"]


def test_a_corner_clipped_between_two_step_ends_is_a_contact():
    """A thin post passes between the footprint's positions at the ends of one fast step."""
    post = World("post", circles=(Circle((1.07, 2.0), 0.005),))
    robot = SimRobot(post, start=(1.0, 2.0, 0.0), noise=False, seed=0, limits=Limits(20.0, 2.5, beyond_spec=True))
    # one 10 ms step at 20 m/s moves 0.2 m, more than the footprint's 0.146 m length: it starts short of the post and ends past it
    end_if_free = integrate_pose(robot.true_pose(), 20.0, 0.0, SUBSTEP_S)
    assert not footprint_collides(post, robot.true_pose(), BURGER) and not footprint_collides(post, end_if_free, BURGER)
    robot.drive(20.0, 0.0)
    robot.sleep(SUBSTEP_S)
    assert [e.kind for e in robot.pop_events()] == ["collision"]
    assert robot.true_pose()[0] + 0.041 == pytest.approx(1.07 - 0.005, abs=20.0 * SUBSTEP_S * 2.0**-15)
