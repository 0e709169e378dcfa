"""Latency of one slider change on lab 02's tuning panel (re-simulate + redraw), against its parts.

    python benchmarks/bench_slider.py [--repeat N]

Prints the median time of: the closed-loop simulation alone, the redraw alone (clear,
draw, render with Agg), and one whole slider change (set a slider's value, which
re-simulates and redraws, then render). The ratios say where the time goes; the target
for a slider change is 0.1 s, so that tuning feels immediate. Rendering to PNG for the
notebook page comes on top (reported too).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import statistics
import time

TARGET_S = 0.1


def median_time(function, repeat: int) -> float:
    times = []
    for i in range(repeat):
        start = time.perf_counter()
        function(i)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    repeat = parser.parse_args(argv).repeat

    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from turtlelab.figures import draw_move_to
    from turtlelab.scenarios import move_to_panel, simulate_move_to

    with contextlib.redirect_stdout(io.StringIO()):  # headless, the panel's display() prints a repr
        panel = move_to_panel(seed=0)
    FigureCanvasAgg(panel.figure)  # render as the notebook's inline backend does
    panel.figure.canvas.draw()
    trace = panel.result
    k_x_values = [0.5 + 0.05 * (i % 20) for i in range(repeat)]

    def simulate(i):
        simulate_move_to(k_x_values[i], seed=0)

    def redraw(i):
        panel.figure.clear()
        draw_move_to(trace, panel.figure)
        panel.figure.canvas.draw()

    def slider_change(i):
        panel.sliders["k_x"].value = k_x_values[i] + (0.025 if panel.sliders["k_x"].value == k_x_values[i] else 0.0)
        panel.figure.canvas.draw()

    def png(i):
        panel.figure.savefig(io.BytesIO(), format="png")

    with contextlib.redirect_stdout(io.StringIO()):  # headless, the panel's display() prints a repr
        sim_s = median_time(simulate, repeat)
        redraw_s = median_time(redraw, repeat)
        slider_s = median_time(slider_change, repeat)
        png_s = median_time(png, repeat)
    print(f"closed-loop simulation alone  {1000 * sim_s:7.1f} ms  ({len(trace)} control steps)")
    print(f"redraw alone (draw + Agg)     {1000 * redraw_s:7.1f} ms")
    print(f"one slider change             {1000 * slider_s:7.1f} ms  = {slider_s / sim_s:.1f} x simulation, {slider_s / redraw_s:.2f} x redraw")
    print(f"  target {1000 * TARGET_S:.0f} ms: {'met' if slider_s < TARGET_S else 'NOT met'} (slider / target = {slider_s / TARGET_S:.2f})")
    print(f"PNG for the page (extra)      {1000 * png_s:7.1f} ms")


if __name__ == "__main__":
    main()
