"""One 360-beam LiDAR scan in the parking world: turtlelab against ir-sim, in one run.

    python benchmarks/bench_scan.py [--rounds 15] [--calls 200]

Four cases, each cycling through the same 32 random free poses of the parking world:

- turtlelab ``cast_rays``: the exact ray caster alone (360 rays against 11 segments and 1 circle);
- turtlelab ``SimRobot`` scan: what ``robot.scan()`` does on a new revolution (sensor origin,
  casting, range window, datasheet noise and dropouts, the Scan type);
- ir-sim ``cast_rays``: its ray-casting kernel alone on the same beams (the circle is a 64-gon);
- ir-sim ``Lidar2D.step``: what its LiDAR does every step (beam geometry, broad phase, casting).

Then the same again in a crowded copy of the world: 10 more boxes, 51 segments in all.
Before timing, both simulators cast every pose and their noise-free ranges are compared.
Ratios are ir-sim's time over turtlelab's ``SimRobot`` scan (or kernel over kernel).
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import platform

import numpy as np

import irsim_world
import timing
from turtlelab.frames import robot_to_world
from turtlelab.shapes import Box
from turtlelab.sim import SimRobot, cast_rays
from turtlelab.world import load_world
from turtlelab.footprint import footprint_collides


def free_poses(world, spec, n: int, seed: int) -> np.ndarray:
    """(n, 3) poses whose footprint touches nothing, uniform over the world's bounds."""
    rng = np.random.default_rng(seed)
    x_min, y_min, x_max, y_max = world.bounds
    poses = []
    while len(poses) < n:
        pose = np.array([rng.uniform(x_min, x_max), rng.uniform(y_min, y_max), rng.uniform(-np.pi, np.pi)])
        if not footprint_collides(world, pose, spec):
            poses.append(pose)
    return np.array(poses)


def crowded(world, n_boxes: int, seed: int):
    """``world`` with ``n_boxes`` more 10 cm boxes strewn over it (4 segments each), clear of the start."""
    rng = np.random.default_rng(seed)
    x_min, y_min, x_max, y_max = world.bounds
    extra = []
    while len(extra) < n_boxes:
        center = (float(rng.uniform(x_min + 0.1, x_max - 0.1)), float(rng.uniform(y_min + 0.1, y_max - 0.1)))
        heading = float(rng.uniform(-np.pi, np.pi))
        if np.hypot(center[0] - world.start[0], center[1] - world.start[1]) > 0.3:
            extra.append(Box(center, (0.1, 0.1), heading))
    extra = tuple(extra)
    return dataclasses.replace(world, name=f"{world.name}_{n_boxes}_boxes", boxes=world.boxes + extra)


def bench_world(world, args) -> None:
    robot = SimRobot(world, seed=1)  # realistic noise on: the scan a lab gets
    lidar, spec = robot.lidar, robot.spec
    poses = free_poses(world, spec, 32, seed=7)
    offset = np.asarray(spec.lidar_offset_R, dtype=float)
    origins = [robot_to_world(offset, p) for p in poses]
    angles = [p[2] + lidar.beam_angles_rad for p in poses]

    env = irsim_world.make_env(world, poses[0])
    import irsim
    from irsim.lib.algorithm.ray_casting_2d import cast_rays as irsim_cast_rays

    lidar_irsim = env.robot.sensors[0]
    states = [p.reshape(3, 1).copy() for p in poses]

    # --- the same geometry: compare noise-free ranges at every pose ------------------------------
    worst_m, mask_mismatch = 0.0, 0
    irsim_inputs = []
    irsim_angles = irsim_world.irsim_beam_angles_rad(lidar)
    for pose, state, origin in zip(poses, states, origins):
        lidar_irsim.step(state)
        scan = env.get_lidar_scan()
        ours = cast_rays(origin, pose[2] + irsim_angles, world.segments, world.circle_array)
        ours_valid = (ours >= lidar.range_min_m) & (ours <= lidar.range_max_m)
        both = ours_valid & scan["valid"]
        worst_m = max(worst_m, float(np.max(np.abs(ours[both] - scan["ranges"][both]), initial=0.0)))
        mask_mismatch += int(np.sum(ours_valid != scan["valid"]))
        geometry = lidar_irsim._world_geometry(state)
        irsim_inputs.append((geometry, lidar_irsim._get_detected_objects(geometry)))
    print(f"\n== {world.name}: {len(world.segments)} segments + {len(world.circle_array)} circle; ir-sim {irsim.__version__}")
    print(f"same geometry? {len(poses)} poses x {lidar.n_beams} beams, noise off: largest range difference "
          f"{worst_m * 1e3:.3f} mm (ir-sim's circle is a 64-gon), beams valid in one only: {mask_mismatch}")
    assert worst_m < 1e-3, f"the two worlds differ: ranges differ by {worst_m} m"
    assert mask_mismatch <= len(poses), f"the two worlds differ: {mask_mismatch} beams valid in one simulator only"

    # --- timing ------------------------------------------------------------------------------------
    def cycling(make_call):
        items = itertools.cycle(range(len(poses)))
        return lambda: make_call(next(items))

    cases = {
        "turtlelab SimRobot scan (noise on)": cycling(lambda i: robot._cast_scan(poses[i], 0.0)),
        "turtlelab cast_rays (kernel)": cycling(lambda i: cast_rays(origins[i], angles[i], world.segments, world.circle_array)),
        "ir-sim Lidar2D.step": cycling(lambda i: lidar_irsim.step(states[i])),
        "ir-sim cast_rays (kernel)": cycling(lambda i: irsim_cast_rays(*irsim_inputs[i], lidar_irsim.range_max)),
    }
    samples = timing.interleaved(cases, rounds=args.rounds, calls=args.calls)
    print(f"one scan; {args.rounds} interleaved samples x {args.calls} scans; {platform.python_version()}, numpy {np.__version__}")
    print(timing.report(samples, unit="ms", scale=1e3, baseline="turtlelab SimRobot scan (noise on)"))
    med = {k: timing.median(v) for k, v in samples.items()}
    print(f"ratios (ir-sim / turtlelab): sensor {med['ir-sim Lidar2D.step'] / med['turtlelab SimRobot scan (noise on)']:.1f}x, "
          f"kernel {med['ir-sim cast_rays (kernel)'] / med['turtlelab cast_rays (kernel)']:.1f}x")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=15, help="interleaved samples per case")
    parser.add_argument("--calls", type=int, default=200, help="scans per sample")
    parser.add_argument("--boxes", type=int, default=10, help="boxes added for the second, crowded world (0: skip it)")
    args = parser.parse_args(argv)
    parking = load_world("parking")
    bench_world(parking, args)
    if args.boxes:
        bench_world(crowded(parking, args.boxes, seed=3), args)


if __name__ == "__main__":
    main()
