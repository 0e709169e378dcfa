"""Point-to-segment and point-to-shape distances, against brute force and analytic cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from turtlelab import geometry
from turtlelab.errors import ConfigError
from turtlelab.geometry import distance_to_shapes_m, polyline_distance_m, polyline_segments, segment_distances_m
from turtlelab.mapping import distance_to_world_m
from turtlelab.parking import path_divergence_m
from turtlelab.world import load_world
from turtlelab.footprint import clearance_m


def brute_force_segment_distance(p, a, b, samples: int = 20001) -> float:
    """Oracle: the nearest of many points spread along a -> b (within |b - a| / (2 (samples - 1)))."""
    s = np.linspace(0.0, 1.0, samples)[:, None]
    return float(np.min(np.hypot(*(a + s * (b - a) - p).T)))


def case_segment_distance(p, a, b) -> float:
    """Oracle: the nearer end, or the perpendicular foot when it falls inside the segment."""
    e = b - a
    length = math.hypot(*e)
    ends = min(math.hypot(*(p - a)), math.hypot(*(p - b)))
    if length == 0.0:
        return ends
    along = float(np.dot(p - a, e)) / length
    if 0.0 <= along <= length:
        return abs(float(e[0] * (p - a)[1] - e[1] * (p - a)[0])) / length  # |e x (p - a)| / |e|
    return ends


coordinate = st.floats(-5.0, 5.0, allow_nan=False)
point = st.tuples(coordinate, coordinate).map(np.array)


@settings(max_examples=200, deadline=None)
@given(p=point, a=point, b=point)
def test_segment_distance_matches_the_case_analysis(p, a, b):
    got = segment_distances_m(p, np.array([[a, b]]))
    assert got.shape == (1,)
    assert got[0] == pytest.approx(case_segment_distance(p, a, b), abs=1e-9)


def test_every_point_segment_pair_matches_brute_force():
    rng = np.random.default_rng(7)
    points = rng.uniform(-2.0, 2.0, (40, 2))
    segments = rng.uniform(-2.0, 2.0, (9, 2, 2))
    segments[3, 1] = segments[3, 0]  # a segment of zero length is its point
    got = segment_distances_m(points, segments)
    assert got.shape == (40, 9)
    oracle = np.array([[brute_force_segment_distance(p, a, b) for a, b in segments] for p in points])
    # sampling at 20001 points overestimates by at most half a sample spacing
    spacing = np.hypot(*(segments[:, 1] - segments[:, 0]).T) / 20000
    assert np.all(got <= oracle + 1e-12)
    assert np.all(oracle - got <= 0.5 * spacing + 1e-12)


def test_analytic_cases():
    segments = np.array([[[0.0, 0.0], [2.0, 0.0]], [[3.0, 3.0], [3.0, 3.0]]])
    points = np.array([[1.0, 0.5], [-3.0, 4.0], [2.0, 0.0], [3.0, 4.0]])
    np.testing.assert_allclose(
        segment_distances_m(points, segments),
        [[0.5, math.hypot(2.0, 2.5)], [5.0, math.hypot(6.0, 1.0)], [0.0, math.hypot(1.0, 3.0)], [math.hypot(1.0, 4.0), 1.0]],
    )


def test_points_of_any_leading_shape_keep_it():
    segments = np.array([[[0.0, 0.0], [1.0, 0.0]]])
    grid = np.stack(np.meshgrid(np.linspace(-1, 2, 4), np.linspace(0, 2, 3)), axis=-1)  # (3, 4, 2)
    assert segment_distances_m(grid, segments).shape == (3, 4, 1)
    flat = segment_distances_m(grid.reshape(-1, 2), segments).reshape(3, 4, 1)
    np.testing.assert_array_equal(segment_distances_m(grid, segments), flat)
    assert distance_to_shapes_m(grid, segments).shape == (3, 4)
    assert np.ndim(distance_to_shapes_m((0.5, 1.0), segments)) == 0


def test_circle_rims_from_outside_and_inside():
    circles = np.array([[1.0, 1.0, 0.5], [5.0, 0.0, 1.0]])
    points = np.array([[1.0, 1.0], [1.0, 2.0], [1.3, 1.0], [5.0, 3.0]])
    # centre: r; outside: |p - c| - r; inside: r - |p - c|
    np.testing.assert_allclose(distance_to_shapes_m(points, circles=circles), [0.5, 0.5, 0.2, 2.0])


def test_shapes_take_the_nearest_of_segments_and_circles_and_inf_without_any():
    segments = np.array([[[0.0, -1.0], [0.0, 1.0]]])
    circles = np.array([[3.0, 0.0, 1.0]])
    points = np.array([[1.5, 0.0], [0.5, 0.0], [2.5, 0.0]])
    np.testing.assert_allclose(distance_to_shapes_m(points, segments, circles), [0.5, 0.5, 0.5])
    np.testing.assert_allclose(distance_to_shapes_m(points[:1], segments), [1.5])
    assert np.all(np.isinf(distance_to_shapes_m(points)))
    assert np.all(np.isinf(distance_to_shapes_m(points, np.zeros((0, 2, 2)), np.zeros((0, 3)))))


def test_chunks_give_the_same_distances(monkeypatch):
    world = load_world("parking")
    points = np.random.default_rng(3).uniform(-0.5, 3.5, (500, 2))
    whole = distance_to_shapes_m(points, world.segments, world.circle_array)
    monkeypatch.setattr(geometry, "_PAIRS_PER_CHUNK", 7)  # chunks of fewer points than segments
    np.testing.assert_array_equal(distance_to_shapes_m(points, world.segments, world.circle_array), whole)


def test_polylines_open_and_closed():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert polyline_segments(square).shape == (3, 2, 2)
    closed = polyline_segments(square, closed=True)
    np.testing.assert_array_equal(closed[-1], [[0.0, 1.0], [0.0, 0.0]])
    points = np.array([[0.5, 0.5], [-0.2, 0.5], [0.5, -0.1], [2.0, 2.0]])
    # the open polyline lacks the left edge x = 0
    np.testing.assert_allclose(polyline_distance_m(points, square, closed=True), [0.5, 0.2, 0.1, math.sqrt(2)])
    np.testing.assert_allclose(polyline_distance_m(points, square), [0.5, math.hypot(0.2, 0.5), 0.1, math.sqrt(2)])


def test_the_package_uses_the_one_distance():
    world = load_world("parking")
    rng = np.random.default_rng(11)
    points = rng.uniform(-0.2, 3.2, (60, 2))
    oracle = np.array(
        [
            min(
                min(case_segment_distance(p, a, b) for a, b in world.segments),
                min(abs(math.hypot(*(p - c[:2])) - c[2]) for c in world.circle_array),
            )
            for p in points
        ]
    )
    np.testing.assert_allclose(distance_to_world_m(points, world), oracle, atol=1e-12)
    np.testing.assert_allclose([clearance_m(world, p) for p in points], oracle, atol=1e-12)
    path = np.array([[0.0, 0.0], [1.0, 0.5], [2.0, 0.5]])
    divergence = [min(case_segment_distance(p, a, b) for a, b in zip(path[:-1], path[1:])) for p in points]
    np.testing.assert_allclose(path_divergence_m(path, points), divergence, atol=1e-12)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: segment_distances_m([[0, 0, 0]], [[[0, 0], [1, 0]]]), r"points must be a point \(2,\) or an array \(\.\.\., 2\) of points, got shape \(1, 3\)"),
        (lambda: segment_distances_m(3.0, [[[0, 0], [1, 0]]]), r"points must be a point \(2,\) or an array \(\.\.\., 2\) of points, got shape \(\)"),
        (lambda: segment_distances_m([0, 0], [[0, 0], [1, 0]]), r"segments must be an \(S, 2, 2\) array of \[\[a_x, a_y\], \[b_x, b_y\]\] rows, got shape \(2, 2\)"),
        (lambda: distance_to_shapes_m([0, 0], circles=[[0, 0]]), r"circles must be a \(C, 3\) array of \[c_x, c_y, r\] rows, got shape \(1, 2\)"),
        (lambda: polyline_segments([[0, 0]]), r"vertices must be a \(k, 2\) array of k >= 2 points, got shape \(1, 2\)"),
        (lambda: polyline_distance_m([0, 0], [0, 1, 2]), r"vertices must be a \(k, 2\) array of k >= 2 points, got shape \(3,\)"),
    ],
)
def test_bad_shapes_are_config_errors(call, message):
    with pytest.raises(ConfigError, match=f"^{message}$"):
        call()
