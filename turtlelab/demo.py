"""``turtlelab demo move_to|square``: run a lab scenario in the simulator and write its figure.

The figure is the one the lab draws (``turtlelab.plotting``); an animated GIF of the path
is written too when asked for with ``gif=`` and pillow is installed (matplotlib's PillowWriter).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import ConfigError, MissingExtraError, unknown_name_error

__all__ = ["SCENARIOS", "run_demo"]

SCENARIOS = ("move_to", "square")
_GIF_FRAMES = 40


def run_demo(scenario: str, out: str | Path, *, seed: int | None = 0, gif: str | Path | None = None) -> str:
    """Run ``scenario`` in the simulator, save its figure to ``out`` (and a GIF to ``gif``); returns a summary."""
    from matplotlib.figure import Figure

    from .plotting import draw_move_to, draw_square
    from .scenarios import simulate_move_to, simulate_square
    from .trajectory import format_results

    if scenario not in SCENARIOS:
        raise unknown_name_error("scenario", scenario, SCENARIOS)
    out = Path(out)
    if out.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise ConfigError(f"out must end in .png, .pdf or .svg, got {str(out)!r}")
    if scenario == "move_to":
        trace = simulate_move_to(seed=seed)
        figure = Figure(figsize=(10.0, 4.2), layout="constrained")
        draw_move_to(trace, figure)
        arrived = trace.events_of("arrived")
        truth_error = float(np.hypot(*(trace.truth[-1, :2] - trace.goal_W)))
        summary = (
            f"move_to {trace.goal_W.tolist()}: {'arrived' if arrived else 'did not arrive'} after {trace.duration_s:.1f} s, "
            f"{1000 * truth_error:.1f} mm from the goal (ground truth)"
        )
    else:
        trace, results = simulate_square(seed=seed)
        figure = Figure(figsize=(11.0, 5.0), layout="constrained")
        draw_square(trace, results, figure)
        summary = f"square: {trace.duration_s:.1f} s, final odometry drift {1000 * trace.drift_m()[-1]:.1f} mm\n" + format_results(results)
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=110)
    summary += f"\nwrote {out}"
    if gif is not None:
        write_path_gif(trace, gif)
        summary += f"\nwrote {gif}"
    return summary


def write_path_gif(trace, path: str | Path, *, frames: int = _GIF_FRAMES, fps: int = 10) -> None:
    """An animated GIF of the run's ground-truth (else odometry) path, ``frames`` frames long."""
    try:
        import PIL  # noqa: F401
    except ImportError:  # pragma: no cover - pillow ships with matplotlib
        raise MissingExtraError("pillow", "labs", "writing a GIF") from None
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.figure import Figure

    from .plotting import plot_robot, plot_world

    path_xy = trace.truth if np.isfinite(trace.truth).all() else trace.odometry
    figure = Figure(figsize=(4.0, 4.0), dpi=80)
    ax = figure.add_subplot()
    if trace.world is not None:
        plot_world(trace.world, ax)
    else:
        ax.set_aspect("equal")
    (line,) = ax.plot([], [], color="tab:blue")
    marks = np.unique(np.linspace(1, len(path_xy), frames).astype(int))
    robot_patches: list = []

    def frame(k):
        for patch in robot_patches:
            patch.remove()
        robot_patches.clear()
        line.set_data(path_xy[:k, 0], path_xy[:k, 1])
        before = set(ax.patches)
        plot_robot(path_xy[k - 1], ax)
        robot_patches.extend(p for p in ax.patches if p not in before)
        return (line,)

    FuncAnimation(figure, frame, frames=marks, blit=False).save(str(path), writer=PillowWriter(fps=fps))
