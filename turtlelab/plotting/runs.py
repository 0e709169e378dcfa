"""Figures of a run: its path, and the labs' move_to run (path, speeds, wheel speeds) and square (Figure 4).

Each ``draw_*`` function fills a matplotlib ``Figure`` it is given (as
:class:`turtlelab.widgets.TuningPanel` expects). ``draw_move_to`` returns a ``refresh(trace)``
that moves its lines to a new run, so a slider change skips building the figure again.
"""

from __future__ import annotations

import math

import numpy as np

from ..spec import LAB_LIMITS
from .world import new_axes, plot_robot, plot_scan, plot_world

__all__ = ["plot_trace", "draw_move_to", "draw_square"]


def plot_trace(trace, ax=None, *, world=None, truth=True, odometry=True, estimate=True):
    """The path of a run: ground truth, odometry and estimate, with collisions marked."""
    world = world if world is not None else trace.world
    ax = plot_world(world, ax) if world is not None else new_axes(ax)
    if truth and np.isfinite(trace.truth).any():
        ax.plot(*trace.truth[:, :2].T, color="tab:blue", label="ground truth")
        plot_robot(trace.truth[-1], ax, color="tab:blue")
    if odometry and len(trace):
        ax.plot(*trace.odometry[:, :2].T, "--", color="tab:orange", label="odometry")
    if estimate and np.isfinite(trace.estimate).any():
        ax.plot(*trace.estimate[:, :2].T, ":", color="tab:purple", label="estimate")
    for event in trace.events_of("collision"):
        ax.plot(*event.detail["pose"][:2], "o", mfc="none", mec="red", ms=12, label="collision")
    ax.legend(loc="best", fontsize="small")
    return ax


def draw_move_to(trace, figure, *, goal_W=None, limits=None):
    """Path (truth and odometry) with the goal; v and w against time; wheel speeds against time.

    Dashed grey lines are the limits, so saturation shows as a flat top. The figure gets
    fixed margins (its layout engine is switched off): a slider redraws on every change, and
    constrained layout would make each redraw several times slower.
    """
    goal_W = goal_W if goal_W is not None else getattr(trace, "goal_W", None)
    limits = limits if limits is not None else getattr(trace, "limits", LAB_LIMITS)
    figure.set_layout_engine("none")
    grid = figure.add_gridspec(2, 2, width_ratios=(1.1, 1.0), left=0.07, right=0.98, bottom=0.11, top=0.93, wspace=0.22, hspace=0.3)
    ax_path = figure.add_subplot(grid[:, 0])
    ax_body = figure.add_subplot(grid[0, 1])
    ax_wheels = figure.add_subplot(grid[1, 1], sharex=ax_body)

    plot_trace(trace, ax_path)
    end_pose_patches = list(ax_path.patches[-2:]) if np.isfinite(trace.truth).any() else []  # footprint, arrow
    if goal_W is not None:
        ax_path.plot(*goal_W, "*", ms=14, color="tab:green", label="goal")
    ax_path.legend(loc="upper right", fontsize="small")  # a fixed place: "best" costs a redraw's worth
    if len(trace):
        plot_robot(trace.truth[0] if np.isfinite(trace.truth[0]).all() else trace.odometry[0], ax_path, color="0.5")
    ax_path.set_title("path", y=1.0)  # a fixed title position skips a costly layout pass

    t = trace.t_s
    ax_body.plot(t, trace.sent[:, 0], color="tab:blue", label="v [m/s]")
    ax_body.plot(t, trace.sent[:, 1], color="tab:orange", label="ω [rad/s]")
    _limit_lines(ax_body, t, (limits.max_linear_mps, limits.max_angular_radps, -limits.max_angular_radps))
    ax_body.set_ylabel("command")
    ax_body.legend(loc="upper right", fontsize="small")
    ax_body.set_title("speeds sent (after clamping)", y=1.0)
    ax_body.tick_params(labelbottom=False)

    ax_wheels.plot(t, trace.wheels_mps[:, 0], color="tab:purple", label="left")
    ax_wheels.plot(t, trace.wheels_mps[:, 1], color="tab:green", label="right")
    _limit_lines(ax_wheels, t, (limits.max_wheel_mps, -limits.max_wheel_mps))
    ax_wheels.set_xlabel("t [s]")
    ax_wheels.set_ylabel("wheel [m/s]")
    ax_wheels.legend(loc="upper right", fontsize="small")
    for ax in (ax_path, ax_body, ax_wheels):
        ax.locator_params(nbins=5)  # fewer ticks, a faster redraw

    path_lines = {line.get_label(): line for line in ax_path.lines}
    v_line, w_line, body_limits = ax_body.lines[:3]
    left_line, right_line, wheel_limits = ax_wheels.lines[:3]
    collision_marks = [line for line in ax_path.lines if line.get_label() == "collision"]
    _set_speed_axes(ax_body, ax_wheels, trace, limits)

    def refresh(new_trace):
        """Move every line to ``new_trace`` (same scenario, other gains or limits).

        Returns the artists that changed, for the panel to draw over a cached background,
        or None when the axes' ranges changed too and the whole figure must be drawn.
        """
        new_limits = getattr(new_trace, "limits", limits)
        t = new_trace.t_s
        path_lines["ground truth"].set_data(*new_trace.truth[:, :2].T)
        path_lines["odometry"].set_data(*new_trace.odometry[:, :2].T)
        for artist in end_pose_patches + collision_marks:  # what marked the last run's end
            artist.remove()
        plot_robot(new_trace.truth[-1], ax_path, color="tab:blue")
        end_pose_patches[:] = ax_path.patches[-2:]
        collision_marks[:] = [
            ax_path.plot(*event.detail["pose"][:2], "o", mfc="none", mec="red", ms=12)[0]
            for event in new_trace.events_of("collision")
        ]
        v_line.set_data(t, new_trace.sent[:, 0])
        w_line.set_data(t, new_trace.sent[:, 1])
        left_line.set_data(t, new_trace.wheels_mps[:, 0])
        right_line.set_data(t, new_trace.wheels_mps[:, 1])
        body_limits.set_data(*_limit_xy(t, (new_limits.max_linear_mps, new_limits.max_angular_radps, -new_limits.max_angular_radps)))
        wheel_limits.set_data(*_limit_xy(t, (new_limits.max_wheel_mps, -new_limits.max_wheel_mps)))
        ranges_changed = _set_speed_axes(ax_body, ax_wheels, new_trace, new_limits)
        if ranges_changed:
            return None
        lines = [path_lines["ground truth"], path_lines["odometry"], v_line, w_line, body_limits, left_line, right_line, wheel_limits]
        return lines + end_pose_patches + collision_marks

    return refresh


def _round_up(value: float, step: float) -> float:
    return step * math.ceil(value / step - 1e-9)


def _set_speed_axes(ax_body, ax_wheels, trace, limits) -> bool:
    """Give the speed plots ranges rounded up to whole steps, so most slider changes keep them.

    Returns True when a range changed.
    """
    duration = _round_up(max(float(trace.t_s[-1]) if len(trace) else 0.0, 1.0), 5.0)
    body = _round_up(max(limits.max_angular_radps, limits.max_linear_mps, float(np.abs(trace.sent).max(initial=0.0))), 0.5)
    wheel = _round_up(max(limits.max_wheel_mps, float(np.abs(trace.wheels_mps).max(initial=0.0))), 0.05)
    wanted = ((0.0, duration), (-1.1 * body, 1.1 * body), (-1.1 * wheel, 1.1 * wheel))
    current = (ax_body.get_xlim(), ax_body.get_ylim(), ax_wheels.get_ylim())
    if np.allclose(wanted, current):
        return False
    ax_body.set_xlim(*wanted[0])  # shared with the wheel plot
    ax_body.set_ylim(*wanted[1])
    ax_wheels.set_ylim(*wanted[2])
    return True


def _limit_xy(t_s, levels) -> tuple[np.ndarray, np.ndarray]:
    """x, y of dashed horizontal lines at ``levels`` over the run, NaN-separated in one artist."""
    t0, t1 = (float(t_s[0]), float(t_s[-1])) if len(t_s) else (0.0, 0.0)
    xs = np.array([[t0, t1, np.nan] for _ in levels]).ravel()
    ys = np.array([[level, level, np.nan] for level in levels]).ravel()
    return xs, ys


def _limit_lines(ax, t_s, levels) -> None:
    """Dashed horizontal lines at ``levels`` over the run, as one artist (cheap to redraw)."""
    ax.plot(*_limit_xy(t_s, levels), color="0.6", ls="--", lw=0.8)


def draw_square(trace, results, figure):
    """Figure 4 of the report: ground truth vs odometry, the corners, and the scan kept at each.

    Each scan is drawn in the world from the pose it was taken at: the ground truth where
    known (the simulator), else the odometry. Right: odometry drift against time.
    """
    grid = figure.add_gridspec(1, 2, width_ratios=(1.4, 1.0))
    ax_path = figure.add_subplot(grid[0, 0])
    ax_drift = figure.add_subplot(grid[0, 1])
    plot_trace(trace, ax_path)
    colours = ["tab:red", "tab:purple", "tab:brown", "tab:olive", "tab:cyan", "tab:pink"]
    for k, kept in enumerate(trace.scans):
        pose = kept.true_pose if kept.true_pose is not None else kept.odometry_pose
        plot_scan(kept.scan, pose, ax_path, color=colours[k % len(colours)], label=f"scan at {kept.label}")
    for r in results:
        ax_path.plot(*r.goal_W, "s", mfc="none", mec="k", ms=8)
        ax_path.annotate(r.label, r.goal_W, textcoords="offset points", xytext=(6, -12))
    ax_path.legend(loc="center", fontsize="x-small")
    ax_path.set_title("ground truth vs odometry")

    drift_mm = 1000.0 * trace.drift_m()
    ax_drift.plot(trace.t_s, drift_mm, color="tab:orange")
    for r in results:
        ax_drift.axvline(r.ended_s, color="0.7", lw=0.8)
        ax_drift.annotate(r.label, (r.ended_s, 0.0), textcoords="offset points", xytext=(2, 2), color="0.4")
    ax_drift.set_xlabel("t [s]")
    ax_drift.set_ylabel("|odometry - truth| [mm]")
    ax_drift.set_title("odometry drift")
    return ax_path, ax_drift
