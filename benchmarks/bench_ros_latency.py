"""How long after the odometry it answers a lab's command reaches the virtual TurtleBot3, and where the time goes.

    python benchmarks/bench_ros_latency.py                          # labs 06 and 02, as CI runs them (tests/robot/ros_lab_table.py)
    python benchmarks/bench_ros_latency.py 06 --rate 4              # lab 06 at four times real time
    python benchmarks/bench_ros_latency.py 06 --against b8886c7 --rounds 2   # against the package at a revision, taking turns

A lab runs as the ROS lab tests run it (a fresh kernel under nbval, the virtual robot served by
this process). A probe loaded into the kernel (``sitecustomize`` on ``PYTHONPATH``, this
benchmark only) writes, for each command the lab drives, the wall time (``time.monotonic``,
one clock for every process of the machine) it was sent and the header stamp of the odometry
last read; the server writes when it handed each /odom to its clients and when each
/cmd_vel arrived. A command's latency is its arrival minus its odometry's publication, in
wall time and (times the rate) in the robot's time, split into:

* odometry age: the odometry's publication to the controller reading it (the message's way
  to the kernel, then the wait for the loop's next step, ``run``'s sleep on /clock);
* compute: reading it to the command (the controller's step);
* to the robot: the command's way back (the kernel's rosbridge thread, the socket, the server's loop).

The peer, with ``--against REV``: the same lab run by the whole checkout at a git revision
(``git archive``, this script copied in), round by round in turns with this checkout, under
the same load; the medians of both and their ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "robot"))

from ros_lab_table import NOETIC_LABS, ROS2_LABS  # noqa: E402
from ros_labs import nbval_command, ros_lab_env  # noqa: E402
from turtlelab.ros.messages import stamp_seconds  # noqa: E402
from turtlelab.sim.server import VirtualTurtleBot  # noqa: E402

PROBE = textwrap.dedent(
    """
    import os, time, json
    if os.environ.get("LATENCY_PROBE_OUT"):
        from turtlelab.robot import ros_robot
        _out = open(os.environ["LATENCY_PROBE_OUT"] + f".{os.getpid()}", "a", buffering=1)
        _send = ros_robot.RosRobot._send_command
        _read = ros_robot.RosRobot.odometry

        def odometry(self):
            odom = _read(self)
            self._probe_read_wall_s = time.monotonic()
            return odom

        def send_command(self, v_mps, w_radps):
            sent_s = time.monotonic()
            _send(self, v_mps, w_radps)
            stamp = self._odometry_read_stamp
            if stamp is not None and (v_mps, w_radps) != (0.0, 0.0):
                _out.write(json.dumps([sent_s, getattr(self, "_probe_read_wall_s", None), stamp, v_mps, w_radps]) + "\\n")

        ros_robot.RosRobot.odometry = odometry
        ros_robot.RosRobot._send_command = send_command
    """
)


def served(bot: VirtualTurtleBot) -> tuple[dict, list]:
    """Record on ``bot`` (before start) when each /odom left (stamp -> wall s) and each /cmd_vel arrived ((wall s, v, w))."""
    published, arrived = {}, []
    step, on_cmd_vel = bot._step, bot._on_cmd_vel

    def recording_step(dt_s):
        graph = bot._graph
        for topic, message in bot._node.step(dt_s, graph.has_subscribers):
            if topic == "/odom":
                published[round(stamp_seconds(message["header"]["stamp"]), 6)] = time.monotonic()
            graph.publish(topic, message)

    def recording_cmd_vel(message):
        twist = message.get("twist", message)
        arrived.append((time.monotonic(), twist["linear"]["x"], twist["angular"]["z"]))
        on_cmd_vel(message)

    assert step is not None
    bot._step, bot._on_cmd_vel = recording_step, recording_cmd_vel
    return published, arrived


def run_lab(name: str, lab, rate: float) -> dict:
    """The lab under nbval against a recording virtual robot; its commands' latencies [s of wall time]."""
    with tempfile.TemporaryDirectory() as scratch:
        Path(scratch, "sitecustomize.py").write_text(PROBE)
        bot = VirtualTurtleBot(world=lab.world, profile=lab.profile, port=0, seed=1, real_time_factor=rate, lidar=lab.lidar)
        published, arrived = served(bot)
        out = str(Path(scratch, "probe"))
        with bot:
            env = dict(ros_lab_env(bot.port, ground_truth=lab.ground_truth, lidar=lab.lidar, path_first=(scratch,)), LATENCY_PROBE_OUT=out)
            wall0 = time.monotonic()
            result = subprocess.run(nbval_command(ROOT / "labs" / name), cwd=scratch, env=env, capture_output=True, text=True, timeout=900)
            wall = time.monotonic() - wall0
        sent = [json.loads(line) for path in Path(scratch).glob("probe.*") for line in Path(path).read_text().splitlines()]
    arrivals = sorted(arrived)
    rows = []
    for sent_s, read_s, stamp, v, w in sent:
        odom_s = published.get(round(stamp, 6))
        # the first arrival of this very command at or after it was sent (the keeper's repeats come later)
        land_s = next((t for t, av, aw in arrivals if t >= sent_s - 1e-4 and abs(av - v) < 1e-9 and abs(aw - w) < 1e-9), None)
        if odom_s is None or land_s is None or read_s is None:
            continue
        rows.append((land_s - odom_s, read_s - odom_s, sent_s - read_s, land_s - sent_s))
    return {"rows": np.array(rows).reshape(-1, 4), "wall": wall, "passed": result.returncode == 0, "sent": len(sent)}


PARTS = ("latency", "odometry age", "compute", "to the robot")


def print_rows(name: str, profile: str, rate: float, rows: np.ndarray, wall_s: float, passed: bool) -> None:
    for i, part in enumerate(PARTS):
        x = 1000 * rows[:, i]
        if not len(x):
            print(f"{name[:18]:18s} no command matched")
            return
        head = f"{name[:18]:18s} {profile:>7s} {rate:4g} {len(x):5d}" if i == 0 else " " * 37
        print(f"{head} {part:>13s} {np.median(x):7.1f} {np.percentile(x, 90):7.1f} {x.max():7.1f}             {rate * np.median(x):7.1f} {rate * np.percentile(x, 90):7.1f}")
    print(f"{'':37s} wall {wall_s:.1f} s, {'passed' if passed else 'FAILED'}")


def against(revision: str, names: list[str], args) -> None:
    """This checkout and the one at ``revision`` in turns, each lab ``args.rounds`` times; medians and ratios."""
    with tempfile.TemporaryDirectory() as scratch:
        other = Path(scratch, revision)
        other.mkdir()
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", revision], check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(other)], input=archive, check=True)
        shutil.copy(__file__, other / "benchmarks" / Path(__file__).name)
        roots = {"this checkout": ROOT, revision: other}
        for name in names:
            got = {label: [] for label in roots}
            for r in range(args.rounds):
                for label in (list(roots) if r % 2 == 0 else list(roots)[::-1]):
                    command = [sys.executable, str(roots[label] / "benchmarks" / Path(__file__).name), name[:2], "--json"]
                    command += ["--rate", str(args.rate)] if args.rate else []
                    command += ["--noetic"] if args.noetic else []
                    out = subprocess.run(command, cwd=roots[label], check=True, capture_output=True, text=True).stdout
                    got[label].append(json.loads(out.splitlines()[-1]))
                    print(f"  round {r + 1}: {name} with {label}: {got[label][-1]['wall']:.1f} s", file=sys.stderr, flush=True)
            for label, runs in got.items():
                rows = np.concatenate([np.array(run["rows"]).reshape(-1, 4) for run in runs])
                print(f"-- {label} ({len(runs)} runs, {sum(run['passed'] for run in runs)} passed)")
                print_rows(name, runs[0]["profile"], runs[0]["rate"], rows, statistics.median(run["wall"] for run in runs), all(run["passed"] for run in runs))
            medians = {label: np.median(np.concatenate([np.array(run["rows"]).reshape(-1, 4)[:, 0] for run in runs])) for label, runs in got.items()}
            print(f"-- median latency {revision} / this checkout: {medians[revision] / medians['this checkout']:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("labs", nargs="*", default=["06", "02"], help="lab numbers (default: 06 02)")
    parser.add_argument("--rate", type=float, default=None, help="real-time factor (default: the lab table's)")
    parser.add_argument("--noetic", action="store_true", help="the Noetic table")
    parser.add_argument("--against", metavar="REV", help="a git revision to compare with (the whole checkout at it)")
    parser.add_argument("--rounds", type=int, default=1, help="with --against: runs of each")
    parser.add_argument("--json", action="store_true", help=argparse.SUPPRESS)  # one lab, its rows as JSON (what --against reads)
    args = parser.parse_args()
    table = NOETIC_LABS if args.noetic else ROS2_LABS
    names = sorted(n for n in table if n[:2] in args.labs)
    if args.json:
        lab = table[names[0]]
        rate = args.rate or lab.real_time_factor
        got = run_lab(names[0], lab, rate)
        print(json.dumps({"rows": got["rows"].tolist(), "wall": got["wall"], "passed": got["passed"], "profile": lab.profile, "rate": rate}))
        return
    print(f"load average at the start: {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    print(f"{'lab':18s} {'profile':>7s} {'rate':>4s} {'n':>5s} {'part':>13s} {'median':>7s} {'p90':>7s} {'max':>7s}  [ms wall]  {'median':>7s} {'p90':>7s} [ms robot]")
    if args.against:
        against(args.against, names, args)
    else:
        for name in names:
            lab = table[name]
            rate = args.rate or lab.real_time_factor
            got = run_lab(name, lab, rate)
            print_rows(name, lab.profile, rate, got["rows"], got["wall"], got["passed"])
    print(f"load average at the end: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
