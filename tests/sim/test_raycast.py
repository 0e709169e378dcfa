"""Ray casting against an independent reference: per-ray 2x2 solves and circle geometry."""

import math

import numpy as np
import pytest

from turtlelab.sim import cast_rays
from turtlelab.world import load_world
from turtlelab.world import World
from turtlelab.shapes import Box, Circle, Wall


def reference_distance(origin, angle, segments, circles):
    """One ray at a time: solve [d, -e] [t, u]^T = p - o with numpy.linalg, and circles by projection."""
    o = np.asarray(origin, dtype=float)
    d = np.array([math.cos(angle), math.sin(angle)])
    best = math.inf
    for p, q in segments:
        e = q - p
        matrix = np.column_stack([d, -e])
        if abs(np.linalg.det(matrix)) < 1e-14:
            continue
        t, u = np.linalg.solve(matrix, p - o)
        if t >= 0 and 0 <= u <= 1:
            best = min(best, t)
    for cx, cy, r in circles:
        c = np.array([cx, cy])
        along = float((c - o) @ d)  # foot of the perpendicular from the centre
        miss2 = float((c - o) @ (c - o)) - along**2
        if miss2 > r * r:
            continue
        half_chord = math.sqrt(r * r - miss2)
        for t in sorted((along - half_chord, along + half_chord)):
            if t >= 0:
                best = min(best, t)
                break
    return best


def test_hand_computed_walls_and_circle():
    world = World("hand", walls=(Wall((2.0, -5.0), (2.0, 5.0)),), circles=(Circle((0.0, 3.0), 0.5),))
    angles = np.array([0.0, math.pi / 4, math.pi / 2, math.pi, -math.pi / 2])
    got = cast_rays((0.0, 0.0), angles, world.segments, world.circle_array)
    # forward: the wall at x = 2; 45 deg: 2 / cos 45; up: the circle's near side at y = 2.5
    expected = [2.0, 2.0 * math.sqrt(2.0), 2.5, math.inf, math.inf]
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


def test_inside_a_box_sees_its_walls():
    box = Box((0.0, 0.0), (2.0, 1.0))
    got = cast_rays((0.0, 0.0), np.array([0.0, math.pi / 2, math.pi]), box.segments(), np.zeros((0, 3)))
    np.testing.assert_allclose(got, [1.0, 0.5, 1.0], atol=1e-12)


def test_tangent_and_grazing_rays():
    circle = np.array([[1.0, 1.0, 1.0]])  # touches the x axis at (1, 0)
    got = cast_rays((0.0, 0.0), np.array([0.0]), np.zeros((0, 2, 2)), circle)
    assert got[0] == pytest.approx(1.0, abs=1e-9)
    # a ray through a segment's end point hits it
    segment = np.array([[[1.0, 0.0], [1.0, 1.0]]])
    assert cast_rays((0.0, 0.0), np.array([math.pi / 4]), segment, np.zeros((0, 3)))[0] == pytest.approx(math.sqrt(2))


def test_from_inside_a_circle_the_far_side():
    got = cast_rays((0.2, 0.0), np.array([0.0, math.pi]), np.zeros((0, 2, 2)), np.array([[0.0, 0.0, 1.0]]))
    np.testing.assert_allclose(got, [0.8, 1.2], atol=1e-12)


@pytest.mark.parametrize("world_name", ["parking", "square", "empty"])
def test_random_poses_match_the_reference(world_name):
    world = load_world(world_name)
    rng = np.random.default_rng(7)
    xmin, ymin, xmax, ymax = world.bounds
    angles = np.linspace(-math.pi, math.pi, 73)
    for _ in range(15):
        origin = rng.uniform((xmin, ymin), (xmax, ymax))
        got = cast_rays(origin, angles, world.segments, world.circle_array)
        expected = [reference_distance(origin, a, world.segments, world.circle_array) for a in angles]
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
