"""Point-to-shape distances: ``turtlelab.geometry`` against the einsum versions it replaced.

Before one function served them, the simulator's clearance, the map quality check and the
parking divergence each had an einsum version of the same formula; the baseline below is
that version (taken from ``turtlelab/mapping/quality.py`` as it was). Two sizes, as the
package uses them: one point against the parking world (the simulator's broad phase asks
this when the robot nears something) and every cell centre of a 2.5 cm map of that world
(``map_quality``). Stops with an error if the two disagree.

    python benchmarks/bench_geometry.py        # ~10 s
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from timing import interleaved, median, report  # noqa: E402

from turtlelab.geometry import distance_to_shapes_m  # noqa: E402
from turtlelab.mapping import OccupancyGrid  # noqa: E402
from turtlelab.world import load_world  # noqa: E402


def einsum_baseline(points_W, segments, circles) -> np.ndarray:
    """The replaced version: an (n, S, 2) difference array, einsum dot products, linalg.norm."""
    points = np.asarray(points_W, dtype=float)
    p = points.reshape(-1, 1, 2)
    nearest = np.full(p.shape[0], np.inf)
    if len(segments):
        a, e = segments[:, 0], segments[:, 1] - segments[:, 0]
        u = np.clip(np.einsum("nsi,si->ns", p - a, e) / np.einsum("si,si->s", e, e), 0.0, 1.0)
        nearest = np.minimum(nearest, np.linalg.norm(p - a - u[..., None] * e, axis=-1).min(axis=1))
    if len(circles):
        rim = np.abs(np.linalg.norm(p - circles[:, :2], axis=-1) - circles[:, 2])
        nearest = np.minimum(nearest, rim.min(axis=1))
    return nearest.reshape(points.shape[:-1])


def clearance_baseline(point_W, segments, circles) -> float:
    """The simulator's replaced one-point version (``turtlelab/sim/collision.py`` as it was, now turtlelab/footprint.py)."""
    best = np.inf
    point = np.asarray(point_W, dtype=float)
    if len(segments):
        a, b = segments[:, 0], segments[:, 1]
        e = b - a
        s = np.clip(np.einsum("ij,ij->i", point - a, e) / np.einsum("ij,ij->i", e, e), 0.0, 1.0)
        best = min(best, float(np.min(np.hypot(*(a + s[:, None] * e - point).T))))
    if len(circles):
        best = min(best, float(np.min(np.abs(np.hypot(*(circles[:, :2] - point).T) - circles[:, 2]))))
    return best


def main() -> None:
    world = load_world("parking")
    segments, circles = world.segments, world.circle_array
    one = np.array([1.2, 0.7])
    cells = OccupancyGrid.covering(world.bounds).cell_centers()
    print(f"parking world: {len(segments)} segments, {len(circles)} circles; map: {cells.shape[0]} x {cells.shape[1]} cells")
    for points in (one, cells):
        ours, theirs = distance_to_shapes_m(points, segments, circles), einsum_baseline(points, segments, circles)
        if not np.allclose(ours, theirs, rtol=0.0, atol=1e-12):
            raise SystemExit(f"the two disagree by up to {np.max(np.abs(ours - theirs)):.3g} m")
    if abs(clearance_baseline(one, segments, circles) - float(distance_to_shapes_m(one, segments, circles))) > 1e-12:
        raise SystemExit("the one-point versions disagree")

    point_cases = {
        "former sim clearance_m, one point": lambda: clearance_baseline(one, segments, circles),
        "einsum baseline, one point": lambda: einsum_baseline(one, segments, circles),
        "turtlelab.geometry, one point": lambda: distance_to_shapes_m(one, segments, circles),
    }
    point_samples = interleaved(point_cases, rounds=15, calls=2000)
    print(report(point_samples, unit="us", scale=1e6, baseline="former sim clearance_m, one point"))

    grid_cases = {
        "einsum baseline, every map cell": lambda: einsum_baseline(cells, segments, circles),
        "turtlelab.geometry, every map cell": lambda: distance_to_shapes_m(cells, segments, circles),
    }
    grid_samples = interleaved(grid_cases, rounds=15, calls=5)
    print(report(grid_samples, unit="ms", scale=1e3, baseline="einsum baseline, every map cell"))
    ratio = median(grid_samples["einsum baseline, every map cell"]) / median(grid_samples["turtlelab.geometry, every map cell"])
    print(f"every map cell: turtlelab.geometry is {ratio:.1f}x as fast as the einsum baseline")


if __name__ == "__main__":
    main()
