"""A minute of simulated closed-loop driving in the parking world: turtlelab against ir-sim.

    python benchmarks/bench_minute.py [--rounds 7]

The same P-controller (``turtlelab.move_to``, the report's lab limits) drives a loop of
waypoints around the box and the circle of the parking world for 60 s of simulated time:
control at 10 Hz, the LiDAR read at 5 Hz (its nearest return is taken, so the scan is
really cast). Cases:

- turtlelab: ``turtlelab.run`` on a ``SimRobot`` with its realistic noise (wheel slip, gyro,
  LiDAR), 10 ms internal steps of exact arcs, collision checks, the recorded trace;
- ir-sim with LiDAR: ``env.step`` at step_time 0.1 s (one Euler step each); ir-sim casts
  every sensor on every step, so its LiDAR runs at 10 Hz, twice the work of ours;
- ir-sim without LiDAR: the same loop with no sensor at all, a lower bound for any ir-sim
  set-up of this task.

Every run must finish the minute without a collision and reach the waypoints it should.
Ratios are each case's median time over turtlelab's.
"""

from __future__ import annotations

import argparse
import platform

import numpy as np

import irsim_world
import timing
from turtlelab.control import move_to
from turtlelab.run import Trace, run
from turtlelab.sim import SimRobot

# a loop around the box at (1.1, 0.22) and short of the circle at (2.05, 0.62), in the world frame [m]
WAYPOINTS_W = [(0.7, 0.45), (1.5, 0.45), (1.75, 1.2), (0.6, 1.2), (0.35, 0.5)]
MINUTE_S = 60.0
CONTROL_DT_S = 0.1
LIDAR_EVERY = 2  # control steps per LiDAR read: 5 Hz


class WaypointLoop:
    """Drive to each waypoint in turn with ``move_to``, round and round; counts arrivals."""

    def __init__(self, waypoints):
        self.waypoints = waypoints
        self.index = 0
        self.reached = 0
        self.nearest_m = np.inf  # nearest LiDAR return seen

    def command(self, pose) -> tuple[float, float]:
        step = move_to(self.waypoints[self.index], pose)
        if step.arrived:
            self.reached += 1
            self.index = (self.index + 1) % len(self.waypoints)
            step = move_to(self.waypoints[self.index], pose)
        return step.v_mps, step.w_radps

    def see(self, ranges_m, valid) -> None:
        if valid.any():
            self.nearest_m = min(self.nearest_m, float(ranges_m[valid].min()))


def simulated_minute(robot: SimRobot, run=run, scans: list | None = None) -> tuple[WaypointLoop, Trace]:
    """The loop for one simulated minute on ``robot`` (reset to seed 1): (the loop, the trace).

    ``run`` is a package's ``turtlelab.run.run`` (bench_speed passes an earlier revision's);
    ``scans``, if given, collects the ranges of every scan read. The task must be done: no
    collision, the whole minute, every waypoint of the loop reached.
    """
    robot.reset(seed=1)
    loop = WaypointLoop(WAYPOINTS_W)

    def controller(obs):
        if round(obs.t_s / CONTROL_DT_S) % LIDAR_EVERY == 0:
            scan = obs.scan
            loop.see(scan.ranges_m, scan.valid)
            if scans is not None:
                scans.append(scan.ranges_m)
        return loop.command(obs.pose)

    trace = run(robot, controller, dt_s=CONTROL_DT_S, max_time_s=MINUTE_S)
    assert not trace.collided, f"turtlelab's robot collided: {trace.events_of('collision')}"
    assert abs(trace.duration_s - MINUTE_S) < 1e-6, trace.duration_s
    assert loop.reached >= len(WAYPOINTS_W), f"turtlelab reached only {loop.reached} waypoints in a minute"
    return loop, trace


def irsim_minute(env, read_lidar: bool) -> WaypointLoop:
    env.reset()
    loop = WaypointLoop(WAYPOINTS_W)
    for k in range(round(MINUTE_S / CONTROL_DT_S)):
        pose = env.get_robot_state()[:3, 0]
        if read_lidar and k % LIDAR_EVERY == 0:
            scan = env.get_lidar_scan()
            loop.see(scan["ranges"], scan["valid"])
        env.step(list(loop.command(pose)))
    assert not env.robot.collision_flag, "ir-sim's robot collided"
    assert abs(env.time - MINUTE_S) < 1e-6, env.time
    return loop


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7, help="interleaved runs per case")
    args = parser.parse_args(argv)

    robot = SimRobot("parking", seed=1)
    env_lidar = irsim_world.make_env(robot.world, robot.world.start_pose, step_time_s=CONTROL_DT_S)
    env_bare = irsim_world.make_env(robot.world, robot.world.start_pose, step_time_s=CONTROL_DT_S, with_lidar=False)
    import irsim

    # one checked run of each: the same task, done
    runs = {
        "turtlelab run() (noise on, 10 ms steps)": simulated_minute(robot)[0],
        "ir-sim with LiDAR (cast every step)": irsim_minute(env_lidar, read_lidar=True),
        "ir-sim without LiDAR": irsim_minute(env_bare, read_lidar=False),
    }
    laps = len(WAYPOINTS_W)
    print(f"ir-sim {irsim.__version__} vs turtlelab: {MINUTE_S:.0f} s simulated, control {1 / CONTROL_DT_S:.0f} Hz, "
          f"LiDAR read at {1 / (CONTROL_DT_S * LIDAR_EVERY):.0f} Hz, loop of {laps} waypoints")
    for name, loop in runs.items():
        print(f"  {name:<42} waypoints reached {loop.reached:2d}, nearest return {loop.nearest_m:.3f} m")
        assert loop.reached >= laps, f"{name}: reached only {loop.reached} waypoints in a minute"

    cases = {
        "turtlelab run() (noise on, 10 ms steps)": lambda: simulated_minute(robot),
        "ir-sim with LiDAR (cast every step)": lambda: irsim_minute(env_lidar, read_lidar=True),
        "ir-sim without LiDAR": lambda: irsim_minute(env_bare, read_lidar=False),
    }
    samples = timing.interleaved(cases, rounds=args.rounds, calls=1)
    print(f"\nwall time of one simulated minute; {args.rounds} interleaved runs each; {platform.python_version()}, numpy {np.__version__}")
    print(timing.report(samples, unit="s ", scale=1.0, baseline="turtlelab run() (noise on, 10 ms steps)"))
    med = {k: timing.median(v) for k, v in samples.items()}
    ours = med["turtlelab run() (noise on, 10 ms steps)"]
    print(f"\nratios (ir-sim / turtlelab): with LiDAR {med['ir-sim with LiDAR (cast every step)'] / ours:.1f}x, "
          f"without LiDAR {med['ir-sim without LiDAR'] / ours:.1f}x; turtlelab simulates {MINUTE_S / ours:.0f}x faster than real time")


if __name__ == "__main__":
    main()
