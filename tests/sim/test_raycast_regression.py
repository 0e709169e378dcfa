"""The (shape, ray) layout of ``cast_rays`` returns exactly what the first, (ray, shape) one did.

The first implementation is kept here verbatim as the oracle; the comparison is bit for bit
(a seeded simulator run must repeat exactly across the change), on random scenes and on
scenes built to be degenerate: rays through vertices, parallel and collinear with edges,
tangent to circles, from on an edge or inside a circle.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from turtlelab.sim import SimRobot, cast_rays
from turtlelab.sim.raycast import WorldRays
from turtlelab.world import load_world, world_names


def cast_rays_first(origin_W, angles_W, segments, circles):
    """The first implementation of ``cast_rays`` (arrays laid out (ray, shape))."""
    ox, oy = float(origin_W[0]), float(origin_W[1])
    dx = np.cos(angles_W)[:, None]
    dy = np.sin(angles_W)[:, None]
    nearest = np.full(dx.shape[0], np.inf)

    if len(segments):
        px, py = segments[:, 0, 0] - ox, segments[:, 0, 1] - oy
        ex, ey = segments[:, 1, 0] - segments[:, 0, 0], segments[:, 1, 1] - segments[:, 0, 1]
        denom = dx * ey - dy * ex
        t_num = px * ey - py * ex
        u_num = px * dy - py * dx
        with np.errstate(divide="ignore", invalid="ignore"):
            t = t_num / denom
            u = u_num / denom
        hit = (denom != 0.0) & (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
        nearest = np.minimum(nearest, np.where(hit, t, np.inf).min(axis=1))

    if len(circles):
        fx, fy = ox - circles[:, 0], oy - circles[:, 1]
        b = fx * dx + fy * dy
        c = fx * fx + fy * fy - circles[:, 2] ** 2
        disc = b * b - c
        with np.errstate(invalid="ignore"):
            root = np.sqrt(disc)
        t_near, t_far = -b - root, -b + root
        t = np.where(t_near >= 0.0, t_near, t_far)
        hit = (disc >= 0.0) & (t >= 0.0)
        nearest = np.minimum(nearest, np.where(hit, t, np.inf).min(axis=1))

    return nearest


def assert_bitwise_equal(got: np.ndarray, want: np.ndarray) -> None:
    assert got.shape == want.shape and got.dtype == want.dtype == np.float64
    want = want + 0.0  # a ray from on a shape: the oracle's zero has the sign its minimum met first, cast_rays' is +0.0
    same = got.view(np.uint64) == want.view(np.uint64)
    assert same.all(), f"{int((~same).sum())} rays differ, first at {np.flatnonzero(~same)[:5]}: {got[~same][:5]} vs {want[~same][:5]}"


def random_scene(rng, n_segments: int, n_circles: int):
    segments = rng.uniform(-3.0, 3.0, size=(n_segments, 2, 2))
    circles = np.column_stack([rng.uniform(-3.0, 3.0, size=(n_circles, 2)), rng.uniform(0.01, 1.0, n_circles)])
    return segments, circles.reshape(n_circles, 3)


@pytest.mark.parametrize("n_segments, n_circles", [(0, 0), (1, 0), (0, 1), (11, 1), (50, 5), (200, 20)])
def test_random_scenes_match_the_first_implementation(n_segments, n_circles):
    rng = np.random.default_rng(100 * n_segments + n_circles)
    for _ in range(30):
        segments, circles = random_scene(rng, n_segments, n_circles)
        origin = rng.uniform(-3.0, 3.0, size=2)
        angles = rng.uniform(-np.pi, np.pi) + np.linspace(0.0, 2.0 * np.pi, int(rng.integers(1, 400)), endpoint=False)
        assert_bitwise_equal(cast_rays(origin, angles, segments, circles), cast_rays_first(origin, angles, segments, circles))


# Scenes on a coarse grid with rays at multiples of 45 degrees: exact parallels, collinear
# rays, rays through vertices, origins on edges and tangents come up all the time.
grid = st.integers(-4, 4).map(lambda k: 0.5 * k)
point = st.tuples(grid, grid)


@settings(max_examples=300, deadline=None)
@given(
    origin=point,
    segments=st.lists(st.tuples(point, point), max_size=6),
    circles=st.lists(st.tuples(grid, grid, st.sampled_from([0.25, 0.5, 1.0])), max_size=3),
    heading_steps=st.integers(-8, 8),
)
def test_degenerate_grid_scenes_match_the_first_implementation(origin, segments, circles, heading_steps):
    segments = np.array(segments, dtype=float).reshape(-1, 2, 2)
    circles = np.array(circles, dtype=float).reshape(-1, 3)
    angles = heading_steps * math.pi / 4 + np.arange(8) * math.pi / 4
    got = cast_rays(np.array(origin), angles, segments, circles)
    assert_bitwise_equal(got, cast_rays_first(np.array(origin), angles, segments, circles))


def test_rays_through_a_corner_and_from_on_a_wall_behave_as_before():
    square = np.array([[[0, 0], [1, 0]], [[1, 0], [1, 1]], [[1, 1], [0, 1]], [[0, 1], [0, 0]]], dtype=float)
    no_circles = np.zeros((0, 3))
    # from inside: across, exactly through the corner (1, 1), up and back
    angles = np.array([0.0, math.atan2(0.5, 0.75), math.pi / 2, math.pi])
    got = cast_rays((0.25, 0.5), angles, square, no_circles)
    assert_bitwise_equal(got, cast_rays_first((0.25, 0.5), angles, square, no_circles))
    np.testing.assert_allclose(got, [0.75, math.hypot(0.75, 0.5), 0.5, 0.25], rtol=0, atol=1e-12)
    # standing on the left wall, every ray meets it at t = 0 (cos(pi/2) is not exactly 0: the ray up is not collinear)
    got = cast_rays((0.0, 0.5), angles, square, no_circles)
    assert_bitwise_equal(got, cast_rays_first((0.0, 0.5), angles, square, no_circles))
    assert np.all(got == 0.0)


@pytest.mark.parametrize("name", world_names())
def test_shipped_worlds_match(name):
    world = load_world(name)
    rng = np.random.default_rng(5)
    x_min, y_min, x_max, y_max = world.bounds
    beams = np.deg2rad(np.arange(360.0))
    rays = WorldRays(world.segments, world.circle_array)  # the simulator's caster, per world
    for _ in range(50):
        origin = rng.uniform((x_min, y_min), (x_max, y_max))
        angles = rng.uniform(-np.pi, np.pi) + beams
        want = cast_rays_first(origin, angles, world.segments, world.circle_array)
        assert_bitwise_equal(cast_rays(origin, angles, world.segments, world.circle_array), want)
        assert_bitwise_equal(rays(origin, angles), want)


def seeded_scans(world: str) -> list[np.ndarray]:
    robot = SimRobot(world, seed=11)  # noise on: range noise and dropouts drawn per scan
    scans = []
    for v, w in [(0.15, 0.0), (0.1, 1.0), (0.0, -2.0), (0.16, 0.3)]:
        robot.drive(v, w)
        robot.sleep(0.6)
        scans.append(robot.scan().ranges_m.copy())
    return scans


@pytest.mark.parametrize("name", ["parking", "square"])
def test_a_seeded_run_scans_bit_for_bit_as_with_the_first_caster(name, monkeypatch):
    now = seeded_scans(name)
    import turtlelab.sim.robot as sim_robot

    # the robot casts through a WorldRays made for its world: made of the first caster instead
    monkeypatch.setattr(sim_robot, "WorldRays", lambda segments, circles: lambda origin, angles: cast_rays_first(origin, angles, segments, circles))
    before = seeded_scans(name)
    assert any(s.any() for s in now)
    for got, want in zip(now, before, strict=True):
        assert_bitwise_equal(got, want)
