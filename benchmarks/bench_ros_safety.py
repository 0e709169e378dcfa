"""Latencies of the ros backend's safety layer against the virtual TurtleBot3, next to their targets.

    python benchmarks/bench_ros_safety.py

Each line: the median of N trials in wall time, the target it should meet, and the ratio.
Everything runs on 127.0.0.1, so network latency is near zero: on Wi-Fi add its round trip.
"""

from __future__ import annotations

import statistics
import time
import warnings

import turtlelab
from turtlelab.sim.server import VirtualTurtleBot

TRIALS = 5


def until(condition, timeout_s=5.0):
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise TimeoutError("condition not met")
        time.sleep(0.001)
    return time.monotonic()


def main() -> None:
    warnings.simplefilter("ignore")
    rows = {"connect (to first sensors)": [], "stop() -> robot stopped": [], "deadman: last drive() -> robot stopped": [],
            "keep-alive: largest gap between re-sends": [], "failed connect -> error (timeout 1 s)": []}
    for _ in range(TRIALS):
        bot = VirtualTurtleBot(world="empty", port=0, seed=1)
        sent = []  # arrival times of /cmd_vel at the robot
        original = bot._on_cmd_vel
        bot._on_cmd_vel = lambda m: (sent.append(time.monotonic()), original(m))
        with bot:
            t0 = time.monotonic()
            robot = turtlelab.connect("ros", port=bot.port)
            rows["connect (to first sensors)"].append(time.monotonic() - t0)

            robot.drive(0.1, 0.0)
            robot.sleep(1.0)
            gaps = [b - a for a, b in zip(sent, sent[1:]) if b > t0]
            rows["keep-alive: largest gap between re-sends"].append(max(gaps[1:]))
            t_stop = time.monotonic()
            robot.stop()
            rows["stop() -> robot stopped"].append(until(lambda: bot.command() == (0.0, 0.0)) - t_stop)

            robot.drive(0.1, 0.0)
            t_last = time.monotonic()
            until(lambda: bot.command() != (0.0, 0.0))
            rows["deadman: last drive() -> robot stopped"].append(until(lambda: bot.command() == (0.0, 0.0)) - t_last)
            robot.close()
        t0 = time.monotonic()
        try:
            turtlelab.connect("ros", port=9, connect_timeout_s=1.0)
        except ConnectionError:
            rows["failed connect -> error (timeout 1 s)"].append(time.monotonic() - t0)
    targets = {"connect (to first sensors)": 5.0, "stop() -> robot stopped": 0.1, "deadman: last drive() -> robot stopped": 0.6,
               "keep-alive: largest gap between re-sends": 0.2, "failed connect -> error (timeout 1 s)": 1.5}
    print(f"{'what':45s} {'median [s]':>11s} {'target [s]':>11s} {'ratio':>7s}")
    for name, values in rows.items():
        median = statistics.median(values)
        print(f"{name:45s} {median:11.3f} {targets[name]:11.3f} {median / targets[name]:7.2f}")


if __name__ == "__main__":
    main()
