"""Mapping with the LiDAR: an occupancy grid, scan matching, and SLAM without a known map.

    from turtlelab.mapping import OccupancyGrid, ScanMatchingSlam, map_quality, save_map

    grid = OccupancyGrid.covering(world.bounds)
    slam = ScanMatchingSlam(grid)
    trace = turtlelab.run(robot, controller, estimator=slam)   # the map builds as it drives
    save_map(grid, "parking.yaml")                              # opens in ROS map_server

Modules: ``grid`` (log-odds occupancy grid), ``raytrace`` (exact beam traversal), ``icp``
(point-to-line scan matching), ``slam`` (scan-to-map SLAM), ``mapfile`` (PGM + YAML),
``quality`` (a map against the true world).
"""

from .grid import OccupancyGrid, SensorModel, UpdateStats, logit, probability
from .icp import IcpResult, LineTarget, icp
from .mapfile import load_map, save_map
from .quality import MapQuality, distance_to_world_m, map_quality, wall_cells
from .raytrace import traverse_cells
from .slam import ScanMatchingSlam, SlamStep, odometry_map

__all__ = [
    "OccupancyGrid",
    "SensorModel",
    "UpdateStats",
    "logit",
    "probability",
    "traverse_cells",
    "LineTarget",
    "IcpResult",
    "icp",
    "ScanMatchingSlam",
    "SlamStep",
    "odometry_map",
    "save_map",
    "load_map",
    "MapQuality",
    "map_quality",
    "distance_to_world_m",
    "wall_cells",
]
