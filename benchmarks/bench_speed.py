"""The simulator against its own earlier version: bench_minute's simulated minute, same bits.

    python benchmarks/bench_speed.py [--baseline 76db6a1] [--rounds 9]

The baseline is the package at a git revision (default: the last commit before the
simulator's speed work), imported beside today's under the name ``turtlelab_baseline``
(``baseline.py``). Both drive bench_minute's loop: ``turtlelab.move_to`` around the parking
world's box and circle for 60 s of simulated time, control at 10 Hz, the LiDAR read at 5 Hz,
realistic noise, through each version's own ``run`` and ``SimRobot``.

Before timing, the two runs must agree bit for bit: every row of the trace (truth, odometry,
commands) and every scan read. Then both are timed, interleaved; the machine's load average
is printed before and after, as the figures move with it.
"""

from __future__ import annotations

import argparse
import importlib
import os
import platform

import numpy as np

import timing
from baseline import describe, load_baseline
from bench_minute import CONTROL_DT_S, LIDAR_EVERY, MINUTE_S, simulated_minute
import turtlelab

DEFAULT_BASELINE = "76db6a1"  # main before the speed work


def minute(package, robot, scans: list | None = None):
    """bench_minute's simulated minute on ``robot`` through ``package``'s own run(); the trace."""
    return simulated_minute(robot, importlib.import_module(f"{package.__name__}.run").run, scans)[1]


def load() -> str:
    one, five, _ = os.getloadavg()
    return f"load average {one:.2f} (1 min), {five:.2f} (5 min) on {os.cpu_count()} CPUs"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default=DEFAULT_BASELINE, help="git revision to compare with")
    parser.add_argument("--rounds", type=int, default=9, help="interleaved runs per case")
    args = parser.parse_args(argv)
    base = load_baseline(args.baseline)
    robots = {name: (package, importlib.import_module(f"{package.__name__}.sim").SimRobot("parking", seed=1)) for name, package in (("today", turtlelab), ("baseline", base))}
    traces, scans = {}, {}
    for name, (package, robot) in robots.items():
        scans[name] = []
        traces[name] = minute(package, robot, scans[name])
    for column in ("truth", "odometry", "sent", "command"):
        a, b = getattr(traces["today"], column), getattr(traces["baseline"], column)
        assert a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64)), f"the traces' {column} differ"
    assert len(scans["today"]) == len(scans["baseline"]) == round(MINUTE_S / CONTROL_DT_S / LIDAR_EVERY)
    assert all(np.array_equal(a.view(np.uint64), b.view(np.uint64)) for a, b in zip(scans["today"], scans["baseline"])), "scans differ"
    print(f"baseline: {describe(args.baseline)}")
    print(f"the two runs agree bit for bit: {len(traces['today'])} trace rows, {len(scans['today'])} scans")

    cases = {f"SimRobot {name}": (lambda p=package, r=robot: minute(p, r)) for name, (package, robot) in robots.items()}
    print(f"before: {load()}")
    samples = timing.interleaved(cases, rounds=args.rounds, calls=1)
    print(f"after:  {load()}")
    print(f"\nwall time of one simulated minute; {args.rounds} interleaved runs each; {platform.python_version()}, numpy {np.__version__}")
    print(timing.report(samples, unit="s ", scale=1.0, baseline="SimRobot baseline"))
    cpu = timing.interleaved_cpu(cases, rounds=args.rounds)
    med = {name: timing.median(v) for name, v in samples.items()}
    cpu_med = {name: timing.median(v) for name, v in cpu.items()}
    today, before = "SimRobot today", "SimRobot baseline"
    print(f"\nbaseline / today: wall {med[before] / med[today]:.2f}x, CPU {cpu_med[before] / cpu_med[today]:.2f}x "
          f"(CPU medians {cpu_med[today]:.3f} s and {cpu_med[before]:.3f} s)")
    print(f"today: {MINUTE_S / med[today]:.0f}x real time (wall); a minute in {med[today]:.3f} s wall, {cpu_med[today]:.3f} s CPU")


if __name__ == "__main__":
    main()
