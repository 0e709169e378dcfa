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


def run_demo(scenario: str, out: str | Path, *, seed: int | None = 0, gif: str | Path | None = None, bag: str | Path | None = None) -> str:
    """Run ``scenario`` in the simulator, save its figure to ``out`` (a GIF to ``gif``, the run as a ROS bag to ``bag``); returns a summary.

    ``bag``: a .mcap file (rosbag2, ROS 2) or a .bag file (rosbag1, Noetic); see :mod:`turtlelab.bag`.
    """
    from .plotting import draw_move_to, draw_square, new_figure
    from .scenarios import simulate_move_to, simulate_square
    from .trajectory import format_results

    if scenario not in SCENARIOS:
        raise unknown_name_error("scenario", scenario, SCENARIOS)
    out = Path(out)
    if out.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise ConfigError(f"out must end in .png, .pdf or .svg, got {str(out)!r}")
    if scenario == "move_to":
        trace = simulate_move_to(seed=seed)
        figure = new_figure((10.0, 4.2))
        draw_move_to(trace, figure)
        arrived = trace.events_of("arrived")
        truth_error = float(np.hypot(*(trace.truth[-1, :2] - trace.goal_W)))
        summary = (
            f"move_to {trace.goal_W.tolist()}: {'arrived' if arrived else 'did not arrive'} after {trace.duration_s:.1f} s, "
            f"{1000 * truth_error:.1f} mm from the goal (ground truth)"
        )
    else:
        trace, results = simulate_square(seed=seed)
        figure = new_figure((11.0, 5.0))
        draw_square(trace, results, figure)
        summary = f"square: {trace.duration_s:.1f} s, final odometry drift {1000 * trace.drift_m()[-1]:.1f} mm\n" + format_results(results)
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=110)
    summary += f"\nwrote {out}"
    if bag is not None:
        from .bag import save_bag

        summary += f"\nwrote {save_bag(trace, bag)} ({len(trace)} steps)"
    if gif is not None:
        if scenario == "move_to":
            write_path_gif(trace, gif, title="move_to: turn, then drive to the goal")
        else:
            write_path_gif(trace, gif, title="square: 1 m, stop and scan at each corner", goals_W=[r.goal_W for r in results])
        summary += f"\nwrote {gif}"
    return summary


def write_path_gif(trace, path: str | Path, *, frames: int = _GIF_FRAMES, fps: int = 10, title: str = "", goals_W=None) -> None:
    """An animated GIF of the run's ground-truth (else odometry) path, ``frames`` frames long.

    Each frame shows the room, the goals (``goals_W``, (n, 2); default the trace's ``goal_W``
    when it has one), the path so far, the robot, the time, and ``title`` above.
    """
    try:
        import PIL  # noqa: F401
    except ImportError:  # pragma: no cover - pillow ships with matplotlib
        raise MissingExtraError("pillow", "labs", "writing a GIF") from None
    from matplotlib.animation import FuncAnimation, PillowWriter

    from .plotting import new_axes, new_figure, plot_robot, plot_world

    known = np.isfinite(trace.truth).all()
    path_xy = trace.truth if known else trace.odometry
    if goals_W is None:
        goal_W = trace.goal_W
        goals_W = [] if goal_W is None else [goal_W]
    figure = new_figure((4.4, 4.8), dpi=80)
    ax = figure.add_subplot()
    if trace.world is not None:
        plot_world(trace.world, ax, show_goals=False)
    else:
        new_axes(ax)
    goals_W = np.asarray(goals_W, dtype=float).reshape(-1, 2)
    for k, goal in enumerate(goals_W):
        ax.plot(*goal, "*", ms=13, color="tab:green", label=("goal" if len(goals_W) == 1 else "waypoints") if k == 0 else None)
    (line,) = ax.plot([], [], color="tab:blue", label="ground truth" if known else "odometry")
    clock = ax.text(0.03, 0.97, "", transform=ax.transAxes, va="top", ha="left", bbox={"fc": "white", "ec": "0.7", "alpha": 0.9})
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncols=2, fontsize="small", frameon=False)
    ax.set_title(title, fontsize="medium")
    marks = np.unique(np.linspace(1, len(path_xy), frames).astype(int))
    robot_patches: list = []

    def frame(k):
        for patch in robot_patches:
            patch.remove()
        robot_patches.clear()
        line.set_data(path_xy[:k, 0], path_xy[:k, 1])
        clock.set_text(f"t = {trace.t_s[k - 1]:5.1f} s")
        before = set(ax.patches)
        plot_robot(path_xy[k - 1], ax)
        robot_patches.extend(p for p in ax.patches if p not in before)
        return (line, clock)

    FuncAnimation(figure, frame, frames=marks, blit=False).save(str(path), writer=PillowWriter(fps=fps))
