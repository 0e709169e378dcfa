"""Each lab over ROS (the virtual TurtleBot3 in simulated time) against the same lab on the simulator backend.

    python benchmarks/bench_labs_ros.py                 # every lab on every profile, as CI runs it (tests/robot/ros_lab_table.py)
    python benchmarks/bench_labs_ros.py 03 06 --rounds 2
    python benchmarks/bench_labs_ros.py 06 --profile noetic

Each lab runs as CI runs it: a fresh kernel under nbval (``pytest --nbval-lax``), once with
``TURTLELAB_BACKEND=sim`` and once with ``TURTLELAB_BACKEND=ros`` against a virtual robot
served by this process at the lab's ``real_time_factor``, interleaved round by round. The
table gives wall seconds (median), the CPU seconds of kernel and server together, and the
ratio ros / sim of each, and how many runs passed on each backend (a failing run is said, with
its failed cells, and timed all the same). A lab CI runs on two profiles (ROS 2 and Noetic) has
a row for each, against the same runs on the simulator backend.

The peer is the lab on the simulator backend: the same cells, the same kernel start-up; the
difference is the driving, which over ROS takes the robot's time divided by the rate (plus
what the machine cannot keep up with), where the simulator takes only the computing.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "robot"))  # the lab table the tests run

from ros_lab_table import NOETIC_LABS, ROS2_LABS  # noqa: E402
from ros_labs import nbval_command, ros_lab_env  # noqa: E402
from turtlelab.sim.server import VirtualTurtleBot  # noqa: E402

LABS = sorted([(name, lab) for table in (ROS2_LABS, NOETIC_LABS) for name, lab in table.items()], key=lambda entry: entry[0])  # CI's runs

def cpu_s() -> float:
    """CPU seconds of this process (the server) and its finished children (the kernels)."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def run_lab(name: str, lab, backend: str) -> tuple[float, float, bool]:
    """(wall s, cpu s, passed) of one run of lab ``name`` (as ``lab`` says) under nbval on ``backend``."""
    bot = None
    if backend == "ros":  # the kernel's environment as the tests give it (tests/robot/ros_labs.py)
        bot = VirtualTurtleBot(world=lab.world, profile=lab.profile, port=0, seed=1, real_time_factor=lab.real_time_factor, lidar=lab.lidar).start()
        env = ros_lab_env(bot.port, ground_truth=lab.ground_truth, lidar=lab.lidar)
    else:
        env = dict(os.environ, TURTLELAB_BACKEND="sim", TURTLELAB_LIDAR=lab.lidar)  # the same LiDAR on both backends
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))
    env["TURTLELAB_QUICK"] = "1"
    wall0, cpu0 = time.monotonic(), cpu_s()
    try:
        with tempfile.TemporaryDirectory() as cwd:
            result = subprocess.run(nbval_command(ROOT / "labs" / name), cwd=cwd, env=env, capture_output=True, text=True, timeout=900)
    finally:
        if bot is not None:
            bot.stop()
    wall, cpu = time.monotonic() - wall0, cpu_s() - cpu0
    if result.returncode != 0:  # said, and counted in the table, but the other labs still run
        failed = [line for line in result.stdout.splitlines() if line.startswith(("E ", "FAILED"))]
        print(f"{name} failed on the {backend} backend ({lab.profile}):\n" + "\n".join(failed[-12:]), file=sys.stderr, flush=True)
    return wall, cpu, result.returncode == 0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("labs", nargs="*", help="lab numbers (01 ... 07); default: all")
    parser.add_argument("--profile", choices=("ros2", "noetic"), help="only the ROS 2 or only the Noetic runs")
    parser.add_argument("--rounds", type=int, default=1)
    args = parser.parse_args()
    runs = [
        (name, lab) for name, lab in LABS
        if (not args.labs or name[:2] in args.labs) and (args.profile is None or (lab.profile == "noetic") == (args.profile == "noetic"))
    ]
    names = sorted({name for name, _ in runs})
    sim = {name: [] for name in names}
    ros = {i: [] for i in range(len(runs))}
    for r in range(args.rounds):
        for name in names:
            mine = [i for i, (n, _) in enumerate(runs) if n == name]
            order = ["sim", *mine] if r % 2 == 0 else [*mine, "sim"]
            for what in order:
                if what == "sim":
                    sim[name].append(run_lab(name, runs[mine[0]][1], "sim"))
                    got, label = sim[name][-1], "sim"
                else:
                    ros[what].append(run_lab(name, runs[what][1], "ros"))
                    got, label = ros[what][-1], f"ros ({runs[what][1].profile})"
                print(f"  round {r + 1}: {name} on {label}: {got[0]:.1f} s", file=sys.stderr, flush=True)
    print(f"load average at the end: {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    print(f"{'lab':24s} {'profile':>7s} {'rate':>5s} {'sim wall':>9s} {'ros wall':>9s} {'ratio':>6s} {'sim cpu':>8s} {'ros cpu':>8s} {'ratio':>6s} {'passed sim/ros':>14s}")
    totals = {"sim": [0.0, 0.0], "ros": [0.0, 0.0]}
    for i, (name, lab) in enumerate(runs):
        med = {b: [statistics.median(s[k] for s in samples) for k in (0, 1)] for b, samples in (("sim", sim[name]), ("ros", ros[i]))}
        passed = {"sim": sum(s[2] for s in sim[name]), "ros": sum(s[2] for s in ros[i])}
        for k in (0, 1):
            totals["ros"][k] += med["ros"][k]
            totals["sim"][k] += med["sim"][k]  # the simulator's run counted once per ROS run: the ratio compares like with like
        print(
            f"{name:24s} {lab.profile:>7s} {lab.real_time_factor:5.1f} {med['sim'][0]:9.1f} {med['ros'][0]:9.1f} {med['ros'][0] / med['sim'][0]:6.2f} "
            f"{med['sim'][1]:8.1f} {med['ros'][1]:8.1f} {med['ros'][1] / med['sim'][1]:6.2f} {passed['sim']:>6d}/{passed['ros']}"
        )
    print(
        f"{'all':24s} {'':>7s} {'':>5s} {totals['sim'][0]:9.1f} {totals['ros'][0]:9.1f} {totals['ros'][0] / totals['sim'][0]:6.2f} "
        f"{totals['sim'][1]:8.1f} {totals['ros'][1]:8.1f} {totals['ros'][1] / totals['sim'][1]:6.2f}"
    )


if __name__ == "__main__":
    main()
