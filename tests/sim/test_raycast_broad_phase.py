"""The broad phase of ``cast_rays`` returns exactly what testing every (segment, ray) pair did.

The dense caster as it was before the broad phase is kept here verbatim as the oracle. The
broad phase only leaves out pairs, and intersects the rest with the same formula, so the
comparison is bit for bit: on crowded worlds, on scans in any order and spacing, and on
scenes built to break an angular broad phase: arcs across the +-pi seam and across the end of
the scan, segments through or next to the origin, rays through end points and one ulp beside
them, far-off coordinates, zero-length segments.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import turtlelab.sim.raycast as raycast
from turtlelab.errors import ConfigError
from turtlelab.shapes import Box
from turtlelab.sim import cast_rays
from turtlelab.world import load_world

NO_CIRCLES = np.zeros((0, 3))


def cast_rays_dense(origin_W, angles_W, segments, circles):
    """``cast_rays`` before the broad phase: every (shape, ray) pair in an (S, n) array."""
    ox, oy = float(origin_W[0]), float(origin_W[1])
    angles = np.asarray(angles_W, dtype=float)
    dx, dy = np.cos(angles), np.sin(angles)  # (n,) unit directions d
    nearest = np.full(angles.shape, np.inf)

    with np.errstate(divide="ignore", invalid="ignore"):
        if len(segments):
            q = segments[:, 0] - (ox, oy)  # q = p - o, (S, 2)
            e = segments[:, 1] - segments[:, 0]
            qx, qy, ex, ey = q[:, 0:1], q[:, 1:2], e[:, 0:1], e[:, 1:2]  # (S, 1) columns
            denom = ey * dx - ex * dy  # d x e, (S, n)
            t = (qx * ey - qy * ex) / denom  # t = (q x e) / (d x e)
            u = (qx * dy - qy * dx) / denom  # u = (q x d) / (d x e)
            hit = (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
            nearest = np.where(hit, t, np.inf).min(axis=0)

        if len(circles):
            fx, fy = ox - circles[:, 0:1], oy - circles[:, 1:2]  # f = o - c, (C, 1)
            b = fx * dx + fy * dy  # f . d, (C, n)
            c = fx * fx + fy * fy - circles[:, 2:3] ** 2  # |f|^2 - r^2, (C, 1)
            root = np.sqrt(b * b - c)  # NaN where the ray's line misses the circle
            t_near = -b - root
            t = np.where(t_near >= 0.0, t_near, -b + root)  # from inside a circle, the far root
            nearest = np.minimum(nearest, np.where(t >= 0.0, t, np.inf).min(axis=0))

    return nearest


def assert_same_bits(origin, angles, segments, circles=NO_CIRCLES, method="broad") -> np.ndarray:
    """``cast_rays(..., method=method)`` equals the dense oracle bit for bit; returns it."""
    got = cast_rays(origin, angles, segments, circles, method=method)
    want = cast_rays_dense(origin, angles, segments, circles) + 0.0  # a ray from on a shape: +0.0 (cast_rays' docstring)
    assert got.shape == want.shape and got.dtype == want.dtype == np.float64
    same = got.view(np.uint64) == want.view(np.uint64)
    assert same.all(), f"{int((~same).sum())} rays differ, first at {np.flatnonzero(~same)[:5]}: {got[~same][:5]} vs {want[~same][:5]}"
    return got


def crowded_parking(n_boxes: int, seed: int):
    """The parking world with ``n_boxes`` more 10 cm boxes strewn over it (4 segments each)."""
    world = load_world("parking")
    rng = np.random.default_rng(seed)
    x_min, y_min, x_max, y_max = world.bounds
    extra = tuple(
        Box((float(rng.uniform(x_min + 0.1, x_max - 0.1)), float(rng.uniform(y_min + 0.1, y_max - 0.1))), (0.1, 0.1), float(rng.uniform(-np.pi, np.pi)))
        for _ in range(n_boxes)
    )
    return dataclasses.replace(world, boxes=world.boxes + extra)


BEAMS_RAD = np.deg2rad(np.arange(360.0))  # the LDS-01's 360 beams, 1 degree apart


@pytest.mark.parametrize("n_boxes", [0, 10, 40])
@pytest.mark.parametrize("method", ["auto", "broad"])
def test_scans_of_crowded_worlds_are_the_dense_ones(n_boxes, method):
    world = crowded_parking(n_boxes, seed=n_boxes)
    rng = np.random.default_rng(n_boxes)
    x_min, y_min, x_max, y_max = world.bounds
    for _ in range(40):
        origin = rng.uniform((x_min, y_min), (x_max, y_max))  # inside a box now and then, too
        heading = rng.uniform(-np.pi, np.pi)
        got = assert_same_bits(origin, heading + BEAMS_RAD, world.segments, world.circle_array, method)
        assert np.isfinite(got).all()  # a closed arena: every ray hits something


@pytest.mark.parametrize(
    "make_angles",
    [
        pytest.param(lambda rng: rng.uniform(-10.0, 10.0, 300), id="random, several turns"),
        pytest.param(lambda rng: rng.permutation(np.linspace(-np.pi, np.pi, 181)), id="shuffled, both ends of the seam"),
        pytest.param(lambda rng: np.repeat(rng.uniform(-np.pi, np.pi, 60), 3), id="repeated"),
        pytest.param(lambda rng: np.linspace(-3.0 * np.pi, 3.0 * np.pi, 500), id="ascending, three turns"),
        pytest.param(lambda rng: np.sort(rng.uniform(0.0, 2.0 * np.pi, 200)), id="ascending, uneven"),
        pytest.param(lambda rng: rng.uniform(-np.pi, np.pi) - BEAMS_RAD, id="clockwise scan"),
        pytest.param(lambda rng: rng.uniform(1e4, 1e5) + BEAMS_RAD, id="far from zero"),
        pytest.param(lambda rng: rng.uniform(-np.pi, np.pi, 1), id="one ray"),
        pytest.param(lambda rng: np.zeros(0), id="no ray"),
    ],
)
def test_rays_in_any_order_and_spacing(make_angles):
    world = crowded_parking(10, seed=1)
    rng = np.random.default_rng(3)
    for _ in range(20):
        origin = rng.uniform(world.bounds[:2], world.bounds[2:])
        assert_same_bits(origin, make_angles(rng), world.segments, world.circle_array)


def random_segments(rng, n: int, half_size: float) -> np.ndarray:
    return rng.uniform(-half_size, half_size, size=(n, 2, 2))


@pytest.mark.parametrize("half_size", [0.01, 3.0, 1e4])
def test_random_segment_soups(half_size):
    rng = np.random.default_rng(int(half_size * 100))
    for _ in range(60):
        segments = random_segments(rng, int(rng.integers(1, 80)), half_size)
        origin = rng.uniform(-half_size, half_size, size=2)
        angles = rng.uniform(-np.pi, np.pi) + np.linspace(0.0, 2.0 * np.pi, int(rng.integers(2, 400)), endpoint=False)
        assert_same_bits(origin, angles, segments)


def test_far_off_world_coordinates():
    """The whole world 10 km from the frame's origin: rounding of the coordinates grows."""
    world = crowded_parking(10, seed=2)
    shift = np.array([1.0e4, -7.0e3])
    rng = np.random.default_rng(8)
    for _ in range(20):
        origin = shift + rng.uniform(world.bounds[:2], world.bounds[2:])
        assert_same_bits(origin, rng.uniform(-np.pi, np.pi) + BEAMS_RAD, world.segments + shift)


def test_rays_through_end_points_and_one_ulp_beside_them():
    rng = np.random.default_rng(11)
    for _ in range(30):
        segments = random_segments(rng, 20, 3.0)
        origin = rng.uniform(-3.0, 3.0, size=2)
        to_ends = segments.reshape(-1, 2) - origin
        at_ends = np.arctan2(to_ends[:, 1], to_ends[:, 0])
        angles = np.concatenate([at_ends, np.nextafter(at_ends, np.inf), np.nextafter(at_ends, -np.inf)])
        assert_same_bits(origin, angles, segments)
        assert_same_bits(origin, np.sort(angles), segments)  # the ascending path, too


def test_arcs_across_the_seam_and_across_the_end_of_the_scan():
    """A wall at x = -1 spans the -pi/+pi seam; scans start at every beam, so the scan's own
    first beam falls before, inside and after the wall's arc. The ranges are 1 / |cos theta|."""
    wall = np.array([[[-1.0, -0.5], [-1.0, 0.5]], [[-1.0, 0.5], [-1.0, -0.5]]])  # both directions
    inside = math.atan(0.5)
    for first_deg in range(0, 360, 7):
        angles = np.deg2rad(first_deg + np.arange(360.0) + 0.5)
        got = assert_same_bits((0.0, 0.0), angles, wall)
        off_axis = np.abs(np.angle(np.exp(1j * (angles - np.pi))))  # angle from the -x axis
        expected = np.where(off_axis <= inside, 1.0 / np.abs(np.cos(angles)), np.inf)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("offset_m", [0.0, 1e-300, 1e-15, 1e-9, 1e-6])
def test_segments_through_and_next_to_the_origin(offset_m):
    """A wall through the origin (every ray meets it at t = 0 or runs along it) and walls that
    pass within ``offset_m`` of it: their arcs approach pi and every ray has to be tested."""
    rng = np.random.default_rng(4)
    for _ in range(20):
        origin = rng.uniform(-1.0, 1.0, size=2)
        direction = rng.uniform(-np.pi, np.pi)
        along = np.array([math.cos(direction), math.sin(direction)])
        normal = np.array([-along[1], along[0]])
        a, b = rng.uniform(0.01, 2.0, size=2)
        through = np.array([origin - a * along, origin + b * along]) + offset_m * normal
        radial = np.array([origin + a * along, origin + (a + b) * along]) + offset_m * normal  # pointing at o
        segments = np.concatenate([np.stack([through, radial]), random_segments(rng, 20, 2.0)])
        angles = direction + np.concatenate([BEAMS_RAD, [0.0, np.pi]])  # and rays along the walls
        assert_same_bits(origin, angles, segments)


def test_zero_length_and_repeated_segments():
    rng = np.random.default_rng(6)
    segments = random_segments(rng, 30, 2.0)
    segments[::3, 1] = segments[::3, 0]  # points
    segments = np.concatenate([segments, segments[:10]])
    origin = segments[0, 0]  # standing on one of the points
    assert_same_bits(origin, rng.uniform(-np.pi, np.pi) + BEAMS_RAD, segments)
    assert_same_bits((0.1, -0.2), rng.uniform(-np.pi, np.pi) + BEAMS_RAD, segments)


def test_non_finite_angles_fall_back_to_the_dense_test():
    world = crowded_parking(10, seed=5)
    angles = BEAMS_RAD.copy()
    angles[[3, 100]] = np.nan
    got = assert_same_bits((1.0, 0.8), angles, world.segments, world.circle_array)
    assert np.isinf(got[[3, 100]]).all() and np.isfinite(np.delete(got, [3, 100])).all()


# Scenes on a coarse grid, rays at multiples of 22.5 degrees: exact parallels, rays along edges
# and through vertices, origins on edges and end points, arcs ending exactly at a ray.
grid = st.integers(-4, 4).map(lambda k: 0.5 * k)
point = st.tuples(grid, grid)


@settings(max_examples=300, deadline=None)
@given(
    origin=point,
    segments=st.lists(st.tuples(point, point), min_size=1, max_size=12),
    heading_steps=st.integers(-16, 16),
    n_rays=st.integers(1, 17),
)
def test_degenerate_grid_scenes(origin, segments, heading_steps, n_rays):
    segments = np.array(segments, dtype=float).reshape(-1, 2, 2)
    angles = (heading_steps + np.arange(n_rays)) * math.pi / 8
    assert_same_bits(np.array(origin), angles, segments)
    assert_same_bits(np.array(origin), angles[::-1], segments)


def test_auto_takes_the_broad_phase_for_many_pairs_only(monkeypatch):
    parking, crowded = load_world("parking"), crowded_parking(10, seed=0)
    angles = 0.3 + BEAMS_RAD
    expected = cast_rays_dense((1.0, 0.8), angles, crowded.segments, crowded.circle_array)

    def fail(*args):
        raise AssertionError("the other path was taken")

    with monkeypatch.context() as patch:
        patch.setattr(raycast, "_segments_dense", fail)
        got = cast_rays((1.0, 0.8), angles, crowded.segments, crowded.circle_array)  # 51 segments: broad
    np.testing.assert_array_equal(got, expected)
    with monkeypatch.context() as patch:
        patch.setattr(raycast, "_segments_broad_phase", fail)
        cast_rays((1.0, 0.8), angles, parking.segments, parking.circle_array)  # 11 segments: dense
        cast_rays((1.0, 0.8), angles, crowded.segments, crowded.circle_array, method="dense")


def test_an_unknown_method_is_named_with_the_allowed_ones():
    with pytest.raises(ConfigError, match=r"unknown ray-casting method 'brod'; allowed: 'auto', 'broad', 'dense'. Did you mean 'broad'\?"):
        cast_rays((0.0, 0.0), BEAMS_RAD, load_world("square").segments, NO_CIRCLES, method="brod")
