"""The live view's cost in the kernel: one frame by each way of drawing it, and a 10 Hz loop's timing with it.

    python benchmarks/bench_live.py [--rounds N] [--loop-steps N]

1. **One frame, in the kernel**, the same moment of the same run (the square world, a 360-beam
   scan, the last 300 poses) made ready to leave the kernel by each candidate, interleaved
   (``timing.py``), median:

   - *anywidget (ours)*: read the frame (``peek_scan``, the points in both frames), pack it as
     float32 buffers and serialise the message as ipykernel's session does; the page draws it;
   - *matplotlib PNG*: the two panes drawn anew with the package's plotting functions and
     encoded as PNG for an ``ipywidgets.Image`` (what a redraw into an Image or Output costs);
   - *matplotlib blit*: the figure built once, each frame only moves the scan, path and robot
     artists (``set_data``), draws and encodes the PNG;
   - *ipympl*: the same figure in ipympl's canvas: each frame moves the artists and calls
     ``canvas.draw()``, which renders with Agg and encodes the changed pixels as a PNG diff.

2. **A 10 Hz loop on the ros backend** (``turtlelab.run`` driving the virtual TurtleBot3 on
   127.0.0.1 in real time, move_to to a point and back): the loop's period (the time between
   its steps) without a view, with the live view attached and sending, and with a matplotlib
   PNG view that draws each frame in a thread of its own (the GIL is shared). Jitter is the
   period's standard deviation and its 99th percentile above 0.1 s.

The browser's figures (frames per second drawn, key -> /cmd_vel latency) are measured by
``tests/browser/test_live_in_browser.py`` (``pytest -n0 -s -m browser tests/browser/test_live_in_browser.py``),
which prints them.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from timing import interleaved, report  # noqa: E402

import turtlelab  # noqa: E402
from turtlelab.live import LiveView, read_frame  # noqa: E402
from turtlelab.live.view import encode  # noqa: E402


def a_run_in_progress():
    """A simulated robot 30 s into a loop around the square world, and the 300 poses of its path."""
    robot = turtlelab.connect(world="square", seed=0)
    goals = [robot.world.goals[name].position_W for name in "ABCD"]
    path, k = [], 0
    while robot.time() < 30.0:
        step = turtlelab.move_to(goals[k % 4], robot.odometry().pose)
        if step.arrived:
            k += 1
        robot.drive(step.v_mps, step.w_radps)
        robot.sleep(0.1)
        truth = robot.true_pose()
        path.append([robot.time(), *robot.odometry().pose, *truth])
    return robot, path[-300:]


def session_bytes(content, buffers) -> int:
    """Serialise a comm message as ipykernel's session does (JSON frames and the buffers)."""
    from jupyter_client.session import Session

    session = _SESSION.setdefault("s", Session(key=b"bench"))
    msg = session.msg("comm_msg", {"comm_id": "bench", "data": content})
    frames = session.serialize(msg)
    return sum(len(f) for f in frames) + sum(len(b) for b in buffers)


_SESSION: dict = {}


def matplotlib_panes(robot, path):
    """A figure of the two panes (robot frame, world) and the artists a frame moves."""
    from turtlelab.plotting import new_figure, plot_robot, plot_world

    figure = new_figure((8.0, 4.0), layout=None, dpi=80)
    ax_robot, ax_world = figure.subplots(1, 2)
    frame = read_frame(robot)
    (scan_R,) = ax_robot.plot(*frame.scan_R.T, ".", ms=2, color="tab:red")
    plot_robot((0.0, 0.0, 0.0), ax_robot)
    ax_robot.set_xlim(-3.5, 3.5), ax_robot.set_ylim(-3.5, 3.5), ax_robot.set_aspect("equal")
    plot_world(robot.world, ax_world)
    rows = np.asarray(path)
    (odometry,) = ax_world.plot(rows[:, 1], rows[:, 2], color="tab:blue", lw=1)
    (truth,) = ax_world.plot(rows[:, 4], rows[:, 5], color="0.6", lw=1)
    (scan_W,) = ax_world.plot(*frame.scan_W.T, ".", ms=2, color="tab:red")
    return figure, (scan_R, scan_W, odometry, truth)


def move(artists, frame, path):
    scan_R, scan_W, odometry, truth = artists
    rows = np.asarray(path)
    scan_R.set_data(*frame.scan_R.T)
    scan_W.set_data(*frame.scan_W.T)
    odometry.set_data(rows[:, 1], rows[:, 2])
    truth.set_data(rows[:, 4], rows[:, 5])


def frame_cases(robot, path):
    from turtlelab.plotting import new_figure, plot_robot, plot_scan, plot_world

    def ours():
        frame = read_frame(robot)
        content, buffers = encode(frame, path[-3:], [], robot.last_command)
        return session_bytes(content, buffers)

    def png_redraw():
        frame = read_frame(robot)
        figure = new_figure((8.0, 4.0), layout=None, dpi=80)
        ax_robot, ax_world = figure.subplots(1, 2)
        plot_scan(robot.peek_scan(), ax=ax_robot)
        plot_robot((0.0, 0.0, 0.0), ax_robot)
        plot_world(robot.world, ax_world)
        rows = np.asarray(path)
        ax_world.plot(rows[:, 1], rows[:, 2], color="tab:blue")
        ax_world.plot(*frame.scan_W.T, ".", ms=2, color="tab:red")
        plot_robot(frame.odometry_WR, ax_world)
        return session_bytes({"value": "png"}, [figure.png()])

    blit_figure, blit_artists = matplotlib_panes(robot, path)

    def png_blit():
        frame = read_frame(robot)
        move(blit_artists, frame, path)
        return session_bytes({"value": "png"}, [blit_figure.png()])

    from ipympl.backend_nbagg import Canvas, FigureManager

    mpl_figure, mpl_artists = matplotlib_panes(robot, path)
    canvas = Canvas(mpl_figure)
    manager = FigureManager(canvas, 1)
    if canvas not in manager.web_sockets:
        manager.add_web_socket(canvas)
    sent = []
    canvas.send = lambda content=None, buffers=None: sent.append(session_bytes(content or {}, buffers or []))

    def ipympl_draw():
        frame = read_frame(robot)
        move(mpl_artists, frame, path)
        canvas._force_full = False
        canvas.draw()
        return sent[-1] if sent else 0

    return {"anywidget (ours): frame + message": ours, "matplotlib PNG, drawn anew": png_redraw, "matplotlib PNG, artists moved": png_blit, "ipympl canvas.draw()": ipympl_draw}


class PngView:
    """A view that draws each frame as a matplotlib PNG in its own thread (the candidate we did not take)."""

    def __init__(self, robot, path):
        self.robot = robot
        self.figure, self.artists = matplotlib_panes_for_world(robot, path)
        self.frames = 0
        self._due = threading.Event()
        self._stop = False
        self._frame = None
        self._unwatch = robot.watch(self._on_robot)
        self._thread = threading.Thread(target=self._draw_loop, daemon=True)
        self._thread.start()

    def _on_robot(self, kind, value):
        if kind == "step":
            self._frame = read_frame(self.robot)
            self._due.set()

    def _draw_loop(self):
        while not self._stop:
            if self._due.wait(0.1) and self._frame is not None:
                self._due.clear()
                move(self.artists, self._frame, [[0, *self._frame.odometry_WR, np.nan, np.nan, np.nan]])
                self.figure.png()
                self.frames += 1

    def close(self):
        self._stop = True
        self._unwatch()


def matplotlib_panes_for_world(robot, path):
    class WithWorld:  # the virtual robot's world as the map, the ros robot as the source
        def __init__(self, robot, world):
            self._robot, self.world = robot, world

        def __getattr__(self, name):
            return getattr(self._robot, name)

    return matplotlib_panes(WithWorld(robot, turtlelab.load_world("square")), path)


def loop_periods(robot, steps: int) -> np.ndarray:
    """The periods [s] of a 10 Hz run: move_to 0.3 m ahead and back, for ``steps`` steps."""
    start = robot.odometry().pose[:2].copy()
    goals = [start + (0.3, 0.0), start]
    state = {"k": 0}

    def controller(obs):
        step = turtlelab.move_to(goals[state["k"] % 2], obs.pose)
        if step.arrived:
            state["k"] += 1
        return step.v_mps, step.w_radps

    trace = turtlelab.run(robot, controller, dt_s=0.1, max_time_s=steps * 0.1)
    return np.diff(trace.t_s[:-1])


def loop_table(steps: int, rounds: int) -> str:
    """Each case runs ``rounds`` times ``steps`` steps, in a rotating order (a slow spell hits all alike)."""
    from turtlelab.sim.server import VirtualTurtleBot

    names = ("no view", "live view (ours), attached", "matplotlib PNG view, own thread")
    periods = {name: [] for name in names}
    frames = {name: 0 for name in names}
    with VirtualTurtleBot(world="square", profile="humble", port=0, seed=0) as bot:
        # a loaded machine's virtual robot can fall behind: long sensor timeouts, this measures timing, not safety
        robot = turtlelab.connect("ros", port=bot.port, odom_timeout_s=3.0, scan_timeout_s=3.0)
        try:
            for r in range(rounds):
                for name in names[r % 3 :] + names[: r % 3]:
                    view = None
                    if name.startswith("live"):
                        view = LiveView(robot)
                        view.send = lambda content, buffers=None: session_bytes(content, buffers or [])
                        view.attach()
                    elif name.startswith("matplotlib"):
                        view = PngView(robot, [[0.0, *robot.odometry().pose, np.nan, np.nan, np.nan]])
                    periods[name].append(loop_periods(robot, steps))
                    frames[name] += getattr(view, "frames_sent", getattr(view, "frames", 0))
                    if view is not None:
                        view.close()
        finally:
            robot.close()
    header = f"{'10 Hz loop, ros backend':<34} {'period':>11} {'std':>11} {'p99 - 0.1':>11} {'max - 0.1':>11} {'frames':>7}"
    rows = [header]
    for name in names:
        p = np.concatenate(periods[name])
        excess_ms = 1000 * (p - 0.1)
        rows.append(
            f"{name:<34} {1000 * p.mean():8.1f} ms {np.std(excess_ms):8.2f} ms {np.percentile(excess_ms, 99):8.1f} ms"
            f" {excess_ms.max():8.1f} ms {frames[name]:7d}"
        )
    return "\n".join(rows)


def cpu_ms(cases, calls: int) -> dict[str, float]:
    """Median CPU time of this thread [ms] per call of each case (what a frame costs on an idle core)."""
    result = {}
    for name, case in cases.items():
        samples = []
        for _ in range(calls):
            start = time.thread_time()
            case()
            samples.append(time.thread_time() - start)
        result[name] = 1000 * statistics.median(samples)
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=20)
    parser.add_argument("--loop-steps", type=int, default=60, help="steps of the 10 Hz loop per case and round")
    parser.add_argument("--loop-rounds", type=int, default=3)
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")

    robot, path = a_run_in_progress()
    cases = frame_cases(robot, path)
    sizes = {name: case() for name, case in cases.items()}
    samples = interleaved(cases, rounds=args.rounds, warmup=2)
    cpu = cpu_ms(cases, max(5, args.rounds // 2))
    print(f"One frame made ready to leave the kernel (wall time over {args.rounds} interleaved rounds; CPU of the thread):")
    print(report(samples, unit="ms", scale=1000.0, baseline="anywidget (ours): frame + message"))
    ours = cpu["anywidget (ours): frame + message"]
    for name, value in cpu.items():
        print(f"  CPU {name:<40} {value:8.2f} ms  {value / ours:6.1f}x   {sizes[name] / 1000:6.1f} kB on the wire")
    print()
    print(loop_table(args.loop_steps, args.loop_rounds))


if __name__ == "__main__":
    main()
