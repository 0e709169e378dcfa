"""Figures of labs 05 and 06: the search box and offset on a scan, parking runs and sweeps."""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Polygon, Wedge

from ..frames import robot_to_world
from ..spec import BURGER
from .figure import new_figure
from .runs import plot_trace
from .world import new_axes, plot_robot

__all__ = ["plot_offset", "draw_offset", "plot_offset_cases", "plot_parking_run", "plot_offsets_over_time", "plot_sweep"]


def plot_offset(scan, box, offset, ax=None, *, fov_rad=(-np.pi / 2, np.pi / 2), reach_m: float = 0.6, legend: bool = True):
    """A scan in the robot frame with the field of view, the search box, the closest point and the offset.

    The legend goes below the axes, where it hides nothing (``legend=False``: none, for a
    figure that gathers one legend for several panels).
    """
    ax = new_axes(ax)
    _offset_scene(ax, scan, fov_rad, reach_m)
    _offset_marks(ax, box, offset)
    if legend:
        _offset_legend(ax)
    return ax


def draw_offset(result, figure, *, fov_rad=(-np.pi / 2, np.pi / 2), reach_m: float = 0.6):
    """Lab 05's tuning panel: :func:`plot_offset` of ``result`` = {"scan", "box", "offset"} on ``figure``.

    Returns ``refresh(result)`` for a new box over the same scan: it replaces only the box,
    the closest point, the offset and the texts, and returns them for the panel to draw
    over the rest (fixed margins, no layout engine, so nothing else moves).
    """
    figure.set_layout_engine("none")
    ax = new_axes(figure.add_subplot(figure.add_gridspec(1, 1, left=0.14, right=0.96, bottom=0.3, top=0.93)[0, 0]))
    _offset_scene(ax, result["scan"], fov_rad, reach_m)
    marks = _offset_marks(ax, result["box"], result["offset"])
    legend = [_offset_legend(ax)]

    def refresh(new_result):
        for artist in marks + legend:
            artist.remove()
        marks[:] = _offset_marks(ax, new_result["box"], new_result["offset"])
        legend[:] = [_offset_legend(ax)]
        return marks + legend + [ax.title]

    return refresh


def _offset_scene(ax, scan, fov_rad, reach_m) -> None:
    """What a change of the box leaves alone: the scan, the field of view, the robot and its LiDAR."""
    points = scan.points_robot()
    ax.plot(points[:, 0], points[:, 1], ".", ms=3, color="0.5", label="scan (robot frame)")
    ax.add_patch(Wedge((0, 0), reach_m, *np.degrees(fov_rad), color="tab:blue", alpha=0.07, label="field of view"))
    plot_robot((0.0, 0.0, 0.0), ax, color="k")
    ax.plot(*BURGER.lidar_offset_R, "s", color="k", ms=4, label="LiDAR (32 mm behind the axle)")
    ax.set_xlim(-reach_m, reach_m)
    ax.set_ylim(-reach_m, reach_m)


def _offset_marks(ax, box, offset) -> list:
    """The search box, the closest point, the offset arrow and its text, and the title; returns the added artists."""
    marks = [ax.add_patch(Polygon(box.corners(), closed=True, fill=False, ec="tab:orange", lw=2, label=f"search box th=({box.th_x_m:.2f}, {box.th_y_m:.2f}) m"))]
    if offset.closest is not None:
        color = "tab:red" if offset.in_box else "tab:green"
        marks += ax.plot(*offset.closest.point, "o", ms=9, mfc="none", mec=color, mew=2, label=f"closest point ({'in' if offset.in_box else 'outside'} box)")
    if offset.offset_m:
        marks.append(ax.annotate("", xy=(0.0, offset.offset_m), xytext=(0.0, 0.0), arrowprops={"arrowstyle": "->", "color": "tab:purple", "lw": 2}))
        marks.append(ax.text(0.02, offset.offset_m, f"offset {offset.offset_m:+.3f} m", color="tab:purple"))
    where = "no return in the field of view" if offset.closest is None else f"closest point {'in' if offset.in_box else 'outside'} the box"
    ax.set_title(f"{where}: offset {offset.offset_m:+.2f} m")
    return marks


def _offset_legend(ax):
    return ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncols=2, fontsize="x-small", frameon=False)


def plot_offset_cases(cases: dict, box, *, figsize=(16.0, 5.0), **options):
    """One :func:`plot_offset` panel per case, side by side, with one legend below them all.

    cases: {name: (scan, offset)}; each panel's title gives the case's name and its offset.
    ``options`` go to :func:`plot_offset`. Returns the figure.
    """
    figure = new_figure(figsize)
    axes = np.atleast_1d(figure.subplots(1, len(cases), sharey=True))
    entries: dict = {}
    for ax, (name, (scan, offset)) in zip(axes, cases.items()):
        plot_offset(scan, box, offset, ax, legend=False, **options)
        ax.set_title(f"{name}\noffset {offset.offset_m:+.2f} m")
        for handle, label in zip(*ax.get_legend_handles_labels()):
            entries.setdefault(label, handle)
    for ax in axes[1:]:
        ax.set_ylabel("")
    figure.legend(entries.values(), entries.keys(), loc="outside lower center", ncols=min(len(entries), 6), fontsize="small", frameon=False)
    return figure


def plot_parking_run(trace, world, desired_path=None, ax=None, *, title: str = "", planned_path=None):
    """Real (ground truth) vs desired path, as the report's Figure 5, with the final footprint."""
    ax = plot_trace(trace, ax, world=world, estimate=False)
    if desired_path is not None:
        ax.plot(*np.asarray(desired_path).T, "k:", marker="o", ms=3, label="desired path")
    if planned_path is not None:
        ax.plot(*np.asarray(planned_path).T, "-", color="tab:green", marker="o", ms=3, alpha=0.7, label="planned path")
    ax.add_patch(Polygon(robot_to_world(BURGER.footprint, trace.truth[-1]), closed=True, fill=False, ec="tab:blue", lw=2))
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize="x-small")
    return ax


def plot_offsets_over_time(parkers: dict, ax=None):
    """The offset each ReportParker added, over time (one line per labelled run)."""
    if ax is None:
        ax = new_figure((7, 2.5)).add_subplot()
    for label, parker in parkers.items():
        t, offset, _ = np.array(parker.offsets, dtype=float).T
        ax.step(t, offset, where="post", label=label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("offset [m] (+ left)")
    ax.set_title("the offset the report's method adds to the path, over time")
    ax.legend(fontsize="small")
    return ax


def plot_sweep(result, ax=None):
    """Success rate per method, with counts of collisions and failed parks."""
    if ax is None:
        ax = new_figure((5, 3)).add_subplot()
    summary = result.summary()
    names = [row["method"] for row in summary]
    rates = [100 * row["success_rate"] for row in summary]
    bars = ax.bar(names, rates, color=["tab:orange", "tab:blue", "tab:green"][: len(names)])
    for bar, row in zip(bars, summary):
        ax.text(bar.get_x() + bar.get_width() / 2, bar.get_height() + 1, f"{bar.get_height():.0f}%\n{row['collisions']} collisions", ha="center", va="bottom", fontsize="small")
    ax.set_ylim(0, 125)
    ax.set_ylabel("parked without collision [%]")
    ax.set_title(f"success rate over {summary[0]['cases']} perturbed scenarios")
    return ax
