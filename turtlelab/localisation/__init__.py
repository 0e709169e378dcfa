"""EKF localisation of the Burger against a known map of posts (lab 04).

    from turtlelab.localisation import Ekf, EkfNoise, LandmarkMap

    landmarks = LandmarkMap.from_world(robot.world)          # or LandmarkMap(positions, radii)
    ekf = Ekf(robot.world.start_pose, landmarks)
    trace = turtlelab.run(robot, controller, estimator=ekf)  # trace.estimate; ekf.history.P

Modules: ``models`` (motion and measurement models with their Jacobians), ``landmarks``
(the map, post detection in a scan, data association), ``ekf`` (the filter, on filterpy),
``consistency`` (NEES and chi-square bounds). The lab drives its course with
``turtlelab.WaypointFollower``.
"""

from __future__ import annotations

from .consistency import chi2_bounds, chi2_quantile, nees, share_inside
from .course import CourseErrors, StartScans, look_around, square_course
from .ekf import MOTION_SOURCES, Ekf, EkfHistory, EkfNoise
from .landmarks import Detections, LandmarkMap, Match, associate, detect_landmarks
from .models import (
    arc_from_poses,
    landmark_jacobian,
    landmark_measurement,
    motion_jacobians,
    motion_model,
    numerical_jacobian,
    residual_angle,
    residual_range_bearing,
    yaw_jacobian,
    yaw_measurement,
)

__all__ = [
    # the filter
    "Ekf",
    "EkfNoise",
    "EkfHistory",
    "MOTION_SOURCES",
    # the map and the LiDAR
    "LandmarkMap",
    "Detections",
    "detect_landmarks",
    "Match",
    "associate",
    # models and Jacobians
    "arc_from_poses",
    "motion_model",
    "motion_jacobians",
    "landmark_measurement",
    "landmark_jacobian",
    "yaw_measurement",
    "yaw_jacobian",
    "residual_range_bearing",
    "residual_angle",
    "numerical_jacobian",
    # lab 04's experiment
    "look_around",
    "StartScans",
    "square_course",
    "CourseErrors",
    # consistency
    "nees",
    "chi2_quantile",
    "chi2_bounds",
    "share_inside",
]
