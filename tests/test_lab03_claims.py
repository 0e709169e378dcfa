"""Lab 03's claims hold for what it invites a student to try: its own cells, run with SEED = 0 .. 19,
counter-clockwise and clockwise, with the 0.4 s pause and without one."""

import pytest

from notebook_code import run_lab

pytestmark = pytest.mark.slow  # a lab's cells over many seeds: the suite runs them, the other interpreters skip them

SEEDS = range(20)
VARIANTS = [("left", 0.4), ("right", 0.4), ("left", 0.0)]


@pytest.mark.parametrize(("turn", "pause_s"), VARIANTS, ids=[f"{t}-pause{p}" for t, p in VARIANTS])
@pytest.mark.parametrize("seed", SEEDS)
def test_every_claim_of_lab_03_holds(seed, turn, pause_s):
    lab = run_lab("03_square.ipynb", SEED=seed, TURN=turn, PAUSE_S=pause_s)
    assert lab["follower"].all_reached and not lab["trace"].collided
    # the run drove what the cell says: this direction, this pause
    corners, start = lab["corners"], lab["start"]
    first, second = corners[0] - start[:2], corners[1] - corners[0]
    turned_left = first[0] * second[1] - first[1] * second[0] > 0  # the z of first x second
    assert turned_left == (turn == "left")
    assert lab["follower"].pause_s == pause_s


def test_clockwise_from_the_worlds_own_start_would_leave_the_arena():
    # why the lab starts a clockwise square at corner C: from the start it would cross the wall y = 0
    from turtlelab import load_world
    from turtlelab.trajectory import square_waypoints

    world = load_world("square")
    corners = square_waypoints(1.0, world.start_pose, turn="right")
    assert corners[:, 1].min() < world.bounds[1]
