"""Lab notebooks run unchanged on the ros backend, against the virtual TurtleBot3.

The notebook runs under nbval in a fresh kernel (a pytest subprocess, as CI runs the labs),
with only the environment switched: ``TURTLELAB_BACKEND=ros`` and ``TURTLELAB_ROS_PORT`` of
a virtual robot served by this process. ``ROS_LABS`` lists the labs that must pass so.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

pytest.importorskip("roslibpy", reason="the ros backend needs roslibpy (the ros extra)")
pytest.importorskip("nbval", reason="notebooks run under nbval (the test extra)")
from turtlelab.sim.server import VirtualTurtleBot  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
# lab notebook -> the world the virtual robot serves to it. Lab 02 passes too (about 20 s: it
# drives a real-time run); lab 01 keeps the suite fast.
ROS_LABS = {"01_frames.ipynb": "square"}


def run_notebook_on_ros(notebook: Path, world: str, tmp_path: Path, *, profile: str = "humble", real_time_factor: float = 1.0) -> subprocess.CompletedProcess:
    """Run ``notebook`` under nbval against a virtual robot; fails unless the kernel really connected to it."""
    with VirtualTurtleBot(world=world, profile=profile, port=0, seed=1, real_time_factor=real_time_factor) as bot:
        env = dict(os.environ, TURTLELAB_BACKEND="ros", TURTLELAB_ROS_HOST="127.0.0.1", TURTLELAB_ROS_PORT=str(bot.port))
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))
        most_clients, done = [0], threading.Event()

        def count_clients():
            while not done.wait(0.05):
                most_clients[0] = max(most_clients[0], bot.client_count)

        watcher = threading.Thread(target=count_clients)
        watcher.start()
        try:
            result = subprocess.run(
                [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--nbval-lax", "--rootdir", str(ROOT), str(notebook)],
                cwd=tmp_path,  # a notebook never depends on the working directory
                env=env,
                capture_output=True,
                text=True,
                timeout=240,
            )
        finally:
            done.set()
            watcher.join()
    assert most_clients[0] >= 1, "the notebook never connected to the virtual robot"
    return result


@pytest.mark.parametrize("name, world", ROS_LABS.items())
def test_lab_runs_unchanged_on_the_ros_backend(name, world, tmp_path):
    notebook = ROOT / "labs" / name
    assert notebook.is_file(), f"{name} is listed in ROS_LABS but missing from labs/"
    result = run_notebook_on_ros(notebook, world, tmp_path)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
