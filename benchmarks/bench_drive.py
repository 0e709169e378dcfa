"""A simulated minute of plain driving: this checkout's simulator against another revision's, same bits.

    python benchmarks/bench_drive.py [--baseline main] [--rounds 9]

What "a simulated minute of plain driving" is here: a student's closed loop as lab 02 drives
it, ``turtlelab.run(robot, controller, dt_s=0.1, max_time_s=60)`` on a ``SimRobot`` in the
parking world with its realistic noise, the controller ``turtlelab.move_to`` on the odometry
pose round bench_minute's loop of waypoints (the box and the circle), and no LiDAR read. So
every one of the 600 control steps computes what any run computes:

- ``run``: odometry read, the controller, ``drive`` (validated, clamped), the trace's row
  (command, sent, wheels, odometry, truth);
- the robot's ``sleep(0.1)``: ten 10 ms steps of exact arcs for the truth (each wheel's
  slip drawn) and for the odometry (along the gyro's heading, its noise drawn), the
  continuous contact test's broad phase (the clearance bound), the LiDAR's revolution
  bookkeeping (a scan is cast only when one is read: here never).

bench_minute / bench_speed add a LiDAR read at 5 Hz to the same loop (300 scans cast, with
noise): the LiDAR's cost, not the driving's.

The other revision is the package at a git revision (default ``main``), imported beside this
checkout's under the name ``turtlelab_baseline`` (``baseline.py``). Before timing, the two
runs must agree bit for bit: every trace row and every event. Then both are timed,
interleaved (wall time, then CPU time); the load average is printed before and after.
"""

from __future__ import annotations

import argparse
import importlib
import os
import platform

import numpy as np

import timing
from baseline import describe, load_baseline
from bench_minute import CONTROL_DT_S, MINUTE_S, WAYPOINTS_W, WaypointLoop
import turtlelab

COLUMNS = ("t_s", "command", "sent", "wheels_mps", "odometry", "truth")


def plain_minute(package, robot):
    """One simulated minute of ``move_to`` round the waypoints through ``package``'s own run(), on odometry alone; the trace."""
    robot.reset(seed=1)
    loop = WaypointLoop(WAYPOINTS_W)
    move_to = importlib.import_module(f"{package.__name__}.control").move_to

    def controller(obs):
        step = move_to(loop.waypoints[loop.index], obs.pose)
        if step.arrived:
            loop.reached += 1
            loop.index = (loop.index + 1) % len(loop.waypoints)
            step = move_to(loop.waypoints[loop.index], obs.pose)
        return step.v_mps, step.w_radps

    trace = importlib.import_module(f"{package.__name__}.run").run(robot, controller, dt_s=CONTROL_DT_S, max_time_s=MINUTE_S)
    assert not trace.collided and abs(trace.duration_s - MINUTE_S) < 1e-6 and loop.reached >= len(WAYPOINTS_W), "the loop was not driven"
    return trace


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} / {five:.2f} / {fifteen:.2f} (1, 5, 15 min) on {os.cpu_count()} CPUs"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="main", help="git revision to compare with (default: main)")
    parser.add_argument("--rounds", type=int, default=9, help="interleaved runs per case")
    args = parser.parse_args(argv)
    base = load_baseline(args.baseline)
    runs = {"this checkout": turtlelab, f"baseline {args.baseline}": base}
    robots = {name: (package, importlib.import_module(f"{package.__name__}.sim").SimRobot("parking", seed=1)) for name, package in runs.items()}
    traces = {name: plain_minute(package, robot) for name, (package, robot) in robots.items()}
    today, before = traces.values()
    for column in COLUMNS:
        a, b = getattr(today, column), getattr(before, column)
        assert a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64)), f"the traces' {column} differ"
    assert [(e.stamp_s, e.kind, repr(e.detail)) for e in today.events] == [(e.stamp_s, e.kind, repr(e.detail)) for e in before.events], "the events differ"
    print(f"baseline: {describe(args.baseline)}")
    print(f"the two runs agree bit for bit: {len(today)} trace rows ({', '.join(COLUMNS)}), {len(today.events)} events")

    cases = {name: (lambda p=package, r=robot: plain_minute(p, r)) for name, (package, robot) in robots.items()}
    print(f"before: {load()}")
    samples = timing.interleaved(cases, rounds=args.rounds, calls=1)
    cpu = timing.interleaved_cpu(cases, rounds=args.rounds)
    print(f"after:  {load()}")
    baseline_name = f"baseline {args.baseline}"
    print(f"\nwall time of one simulated minute of plain driving; {args.rounds} interleaved runs each; {platform.python_version()}, numpy {np.__version__}")
    print(timing.report(samples, unit="s ", scale=1.0, baseline=baseline_name))
    med = {name: timing.median(v) for name, v in samples.items()}
    cpu_med = {name: timing.median(v) for name, v in cpu.items()}
    ours = "this checkout"
    print(f"\nbaseline / this checkout: wall {med[baseline_name] / med[ours]:.2f}x, CPU {cpu_med[baseline_name] / cpu_med[ours]:.2f}x "
          f"(CPU medians {cpu_med[ours]:.3f} s and {cpu_med[baseline_name]:.3f} s)")
    print(f"this checkout: a minute in {med[ours]:.3f} s wall ({MINUTE_S / med[ours]:.0f}x real time), {cpu_med[ours]:.3f} s CPU (target: at most 0.06 s)")


if __name__ == "__main__":
    main()
