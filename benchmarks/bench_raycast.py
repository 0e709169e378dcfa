"""Where the broad phase of ``cast_rays`` pays: dense against broad, world by world, in one run.

    python benchmarks/bench_raycast.py [--rounds 15] [--calls 100] [--beams 360]

The parking world (11 segments and a circle) and copies with more 10 cm boxes strewn over it
(4 segments each), each cast from the same 32 random free poses with ``method="dense"``
(every segment against every ray) and ``method="broad"`` (each segment against the rays in
its arc only), interleaved. Before timing, both methods cast every pose and must agree bit
for bit. The last column says which one ``method="auto"`` takes; ``_BROAD_PHASE_MIN_PAIRS``
in ``turtlelab/sim/raycast.py`` is set from this table.
"""

from __future__ import annotations

import argparse
import itertools
import platform

import numpy as np

import timing
from bench_scan import crowded, free_poses
from turtlelab.frames import robot_to_world
from turtlelab.sim import SimRobot, cast_rays
from turtlelab.world import load_world
from turtlelab.sim import raycast


def bench_world(world, args) -> tuple[int, float, float]:
    """(segment count, dense median [s], broad median [s]) of one scan in ``world``."""
    robot = SimRobot(world, seed=1)
    poses = free_poses(world, robot.spec, 32, seed=7)
    offset = np.asarray(robot.spec.lidar_offset_R, dtype=float)
    beams = robot.lidar.angle_min_rad + 2.0 * np.pi / args.beams * np.arange(args.beams)
    origins = [robot_to_world(offset, p) for p in poses]
    angles = [p[2] + beams for p in poses]
    segments, circles = world.segments, world.circle_array
    for origin, a in zip(origins, angles):
        dense = cast_rays(origin, a, segments, circles, method="dense")
        broad = cast_rays(origin, a, segments, circles, method="broad")
        assert np.array_equal(dense.view(np.uint64), broad.view(np.uint64)), f"{world.name}: the methods differ"

    def cycling(method):
        items = itertools.cycle(range(len(poses)))

        def call():
            i = next(items)
            return cast_rays(origins[i], angles[i], segments, circles, method=method)

        return call

    samples = timing.interleaved({m: cycling(m) for m in ("dense", "broad")}, rounds=args.rounds, calls=args.calls)
    return len(segments), timing.median(samples["dense"]), timing.median(samples["broad"]), min(samples["dense"]), min(samples["broad"])


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=15, help="interleaved samples per case")
    parser.add_argument("--calls", type=int, default=100, help="scans per sample")
    parser.add_argument("--beams", type=int, default=360, help="rays per scan, evenly spaced over a turn")
    parser.add_argument("--boxes", type=int, nargs="+", default=[0, 1, 2, 3, 5, 10, 20, 40], help="boxes added to the parking world")
    args = parser.parse_args(argv)
    parking = load_world("parking")
    print(f"one {args.beams}-ray cast, {args.rounds} interleaved samples x {args.calls} casts; "
          f"{platform.python_version()}, numpy {np.__version__}")
    print(f"{'segments':>8} {'dense':>10} {'best':>8} {'broad':>10} {'best':>8} {'dense/broad':>12}   auto takes")
    for n_boxes in args.boxes:
        world = crowded(parking, n_boxes, seed=3) if n_boxes else parking
        n_segments, dense_s, broad_s, dense_best, broad_best = bench_world(world, args)
        auto = "broad" if n_segments * args.beams >= raycast._BROAD_PHASE_MIN_PAIRS else "dense"
        print(f"{n_segments:>8} {dense_s * 1e3:>7.3f} ms {dense_best * 1e3:>5.3f} ms {broad_s * 1e3:>7.3f} ms "
              f"{broad_best * 1e3:>5.3f} ms {dense_s / broad_s:>11.2f}x   {auto}")


if __name__ == "__main__":
    main()
