"""The teleop panel and the live view in a real front end, driving the virtual TurtleBot3 over rosbridge.

A notebook connects to the virtual TurtleBot3 (``turtlelab.connect("ros")`` on 127.0.0.1) and
shows ``live.teleop(robot)``. The test clicks the panel and holds the up arrow key in headless
Chromium: the virtual robot must drive forward; releasing the key must stop it at once; with a
key held, a page whose scripts freeze (no key-up, no heartbeat) must leave the robot stopped
within the deadman (0.5 s), and so must a page that closes.
The live view must draw new frames while the robot stands and while it drives.

The rates it prints (frames per second seen, key -> /cmd_vel and release -> zero) are the
browser figures of ``benchmarks/README.md``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from jupyter_pages import open_notebook, run_all_cells, wait_until_idle

pytestmark = pytest.mark.browser

NOTEBOOK = "live_check.ipynb"
CELLS = [
    "import turtlelab\nfrom turtlelab import live\n\nrobot = turtlelab.connect()  # the backend and the robot from the environment",
    "live.teleop(robot)",
]


def write_notebook(root: Path) -> None:
    cells = [{"cell_type": "code", "execution_count": None, "id": f"c{i}", "metadata": {}, "outputs": [], "source": s} for i, s in enumerate(CELLS)]
    nb = {"cells": cells, "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"}}, "nbformat": 4, "nbformat_minor": 5}
    (root / NOTEBOOK).write_text(json.dumps(nb, indent=1) + "\n")


def frames_shown(page) -> int:
    return int(page.eval_on_selector(".turtlelab-live-view", "el => Number(el.dataset.frames || 0)"))


def wait_for(condition, timeout_s: float, start: float | None = None, step_s: float = 0.002) -> float | None:
    """Seconds from ``start`` (a ``time.perf_counter()``, default now) until ``condition()`` held, or None."""
    start = time.perf_counter() if start is None else start
    while time.perf_counter() - start < timeout_s:
        if condition():
            return time.perf_counter() - start
        time.sleep(step_s)
    return None


def open_live_notebook(page, server) -> None:
    open_notebook(page, server, NOTEBOOK)
    run_all_cells(page)
    wait_until_idle(page, server, NOTEBOOK)
    page.wait_for_selector(".tl-teleop", timeout=30_000)
    page.wait_for_selector(".turtlelab-live-view canvas", timeout=30_000)


def fps_seen(page, seconds: float) -> float:
    before = frames_shown(page)
    page.wait_for_timeout(seconds * 1000)
    return (frames_shown(page) - before) / seconds


@pytest.fixture
def robot_server(tmp_path, browser):
    from jupyter_pages import jupyter_server
    from turtlelab.sim.server import VirtualTurtleBot

    write_notebook(tmp_path)
    with VirtualTurtleBot(world="square", profile="humble", port=0, seed=1) as bot:
        env = {"TURTLELAB_BACKEND": "ros", "TURTLELAB_ROS_HOST": "127.0.0.1", "TURTLELAB_ROS_PORT": str(bot.port)}
        with jupyter_server("lab", tmp_path, env=env) as server:
            context = browser.new_context(viewport={"width": 1280, "height": 900})
            page = context.new_page()
            try:
                yield bot, server, context, page
            finally:
                context.close()
                server.shut_down_kernels()


def test_keys_drive_the_virtual_robot_and_releasing_or_leaving_stops_it(robot_server):
    bot, server, context, page = robot_server
    open_live_notebook(page, server)
    standing_fps = fps_seen(page, 2.0)
    assert standing_fps >= 5.0, f"the live view drew {standing_fps:.1f} frames/s of a standing robot"

    start = bot.true_pose()
    page.click(".tl-teleop .tl-hint")  # focus the panel, as a student clicks it
    assert bot.command() == (0.0, 0.0)
    pressed = time.perf_counter()  # the key's way: Playwright -> page -> kernel -> rosbridge -> robot
    page.keyboard.down("ArrowUp")
    latency_s = wait_for(lambda: bot.command() != (0.0, 0.0), timeout_s=2.0, start=pressed)
    assert latency_s is not None, "holding the up arrow sent no command to /cmd_vel"
    assert bot.command() == (pytest.approx(0.08), 0.0)  # the v slider's default: half the 0.16 m/s limit
    driving_fps = fps_seen(page, 1.5)
    released = time.perf_counter()
    page.keyboard.up("ArrowUp")
    stop_s = wait_for(lambda: bot.command() == (0.0, 0.0), timeout_s=2.0, start=released)
    assert stop_s is not None and stop_s < 0.5, f"releasing the key stopped the robot after {stop_s} s"
    moved_m = float(bot.true_pose()[0] - start[0])
    assert moved_m > 0.08, f"the robot moved {moved_m:.3f} m forward in about 1.5 s at 0.08 m/s"
    assert driving_fps >= 5.0, f"the live view drew {driving_fps:.1f} frames/s while driving"
    print(f"\nlive view: {standing_fps:.1f} frames/s standing, {driving_fps:.1f} while driving; "
          f"key -> /cmd_vel {1000 * latency_s:.0f} ms, release -> zero {1000 * stop_s:.0f} ms")  # fmt: skip

    # the key held, then the page freezes (its scripts stop: no key-up, no heartbeat): the deadman stops the robot
    page.click(".tl-teleop .tl-hint")
    page.keyboard.down("ArrowRight")
    assert wait_for(lambda: bot.command() != (0.0, 0.0), timeout_s=2.0) is not None
    debugger = context.new_cdp_session(page)
    debugger.send("Debugger.enable")
    frozen = time.perf_counter()
    debugger.send("Debugger.pause")
    deadman_s = wait_for(lambda: bot.command() == (0.0, 0.0), timeout_s=3.0, start=frozen)
    assert deadman_s is not None and 0.4 < deadman_s < 0.5 + 0.7, f"with the page frozen the robot stopped after {deadman_s} s (deadman 0.5 s)"
    debugger.send("Debugger.resume")
    page.keyboard.up("ArrowRight")
    print(f"page frozen with a key held -> zero {1000 * deadman_s:.0f} ms")

    # the key held, then the page goes away without a key-up: it is hidden first, which stops the robot
    page.click(".tl-teleop .tl-hint")
    page.keyboard.down("ArrowLeft")
    assert wait_for(lambda: bot.command() != (0.0, 0.0), timeout_s=2.0) is not None
    closed = time.perf_counter()
    context.close()
    gone_s = wait_for(lambda: bot.command() == (0.0, 0.0), timeout_s=3.0, start=closed)
    assert gone_s is not None and gone_s < 0.5 + 0.7, f"with the page gone the robot stopped after {gone_s} s (deadman 0.5 s)"
    print(f"page closed with a key held -> zero {1000 * gone_s:.0f} ms")
