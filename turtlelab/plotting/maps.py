"""Figures of occupancy grids (lab 07): the map in grey levels with a key, the room's walls and
the poses the scans were inserted at."""

from __future__ import annotations

import numpy as np

from .figure import new_figure
from .world import new_axes

__all__ = ["plot_map", "plot_maps"]

_CMAP = "gray_r"  # P(occupied) 0 white (free), 0.5 grey (unknown), 1 black (occupied)


def plot_map(grid, ax=None, *, room=None, poses_W=None, truth_W=None, title: str = ""):
    """The occupancy grid ``grid`` as P(occupied) in grey levels; returns the axes.

    room: a world whose walls are drawn over the map in red (the true room)
    poses_W: (n, 3) poses the scans were inserted at (dashed orange)
    truth_W: (n, 3) the true poses at the same scans (blue), when known
    """
    ax = new_axes(ax)
    image = ax.imshow(grid.probability, origin="lower", extent=grid.extent_m, cmap=_CMAP, vmin=0.0, vmax=1.0, interpolation="nearest")
    if room is not None:
        for k, ((x0, y0), (x1, y1)) in enumerate(room.segments):
            ax.plot([x0, x1], [y0, y1], color="tab:red", lw=0.8, alpha=0.7, label="true walls" if k == 0 else None)
    if truth_W is not None:
        ax.plot(*np.asarray(truth_W)[:, :2].T, color="tab:blue", lw=1, label="ground truth")
    if poses_W is not None:
        ax.plot(*np.asarray(poses_W)[:, :2].T, "--", color="tab:orange", lw=1, label="poses the scans were inserted at")
    ax.set_title(title)
    return ax, image


def plot_maps(maps: dict, *, room=None, truth_W=None, qualities: dict | None = None, figsize=(12.0, 4.6)):
    """Occupancy grids side by side with one key for their grey levels; returns the figure.

    maps: {title: (grid, poses_W)}, each grid with the poses its scans were inserted at
    room, truth_W: as in :func:`plot_map`, drawn on every panel
    qualities: {title: MapQuality} to add each map's wall cells found and false cells to its title
    """
    figure = new_figure(figsize)
    axes = np.atleast_1d(figure.subplots(1, len(maps), sharey=True))
    for ax, (title, (grid, poses_W)) in zip(axes, maps.items()):
        if qualities is not None and title in qualities:
            q = qualities[title]
            title = f"{title}: {100 * q.found_share:.0f} % of walls found, {100 * q.false_share:.0f} % false"
        _, image = plot_map(grid, ax, room=room, poses_W=poses_W, truth_W=truth_W, title=title)
    for ax in axes[1:]:
        ax.set_ylabel("")
    handles, labels = axes[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncols=len(labels), fontsize="small", frameon=False)  # off the maps
    key = figure.colorbar(image, ax=list(axes), shrink=0.9, ticks=[0.0, 0.5, 1.0])
    key.ax.set_yticklabels(["free", "unknown", "occupied"])
    key.set_label("P(occupied)")
    return figure
