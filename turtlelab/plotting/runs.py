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


def plot_trace(trace, ax=None, *, world=None, truth=True, odometry=True, estimate=True, show_goals=True, legend=True):
    """The path of a run: ground truth, odometry and estimate, with collisions marked.

    show_goals: mark the world's goals (off when the caller marks its own waypoints)
    legend: draw a legend ("best" place); off when the caller places its own
    """
    world = world if world is not None else trace.world
    ax = plot_world(world, ax, show_goals=show_goals) if world is not None else new_axes(ax)
    if truth and np.isfinite(trace.truth).any():
        ax.plot(*trace.truth[:, :2].T, color="tab:blue", label="ground truth")
        plot_robot(trace.truth[-1], ax, color="tab:blue")
    if odometry and len(trace):
        ax.plot(*trace.odometry[:, :2].T, "--", color="tab:orange", label="odometry")
    if estimate and np.isfinite(trace.estimate).any():
        ax.plot(*trace.estimate[:, :2].T, ":", color="tab:purple", label="estimate")
    for event in trace.events_of("collision"):
        ax.plot(*event.detail["pose"][:2], "o", mfc="none", mec="red", ms=12, label="collision")
    if legend:
        ax.legend(loc="best", fontsize="small")
    return ax


def draw_move_to(trace, figure, *, goal_W=None, limits=None):
    """Path (truth and odometry) from the start to the goal; v, ω and the wheel speeds against time.

    v [m/s], ω [rad/s] and the wheel speeds [m/s] each get their own axes, scaled to their
    own limit (dashed), so saturation shows as a flat top on each. The figure gets fixed
    margins (its layout engine is switched off): a slider redraws on every change, and
    constrained layout would make each redraw several times slower.
    """
    goal_W = goal_W if goal_W is not None else trace.goal_W
    limits = limits if limits is not None else (trace.limits or LAB_LIMITS)
    figure.set_layout_engine("none")
    # the path on the left, with room below it for its legend; v, w and the wheels stacked on the right
    ax_path = figure.add_subplot(figure.add_gridspec(1, 1, left=0.06, right=0.44, bottom=0.2, top=0.92)[0, 0])
    grid = figure.add_gridspec(3, 1, left=0.54, right=0.985, bottom=0.1, top=0.92, hspace=0.12)
    ax_v = figure.add_subplot(grid[0, 0])
    ax_w = figure.add_subplot(grid[1, 0], sharex=ax_v)
    ax_wheels = figure.add_subplot(grid[2, 0], sharex=ax_v)

    plot_trace(trace, ax_path, legend=False)
    end_pose_patches = list(ax_path.patches[-2:]) if np.isfinite(trace.truth).any() else []  # footprint, arrow
    if len(trace):
        plot_robot(trace.truth[0] if np.isfinite(trace.truth[0]).all() else trace.odometry[0], ax_path, color="0.5")
        ax_path.plot([], [], color="0.5", label="start")  # the grey footprint, in the legend
    if goal_W is not None:
        ax_path.plot(*goal_W, "*", ms=14, color="tab:green", label="goal")
    # a fixed place, below the room: "best" costs a redraw's worth and may land on the path
    ax_path.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncols=4, fontsize="small", frameon=False)
    ax_path.set_title("path: ground truth and odometry", y=1.0)  # a fixed title position skips a costly layout pass

    t = trace.t_s
    ax_v.plot(t, trace.sent[:, 0], color="tab:blue")
    _limit_lines(ax_v, t, (limits.max_linear_mps,))
    ax_v.set_ylabel("v [m/s]")
    ax_v.set_title("speeds sent, after clamping (dashed: the limits)", y=1.0)
    ax_w.plot(t, trace.sent[:, 1], color="tab:orange")
    _limit_lines(ax_w, t, (limits.max_angular_radps, -limits.max_angular_radps))
    ax_w.set_ylabel("ω [rad/s]")
    ax_wheels.plot(t, trace.wheels_mps[:, 0], color="tab:purple", label="left")
    ax_wheels.plot(t, trace.wheels_mps[:, 1], color="tab:green", label="right")
    _limit_lines(ax_wheels, t, (limits.max_wheel_mps, -limits.max_wheel_mps))
    ax_wheels.set_xlabel("t [s]")
    ax_wheels.set_ylabel("wheels [m/s]")
    ax_wheels.legend(loc="lower right", ncols=2, fontsize="small")
    for ax in (ax_v, ax_w):
        ax.tick_params(labelbottom=False)
    for ax in (ax_path, ax_v, ax_w, ax_wheels):
        ax.locator_params(nbins=5)  # fewer ticks, a faster redraw
    for ax in (ax_v, ax_w, ax_wheels):
        ax.axhline(0.0, color="0.85", lw=0.8, zorder=0)

    path_lines = {line.get_label(): line for line in ax_path.lines}
    v_line, v_limits = ax_v.lines[:2]
    w_line, w_limits = ax_w.lines[:2]
    left_line, right_line, wheel_limits = ax_wheels.lines[:3]
    collision_marks = [line for line in ax_path.lines if line.get_label() == "collision"]
    _set_speed_axes((ax_v, ax_w, ax_wheels), trace, limits)

    def refresh(new_trace):
        """Move every line to ``new_trace`` (same scenario, other gains or limits).

        Returns the artists that changed, for the panel to draw over a cached background,
        or None when the axes' ranges changed too and the whole figure must be drawn.
        """
        new_limits = new_trace.limits or limits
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
        v_limits.set_data(*_limit_xy(t, (new_limits.max_linear_mps,)))
        w_limits.set_data(*_limit_xy(t, (new_limits.max_angular_radps, -new_limits.max_angular_radps)))
        wheel_limits.set_data(*_limit_xy(t, (new_limits.max_wheel_mps, -new_limits.max_wheel_mps)))
        if _set_speed_axes((ax_v, ax_w, ax_wheels), new_trace, new_limits):
            return None
        lines = [path_lines["ground truth"], path_lines["odometry"], v_line, v_limits, w_line, w_limits, left_line, right_line, wheel_limits]
        return lines + end_pose_patches + collision_marks

    return refresh


def _round_up(value: float, step: float) -> float:
    return step * math.ceil(value / step - 1e-9)


def _set_speed_axes(axes, trace, limits) -> bool:
    """Give the v, ω and wheel plots ranges rounded up to whole steps, so most slider changes keep them.

    Each range holds its limit and whatever the run reached. Returns True when a range changed.
    """
    ax_v, ax_w, ax_wheels = axes
    duration = _round_up(max(float(trace.t_s[-1]) if len(trace) else 0.0, 1.0), 5.0)
    v_top = _round_up(max(limits.max_linear_mps, float(trace.sent[:, 0].max(initial=0.0))), 0.05)
    v_bottom = min(0.0, float(trace.sent[:, 0].min(initial=0.0)))
    w = _round_up(max(limits.max_angular_radps, float(np.abs(trace.sent[:, 1]).max(initial=0.0))), 0.5)
    wheel = _round_up(max(limits.max_wheel_mps, float(np.abs(trace.wheels_mps).max(initial=0.0))), 0.05)
    wanted = ((0.0, duration), (v_bottom - 0.1 * v_top, 1.15 * v_top), (-1.15 * w, 1.15 * w), (-1.15 * wheel, 1.15 * wheel))
    current = (ax_v.get_xlim(), ax_v.get_ylim(), ax_w.get_ylim(), ax_wheels.get_ylim())
    if all(_still_fits(new, old) for new, old in zip(wanted, current)):
        return False
    ax_v.set_xlim(*wanted[0])  # shared with the others
    for ax, limits_y in zip(axes, wanted[1:]):
        ax.set_ylim(*limits_y)
    return True


def _still_fits(wanted, current) -> bool:
    """True when the ``current`` range holds the ``wanted`` one and is at most 1.6 times as wide:
    a slider moved back and forth then keeps its axes (and its fast redraw)."""
    (w0, w1), (c0, c1) = wanted, current
    return c0 <= w0 + 1e-12 and w1 <= c1 + 1e-12 and (c1 - c0) <= 1.6 * (w1 - w0) + 1e-12


def _limit_xy(t_s, levels) -> tuple[np.ndarray, np.ndarray]:
    """x, y of dashed horizontal lines at ``levels`` over the run, NaN-separated in one artist."""
    t0, t1 = (float(t_s[0]), float(t_s[-1])) if len(t_s) else (0.0, 0.0)
    xs = np.array([[t0, t1, np.nan] for _ in levels]).ravel()
    ys = np.array([[level, level, np.nan] for level in levels]).ravel()
    return xs, ys


def _limit_lines(ax, t_s, levels) -> None:
    """Dashed horizontal lines at ``levels`` over the run, as one artist (cheap to redraw)."""
    ax.plot(*_limit_xy(t_s, levels), color="0.45", ls="--", lw=0.9)


def draw_square(trace, results, figure):
    """Figure 4 of the report: ground truth vs odometry, the corners, and the scan kept at each.

    Each scan is drawn in the world from the pose it was taken at: the ground truth where
    known (the simulator), else the odometry. Right: odometry drift against time.
    """
    grid = figure.add_gridspec(1, 2, width_ratios=(1.4, 1.0))
    ax_path = figure.add_subplot(grid[0, 0])
    ax_drift = figure.add_subplot(grid[0, 1])
    plot_trace(trace, ax_path, show_goals=False, legend=False)  # the corners are marked below, once
    colours = ["tab:red", "tab:purple", "tab:brown", "tab:olive", "tab:cyan", "tab:pink"]
    for k, kept in enumerate(trace.scans):
        pose = kept.true_pose if kept.true_pose is not None else kept.odometry_pose
        plot_scan(kept.scan, pose, ax_path, color=colours[k % len(colours)], label=f"scan at {kept.label}")
    for k, r in enumerate(results):
        ax_path.plot(*r.goal_W, "s", mfc="none", mec="k", ms=8, label="corner (waypoint)" if k == 0 else None)
        ax_path.annotate(r.label, r.goal_W, textcoords="offset points", xytext=(6, -12))
    ax_path.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize="small", frameon=False)  # beside the room, on nothing
    ax_path.set_title("path: ground truth vs odometry, the scan kept at each corner")

    drift_mm = 1000.0 * trace.drift_m()
    ax_drift.plot(trace.t_s, drift_mm, color="tab:orange")
    for r in results:
        ax_drift.axvline(r.ended_s, color="0.7", lw=0.8)
        ax_drift.annotate(r.label, (r.ended_s, 0.0), textcoords="offset points", xytext=(2, 2), color="0.4")
    ax_drift.set_xlabel("t [s]")
    ax_drift.set_ylabel("|odometry − truth| [mm]")
    ax_drift.set_title("odometry drift: distance from the true position")
    return ax_path, ax_drift
