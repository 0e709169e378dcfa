"""Run a lab notebook under nbval against a virtual TurtleBot3, as CI runs the labs.

The notebook runs in a fresh kernel (a pytest subprocess) with only the environment switched:
``TURTLELAB_BACKEND=ros`` and ``TURTLELAB_ROS_PORT`` of a virtual robot served by this
process, ``real_time_factor`` times faster than real time (it then publishes /clock, and the
ros backend follows it). ``ground_truth`` lets the lab's guarded judgements read the
simulator's truth over ROS (``TURTLELAB_ROS_GROUND_TRUTH``). ``lidar`` is the virtual robot's
("lds01", the default, or "lds02").
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

from turtlelab.sim.server import VirtualTurtleBot

ROOT = Path(__file__).resolve().parents[2]


def run_notebook_on_ros(
    notebook: Path, world: str, tmp_path: Path, *, profile: str = "humble", real_time_factor: float = 1.0, ground_truth: bool = False,
    connects: bool = True, lidar: str = "lds01",
) -> subprocess.CompletedProcess:
    """Run ``notebook`` under nbval against a virtual robot; with ``connects``, fails unless the kernel really connected to it."""
    with VirtualTurtleBot(world=world, profile=profile, port=0, seed=1, real_time_factor=real_time_factor, lidar=lidar) as bot:
        env = ros_lab_env(bot.port, ground_truth=ground_truth, lidar=lidar)
        most_clients, done = [0], threading.Event()

        def count_clients():
            while not done.wait(0.05):
                most_clients[0] = max(most_clients[0], bot.client_count)

        watcher = threading.Thread(target=count_clients)
        watcher.start()
        try:
            result = subprocess.run(
                nbval_command(notebook),
                cwd=tmp_path,  # a notebook never depends on the working directory
                env=env,
                capture_output=True,
                text=True,
                timeout=400,
            )
        finally:
            done.set()
            watcher.join()
    if connects:
        assert most_clients[0] >= 1, "the notebook never connected to the virtual robot"
    return result


def ros_lab_env(port: int, *, ground_truth: bool, lidar: str, path_first: tuple[str, ...] = ()) -> dict[str, str]:
    """The environment of a lab's kernel on the ros backend, against the virtual robot on 127.0.0.1:``port``.

    ``path_first``: folders put on ``PYTHONPATH`` before the checkout (a benchmark's probe).
    """
    env = dict(os.environ, TURTLELAB_BACKEND="ros", TURTLELAB_ROS_HOST="127.0.0.1", TURTLELAB_ROS_PORT=str(port))
    env["TURTLELAB_ROS_GROUND_TRUTH"] = "1" if ground_truth else "0"
    env["TURTLELAB_LIDAR"] = lidar  # the robot's LiDAR, as a student names it: the scan consumers take its noise model
    # this process serves the robot: a loaded machine that does not run it for half a second
    # freezes its /clock, and with it the simulated robot, which then moves no more than the
    # clock does; the safety layer's 0.5 s default for a silent clock (tested in
    # test_ros_sim_time.py) would stop the lab there, so the labs allow 3 s of wall time
    env["TURTLELAB_ROS_CLOCK_TIMEOUT"] = "3"
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [*path_first, str(ROOT), os.environ.get("PYTHONPATH")]))
    return env


def nbval_command(notebook: Path) -> list[str]:
    """One lab under nbval in a fresh kernel, with no workers of its own (the suite's workers already share the machine)."""
    return [sys.executable, "-m", "pytest", "-q", "-n0", "-p", "no:cacheprovider", "--nbval-lax", "--rootdir", str(ROOT), str(notebook)]


def check_lab(name: str, world: str, tmp_path: Path, **options) -> None:
    notebook = ROOT / "labs" / name
    assert notebook.is_file(), f"{name} is listed but missing from labs/"
    result = run_notebook_on_ros(notebook, world, tmp_path, **options)
    assert result.returncode == 0, failure_report(result)


def failure_report(result: subprocess.CompletedProcess) -> str:
    """What a failed lab run says: its first failed cell's error (the later cells' errors often only
    follow from it: a name the failed cell never defined), then the end of the output."""
    first = result.stdout.find("FAILURES")
    head = result.stdout[first : first + 5000] + "\n[...]\n" if first >= 0 else ""
    return head + result.stdout[-3000:] + result.stderr[-2000:]
