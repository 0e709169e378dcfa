"""Figures of labs 05 and 06: the search box and offset on a scan, parking runs and sweeps."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon, Wedge

from ..frames import robot_to_world
from ..spec import BURGER
from .runs import plot_trace
from .world import new_axes, plot_robot

__all__ = ["plot_offset", "plot_parking_run", "plot_offsets_over_time", "plot_sweep"]


def plot_offset(scan, box, offset, ax=None, *, fov_rad=(-np.pi / 2, np.pi / 2), reach_m: float = 0.6):
    """A scan in the robot frame with the field of view, the search box, the closest point and the offset."""
    ax = new_axes(ax)
    points = scan.points_robot()
    ax.plot(points[:, 0], points[:, 1], ".", ms=3, color="0.5", label="scan (robot frame)")
    ax.add_patch(Wedge((0, 0), reach_m, *np.degrees(fov_rad), color="tab:blue", alpha=0.07, label="field of view"))
    ax.add_patch(Polygon(box.corners(), closed=True, fill=False, ec="tab:orange", lw=2, label=f"search box th=({box.th_x_m:.2f}, {box.th_y_m:.2f}) m"))
    plot_robot((0.0, 0.0, 0.0), ax, color="k")
    ax.plot(*BURGER.lidar_offset_m, "s", color="k", ms=4, label="LiDAR (32 mm behind the axle)")
    if offset.closest is not None:
        color = "tab:red" if offset.in_box else "tab:green"
        ax.plot(*offset.closest.point, "o", ms=9, mfc="none", mec=color, mew=2, label=f"closest point ({'in' if offset.in_box else 'outside'} box)")
    if offset.offset_m:
        ax.annotate("", xy=(0.0, offset.offset_m), xytext=(0.0, 0.0), arrowprops={"arrowstyle": "->", "color": "tab:purple", "lw": 2})
        ax.text(0.02, offset.offset_m, f"offset {offset.offset_m:+.3f} m", color="tab:purple")
    ax.set_xlim(-reach_m, reach_m)
    ax.set_ylim(-reach_m, reach_m)
    ax.legend(loc="lower left", fontsize="x-small")
    return ax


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
        _, ax = plt.subplots(figsize=(7, 2.5))
    for label, parker in parkers.items():
        t, offset, _ = np.array(parker.offsets, dtype=float).T
        ax.step(t, offset, where="post", label=label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("offset [m] (+ left)")
    ax.legend(fontsize="small")
    return ax


def plot_sweep(result, ax=None):
    """Success rate per method, with counts of collisions and failed parks."""
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 3))
    summary = result.summary()
    names = [row["method"] for row in summary]
    rates = [100 * row["success_rate"] for row in summary]
    bars = ax.bar(names, rates, color=["tab:orange", "tab:blue", "tab:green"][: len(names)])
    for bar, row in zip(bars, summary):
        ax.text(bar.get_x() + bar.get_width() / 2, bar.get_height() + 1, f"{bar.get_height():.0f}%\n{row['collisions']} collisions", ha="center", va="bottom", fontsize="small")
    ax.set_ylim(0, 125)
    ax.set_ylabel("success [%]")
    ax.set_title(f"{summary[0]['cases']} perturbed scenarios")
    return ax
