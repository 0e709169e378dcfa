"""Figures of the room, the robot and a scan (matplotlib). Each function draws on ``ax`` and returns it."""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Circle as CirclePatch
from matplotlib.patches import Polygon

from ..frames import robot_to_world
from ..spec import BURGER
from .figure import new_figure

__all__ = ["plot_world", "plot_robot", "plot_scan", "new_axes"]


def new_axes(ax=None, figsize=(6, 5)):
    """``ax`` if given, else the axes of a new figure (:func:`new_figure`); equal aspect, x/y in metres."""
    if ax is None:
        ax = new_figure(figsize).add_subplot()
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax


def plot_world(world, ax=None, *, show_goals: bool = True):
    """Walls and box edges as lines, circles as discs, goals as green crosses, bays shaded green.

    Without ``ax``, a new figure 6 in wide takes the room's proportions.
    """
    xmin, ymin, xmax, ymax = world.bounds
    height_in = min(6.0, max(2.5, 5.2 * (ymax - ymin) / max(xmax - xmin, 1e-9) + 0.9))
    ax = new_axes(ax, figsize=(6.0, height_in))
    for (x0, y0), (x1, y1) in world.segments:
        ax.plot([x0, x1], [y0, y1], color="k", lw=2, solid_capstyle="round")
    for box in world.boxes:
        ax.add_patch(Polygon(box.corners(), closed=True, color="0.4"))
    for circle in world.circles:
        ax.add_patch(CirclePatch(circle.center_W, circle.radius_m, color="0.4"))
    for bay in world.bays.values():
        ax.add_patch(Polygon(bay.corners(), closed=True, color="tab:green", alpha=0.15))
        ax.annotate(bay.name, bay.center_W, ha="center", va="center", color="tab:green")
    if show_goals:
        for goal in world.goals.values():
            ax.plot(*goal.position_W, "x", color="darkgreen")
            # centred above its mark: a label to the right would run into a bay beside the goal
            ax.annotate(goal.name, goal.position_W, textcoords="offset points", xytext=(0, 5), ha="center", va="bottom", color="darkgreen")
    margin = 0.1
    ax.set_xlim(xmin - margin, xmax + margin)
    ax.set_ylim(ymin - margin, ymax + margin)
    return ax


def plot_robot(pose_WR, ax=None, *, color="tab:blue", spec=BURGER):
    """The robot's footprint at ``pose_WR`` with an arrow along its heading."""
    ax = new_axes(ax)
    ax.add_patch(Polygon(robot_to_world(spec.footprint, pose_WR), closed=True, fill=False, color=color))
    x, y, theta = pose_WR
    ax.arrow(x, y, 0.08 * np.cos(theta), 0.08 * np.sin(theta), width=0.005, color=color, length_includes_head=True)
    return ax


def plot_scan(scan, pose_WR=(0.0, 0.0, 0.0), ax=None, *, color="tab:red", label="scan"):
    """The valid returns of ``scan`` as points, in the world frame seen from ``pose_WR``.

    With the default pose the points are drawn in the robot frame.
    """
    ax = new_axes(ax)
    points = scan.points_world(pose_WR)
    ax.plot(points[:, 0], points[:, 1], ".", ms=3, color=color, label=label)
    return ax
