"""EKF step time: turtlelab's Ekf predict + landmark update, against filterpy's plain KalmanFilter.

Both filters run in the same process on the same machine; the figures are ratios, so
they mean the same on a laptop and in CI. The baseline is the cheapest filterpy step of
the same size (a linear KalmanFilter, dim_x = 3, dim_z = 2, predict + update); the EKF
adds the exact arc, its Jacobians, Q = V M V^T and the wrapped bearing residual.
Also timed: the EKF's predict alone, and one whole scan step (post detection in a
360-beam scan, association with 4 posts, 4 updates).

    python benchmarks/bench_ekf.py
"""

from __future__ import annotations

import timeit

import numpy as np
from filterpy.kalman import KalmanFilter

import turtlelab
from turtlelab.localisation import Ekf, LandmarkMap, landmark_measurement


def best_of(stmt, number, repeat=5) -> float:
    """Best time per call [s] over ``repeat`` rounds of ``number`` calls."""
    return min(timeit.repeat(stmt, number=number, repeat=repeat)) / number


def main() -> None:
    robot = turtlelab.connect(world="square", seed=1)
    world = robot.world
    landmarks = LandmarkMap.from_world(world)
    scan = robot.scan()
    pose = world.start_pose
    post = landmarks.positions_W[1]
    offset = turtlelab.BURGER.lidar_offset_R
    z = landmark_measurement(pose, post, offset)

    kf = KalmanFilter(dim_x=3, dim_z=2)
    kf.x = pose.copy()
    kf.F = np.eye(3)
    kf.H = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    kf.Q = np.eye(3) * 1e-4
    kf.R = np.eye(2) * 1e-3
    z_kf = pose[:2].copy()

    def kf_step():
        kf.predict()
        kf.update(z_kf)

    ekf = Ekf(pose, landmarks)

    def ekf_step():
        ekf.predict(0.0, 0.0, 0.1)  # standing still keeps every call identical
        ekf.update_landmark(z, post, offset)

    def ekf_predict():
        ekf.predict(0.0, 0.0, 0.1)

    def ekf_scan_step():
        ekf.predict(0.0, 0.0, 0.1)
        ekf.update_scan(scan)

    n = 2000
    t_kf = best_of(kf_step, n)
    t_ekf = best_of(ekf_step, n)
    t_predict = best_of(ekf_predict, n)
    t_scan = best_of(ekf_scan_step, n // 10)
    print(f"filterpy KalmanFilter predict+update (3 states, 2 measurements): {t_kf * 1e6:8.1f} us  (baseline 1.00)")
    print(f"turtlelab Ekf predict alone:                                     {t_predict * 1e6:8.1f} us  ({t_predict / t_kf:.2f}x)")
    print(f"turtlelab Ekf predict + one landmark update:                     {t_ekf * 1e6:8.1f} us  ({t_ekf / t_kf:.2f}x)")
    print(f"turtlelab Ekf predict + scan update (detect, associate 4 posts): {t_scan * 1e6:8.1f} us  ({t_scan / t_kf:.2f}x)")
    print(f"a scan step uses {t_scan / 0.2:.2%} of the LiDAR's 0.2 s period")


if __name__ == "__main__":
    main()
