"""Occupancy update per scan against a peer, and the real-time factor of a SLAM run.

Run:  python benchmarks/bench_mapping.py

The peer is PythonRobotics' Mapping/lidar_to_grid_map (not on PyPI), re-implemented below
from its published algorithm for this comparison only: one Bresenham line per beam in
pure Python from the sensor cell to the return cell, cells on it set free, the return
and three neighbours set occupied; or its flood-fill variant (free space bounded by the
polygon of the returns, filled from the sensor cell). It rebuilds a fresh binary map per
scan, where turtlelab accumulates log-odds; both trace every beam of one scan into a grid
of the same resolution, which is what is timed.
"""

from __future__ import annotations

import time
from collections import deque

import numpy as np

import turtlelab
from turtlelab.mapping import OccupancyGrid, ScanMatchingSlam
from turtlelab.sim import SimNoise


# ----- the peer: a re-implementation of PythonRobotics' lidar_to_grid_map -----------------------
def peer_bresenham(start, end):
    """Integer cells of a Bresenham line from start to end (both included)."""
    (x1, y1), (x2, y2) = start, end
    steep = abs(y2 - y1) > abs(x2 - x1)
    if steep:
        x1, y1, x2, y2 = y1, x1, y2, x2
    swapped = x1 > x2
    if swapped:
        x1, x2, y1, y2 = x2, x1, y2, y1
    dx, dy = x2 - x1, y2 - y1
    error, y_step, y = int(dx / 2.0), (1 if y1 < y2 else -1), y1
    cells = []
    for x in range(x1, x2 + 1):
        cells.append((y, x) if steep else (x, y))
        error -= abs(dy)
        if error < 0:
            y += y_step
            error += dx
    if swapped:
        cells.reverse()
    return np.array(cells)


def peer_grid_map(ox, oy, resolution_m, min_x, min_y, shape, center, flood=False):
    """One scan's map: 0.5 unknown, 0 free, 1 occupied, indexed [ix][iy]."""
    grid = np.full(shape, 0.5)
    cells = [(int(round((x - min_x) / resolution_m)), int(round((y - min_y) / resolution_m))) for x, y in zip(ox, oy)]
    if not flood:
        for ix, iy in cells:
            for fx, fy in peer_bresenham(center, (ix, iy)):
                grid[fx][fy] = 0.0
    else:
        previous = (center[0] - 1, center[1])
        for cell in cells:  # the outline through consecutive returns
            for fx, fy in peer_bresenham(previous, cell):
                grid[fx][fy] = 0.0
            previous = cell
        fringe = deque([center])
        sx, sy = grid.shape
        while fringe:
            nx, ny = fringe.pop()
            for mx, my in ((nx - 1, ny), (nx + 1, ny), (nx, ny - 1), (nx, ny + 1)):
                if 0 <= mx < sx and 0 <= my < sy and grid[mx, my] == 0.5:
                    grid[mx, my] = 0.0
                    fringe.appendleft((mx, my))
    for ix, iy in cells:
        grid[ix][iy] = grid[ix + 1][iy] = grid[ix][iy + 1] = grid[ix + 1][iy + 1] = 1.0
    return grid


def best_of(fn, repeats=5, number=5):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def main():
    resolution_m = 0.025
    robot = turtlelab.connect(world="parking", seed=1)
    with robot:
        robot.place((1.5, 0.8, 0.3))
        scan, pose = robot.scan(), robot.true_pose()
    points = scan.points_world(pose)
    grid = OccupancyGrid.covering(robot.world.bounds, resolution_m)
    ny, nx = grid.shape
    x0, y0 = grid.origin_m
    sensor = turtlelab.robot_to_world(np.array(scan.lidar_offset_R), pose)
    center = (int(round((sensor[0] - x0) / resolution_m)), int(round((sensor[1] - y0) / resolution_m)))
    shape = (nx + 2, ny + 2)

    ours = best_of(lambda: grid.update(scan, pose))
    peer = best_of(lambda: peer_grid_map(points[:, 0], points[:, 1], resolution_m, x0, y0, shape, center), number=2)
    flood = best_of(lambda: peer_grid_map(points[:, 0], points[:, 1], resolution_m, x0, y0, shape, center, flood=True), number=2)
    print(f"occupancy update, one scan of {len(points)} returns into a {ny} x {nx} grid of {resolution_m} m:")
    print(f"  turtlelab (exact traversal, numpy, log-odds) {1e3 * ours:7.2f} ms")
    print(f"  peer: lidar_to_grid_map, Bresenham          {1e3 * peer:7.2f} ms   ratio peer/turtlelab {peer / ours:5.1f}x")
    print(f"  peer: lidar_to_grid_map, flood fill         {1e3 * flood:7.2f} ms   ratio peer/turtlelab {flood / ours:5.1f}x")

    # the real-time factor of a whole SLAM run: simulated seconds per wall-clock second
    waypoints = [(0.8, 0.55), (1.5, 0.55), (2.25, 0.5), (2.2, 0.95), (1.5, 1.25), (0.5, 1.2), (0.4, 0.6)]
    noise = SimNoise(wheel_radius_error=0.01, half_track_error=0.02, gyro_bias_radps=0.005)
    # (the odometry-only drive may not reach every waypoint: it then runs to the 60 s timeout)
    for label, use_slam in (("drive only (odometry)", False), ("drive + SLAM", True)):
        robot = turtlelab.connect(world="parking", seed=1, noise=noise)
        slam = ScanMatchingSlam(OccupancyGrid.covering(robot.world.bounds, resolution_m))
        follower = turtlelab.WaypointFollower(
            waypoints, turtlelab.Gains(tolerance_m=0.06), pause_s=0.0, keep_scans=False, pose_of=slam if use_slam else None
        )
        t0 = time.perf_counter()
        trace = turtlelab.run(robot, follower, max_time_s=60)
        wall = time.perf_counter() - t0
        extra = f", {len(slam.steps)} scans at {1e3 * wall / max(len(slam.steps), 1):.1f} ms each (incl. the simulator)" if use_slam else ""
        print(f"{label:22s}: {trace.duration_s:5.1f} s simulated in {wall:5.2f} s, real-time factor {trace.duration_s / wall:5.1f}{extra}")


if __name__ == "__main__":
    main()
