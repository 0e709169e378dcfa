"""Latency of one slider change on each lab's tuning panel (labs 02, 04, 05), against a full rebuild.

    python benchmarks/bench_slider.py [--repeat N] [--panels 02,04,05]

For every panel, in the kernel (no browser), the median time of:

- a **full rebuild**: what a change cost when every change built the figure again — run the
  scenario, clear the figure, draw every artist (with its layout engine), render the PNG the
  page shows. For lab 04 that is a whole lap re-simulated and the two plots drawn anew, as
  the lab's panel did before;
- **one slider change** as the panel does it now: set a slider's value, which re-runs what
  the slider changes, moves the artists that changed and draws only those over a cached
  picture of the rest (blitting), then renders the PNG.

The target for a change is 0.1 s in the kernel, so that tuning feels immediate (the browser
adds the PNG's transfer and decoding). Both wall and CPU time are printed: on a shared
machine the wall time includes waiting for a core, the CPU time is what an idle one takes.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import statistics
import time

TARGET_S = 0.1


def median_time(function, repeat: int) -> tuple[float, float]:
    """Median wall time and median CPU time of this process [s] over ``repeat`` calls.

    On a shared machine the wall time includes waiting for a core; the CPU time does not,
    and is what the change costs on an idle machine (everything here runs in one thread).
    """
    walls, cpus = [], []
    for i in range(repeat):
        wall, cpu = time.perf_counter(), time.process_time()
        function(i)
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    return statistics.median(walls), statistics.median(cpus)


def lab02(repeat: int):
    """Lab 02: move_to with K_x, K_theta and both limits; the K_x slider moves."""
    from turtlelab.plotting import draw_move_to
    from turtlelab.scenarios import move_to_panel, simulate_move_to

    panel = move_to_panel(seed=0)
    values = [0.5 + 0.05 * (i % 20) for i in range(repeat)]

    def rebuild(i):
        trace = simulate_move_to(values[i], seed=0)
        panel.figure.clear()
        draw_move_to(trace, panel.figure)
        panel.figure.canvas.draw()
        panel.png()

    def change(i):
        slider = panel.sliders["k_x"]
        slider.value = values[i] + (0.025 if slider.value == values[i] else 0.0)

    return panel, rebuild, change, "K_x"


def lab04(repeat: int):
    """Lab 04: the EKF's Q and R on one lap of the square; the range sigma slider moves."""
    import turtlelab
    from turtlelab import WaypointFollower
    from turtlelab.localisation import Ekf, EkfNoise, LandmarkMap
    from turtlelab.plotting import draw_ekf_tuning, plot_localisation, plot_nees
    from turtlelab.widgets import TuningPanel, log_slider

    room = turtlelab.load_world("square")
    landmarks = LandmarkMap.from_world(room)

    def lap(noise=EkfNoise()):  # as the lab's square_run(simulated(), noise, laps=1)
        ekf = Ekf(room.start_pose, landmarks, noise)
        follower = WaypointFollower([room.goals[name].position_W for name in "ABCD"], labels="ABCD")
        with turtlelab.connect("sim", world="square", seed=3) as robot:
            trace = turtlelab.run(robot, follower, estimator=ekf, max_time_s=follower.max_time_s)
        return trace, ekf

    lap_trace, lap_ekf = lap()
    defaults = EkfNoise()
    panel = TuningPanel(
        lambda range_sigma_m, bearing_sigma_rad: (lap_trace, lap_ekf.rerun(EkfNoise(range_sigma_m=range_sigma_m, bearing_sigma_rad=bearing_sigma_rad))),
        draw_ekf_tuning,
        sliders={
            "range_sigma_m": log_slider(defaults.range_sigma_m, 0.002, 0.2, "R: range σ [m]"),
            "bearing_sigma_rad": log_slider(defaults.bearing_sigma_rad, 0.002, 0.2, "R: bearing σ [rad]"),
        },
        figsize=(11, 4.6),
    )
    values = [0.005 + 0.001 * (i % 20) for i in range(repeat)]

    def rebuild(i):  # the panel before: a new lap on every change, both plots drawn from scratch
        trace, ekf = lap(EkfNoise(range_sigma_m=values[i]))
        panel.figure.clear()
        panel.figure.set_layout_engine("constrained")
        plot_localisation(trace, ekf.history, panel.figure.add_subplot(1, 2, 1))
        plot_nees(trace, ekf.history, panel.figure.add_subplot(1, 2, 2))
        panel.figure.canvas.draw()
        panel.png()

    def change(i):
        slider = panel.sliders["range_sigma_m"]
        slider.value = values[i] * (1.1 if abs(slider.value - values[i]) < 1e-12 else 1.0)

    return panel, rebuild, change, "range σ"


def lab05(repeat: int):
    """Lab 05: the search box's th_x and th_y over a fixed scan; the th_x slider moves."""
    from turtlelab import Circle, SearchBox, Wall, World, scan_offset
    from turtlelab.plotting import draw_offset
    from turtlelab.sim import SimRobot
    from turtlelab.widgets import TuningPanel, slider

    world = World("hand-placed", walls=(Wall((-1.0, -0.45), (1.5, -0.45)),), circles=(Circle((0.25, 0.12), 0.02), Circle((0.40, -0.10), 0.02)))
    scan = SimRobot(world, start=(0.0, 0.0, 0.0), noise=False, seed=0).scan()

    def simulate(th_x, th_y):
        box = SearchBox(th_x, th_y)
        return {"scan": scan, "box": box, "offset": scan_offset(scan, box)}

    panel = TuningPanel(simulate, draw_offset, sliders={"th_x": slider(0.30, 0.05, 0.60, 0.01), "th_y": slider(0.20, 0.05, 0.40, 0.01)}, figsize=(5, 5))
    values = [0.1 + 0.02 * (i % 20) for i in range(repeat)]

    def rebuild(i):
        result = simulate(values[i], 0.2)
        panel.figure.clear()
        panel.figure.set_layout_engine("constrained")
        draw_offset(result, panel.figure)
        panel.figure.canvas.draw()
        panel.png()

    def change(i):
        slider = panel.sliders["th_x"]
        slider.value = round(values[i] + (0.01 if abs(slider.value - values[i]) < 1e-9 else 0.0), 2)

    return panel, rebuild, change, "th_x"


PANELS = {"02": lab02, "04": lab04, "05": lab05}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    parser.add_argument("--panels", default=",".join(PANELS), help="comma-separated labs, from " + ", ".join(PANELS))
    args = parser.parse_args(argv)
    print(f"{'':<20} {'full rebuild [ms]':>19} {'one change [ms]':>17}")
    print(f"{'panel':<10} {'slider':<9} {'wall':>9} {'CPU':>9} {'wall':>8} {'CPU':>8} {'CPU change/rebuild':>19}  target {1000 * TARGET_S:.0f} ms (CPU)")
    for name in args.panels.split(","):
        with contextlib.redirect_stdout(io.StringIO()):  # headless, the panel's display() prints a repr
            panel, rebuild, change, slider = PANELS[name](args.repeat)
            rebuild_s = median_time(rebuild, args.repeat)
            panel.figure.clear()
            panel._refresh, panel._background = None, None
            panel.update()  # the panel as a student gets it: drawn once, then changed
            change_s = median_time(change, args.repeat)
        (rebuild_wall, rebuild_cpu), (change_wall, change_cpu) = rebuild_s, change_s
        verdict = "met" if change_cpu < TARGET_S else "NOT met"
        print(
            f"lab {name:<6} {slider:<9} {1000 * rebuild_wall:9.1f} {1000 * rebuild_cpu:9.1f} {1000 * change_wall:8.1f} {1000 * change_cpu:8.1f}"
            f" {change_cpu / rebuild_cpu:18.2f}x  {verdict}"
        )


if __name__ == "__main__":
    main()
