"""Latencies of the ros backend's safety layer against the virtual TurtleBot3, next to their targets.

    python benchmarks/bench_ros_safety.py

Each line: the median of N trials in wall time, the target it should meet, and the ratio.
Everything runs on 127.0.0.1, so network latency is near zero: on Wi-Fi add its round trip.

The signal rows run a client process in a drive loop (humble profile: the robot keeps its
last command for ever) and send it SIGTERM or SIGHUP; they time the signal to the robot's
stop, seen on the robot's side. Their peer is the same client with the signal handlers
left out, as before they existed: how far the robot then drives in the next 3 s.
"""

from __future__ import annotations

import os
import signal
import statistics
import subprocess
import sys
import textwrap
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


DRIVE_LOOP = textwrap.dedent(
    """
    import sys, turtlelab
    if sys.argv[2] == "without handlers":
        import turtlelab.robot.exit_stops as exit_stops
        exit_stops.watch = lambda robot: None
    robot = turtlelab.connect("ros", port=int(sys.argv[1]))
    print("CONNECTED", flush=True)
    while True:
        robot.drive(0.1, 0.0)
        robot.sleep(0.1)
    """
)


def signalled_client(signum: int, handlers: bool) -> tuple[float, float]:
    """(signal -> robot stopped [s] or inf, metres driven in the 3 s after the signal)."""
    with VirtualTurtleBot(world="empty", profile="humble", port=0, seed=1) as bot:
        mode = "with handlers" if handlers else "without handlers"
        with subprocess.Popen([sys.executable, "-c", DRIVE_LOOP, str(bot.port), mode], stdout=subprocess.PIPE, text=True) as client:
            assert client.stdout.readline().strip() == "CONNECTED"
            until(lambda: bot.command() == (0.1, 0.0))
            time.sleep(0.3)
            before = bot.true_pose()
            t_signal = time.monotonic()
            os.kill(client.pid, signum)
            try:
                stopped = until(lambda: bot.command() == (0.0, 0.0), timeout_s=3.0) - t_signal
            except TimeoutError:
                stopped = float("inf")
            client.wait(timeout=10)
            time.sleep(max(0.0, t_signal + 3.0 - time.monotonic()))
            driven = float(((bot.true_pose()[:2] - before[:2]) ** 2).sum() ** 0.5)
        return stopped, driven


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
    signals = {"SIGTERM": signal.SIGTERM, "SIGHUP": signal.SIGHUP}
    driven = {}
    for name, signum in signals.items():
        rows[f"{name} -> robot stopped"] = []
        for _ in range(TRIALS):
            stopped, metres = signalled_client(signum, handlers=True)
            rows[f"{name} -> robot stopped"].append(stopped)
            driven.setdefault(f"{name} with handlers", []).append(metres)
        stopped, metres = signalled_client(signum, handlers=False)
        driven[f"{name} without handlers (as before)"] = [metres]
    targets = {"SIGTERM -> robot stopped": 0.25, "SIGHUP -> robot stopped": 0.25,
               "connect (to first sensors)": 5.0, "stop() -> robot stopped": 0.1, "deadman: last drive() -> robot stopped": 0.6,
               "keep-alive: largest gap between re-sends": 0.2, "failed connect -> error (timeout 1 s)": 1.5}
    print(f"{'what':45s} {'median [s]':>11s} {'target [s]':>11s} {'ratio':>7s}")
    for name, values in rows.items():
        median = statistics.median(values)
        print(f"{name:45s} {median:11.3f} {targets[name]:11.3f} {median / targets[name]:7.2f}")
    print(f"\n{'a client in a drive loop, then the signal':45s} {'driven in the next 3 s [m]':>27s}")
    for name, values in driven.items():
        print(f"{name:45s} {statistics.median(values):27.3f}")


if __name__ == "__main__":
    main()
