"""Latency of one slider change on lab 02's tuning panel (re-simulate + redraw), against its parts.

    python benchmarks/bench_slider.py [--repeat N]

Prints the median time of: the closed-loop simulation alone; a full rebuild of the figure
(clear, draw every artist, render the PNG the page shows), which is what a slider change
cost before the panel learnt to move its lines; and one whole slider change as the panel
does it now (set a slider's value: re-simulate, move the lines, render the PNG). The
target for a slider change is 0.1 s, so that tuning feels immediate.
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

    from turtlelab.plotting import draw_move_to
    from turtlelab.scenarios import move_to_panel, simulate_move_to

    with contextlib.redirect_stdout(io.StringIO()):  # headless, the panel's display() prints a repr
        panel = move_to_panel(seed=0)
    trace = panel.result
    k_x_values = [0.5 + 0.05 * (i % 20) for i in range(repeat)]

    def simulate(i):
        simulate_move_to(k_x_values[i], seed=0)

    def rebuild(i):
        panel.figure.clear()
        draw_move_to(trace, panel.figure)
        panel.figure.canvas.draw()
        panel.png()

    def slider_change(i):
        panel.sliders["k_x"].value = k_x_values[i] + (0.025 if panel.sliders["k_x"].value == k_x_values[i] else 0.0)

    with contextlib.redirect_stdout(io.StringIO()):
        sim_s = median_time(simulate, repeat)
        rebuild_s = median_time(rebuild, repeat)
        panel.figure.clear()
        panel._refresh = draw_move_to(trace, panel.figure)
        slider_s = median_time(slider_change, repeat)
    print(f"closed-loop simulation alone        {1000 * sim_s:7.1f} ms  ({len(trace)} control steps)")
    print(f"full rebuild (draw all + PNG)       {1000 * rebuild_s:7.1f} ms")
    print(f"one slider change (sim + move + PNG){1000 * slider_s:7.1f} ms  = {slider_s / rebuild_s:.2f} x full rebuild")
    print(f"  target {1000 * TARGET_S:.0f} ms: {'met' if slider_s < TARGET_S else 'NOT met'} (slider / target = {slider_s / TARGET_S:.2f})")


if __name__ == "__main__":
    main()
