"""An extended Kalman filter for the Burger's pose, on filterpy's ``ExtendedKalmanFilter``.

Predict (one step, u = [d, dtheta] from odometry increments or a commanded (v, w) dt):

    x = f(x, u)                     the exact arc (models.motion_model)
    P = F P F^T + Q,  Q = V M V^T   F, V the motion Jacobians, M the noise of u

Update (with measurements z, model h and Jacobian H; the posts of one scan stacked into one z):

    y = z - h(x)                    angles wrapped (filterpy's ``residual`` hook)
    S = H P H^T + R,  K = P H^T S^-1
    x = x + K y,  P = (I - K H) P (I - K H)^T + K R K^T   (filterpy's Joseph form)

Measurements: range and bearing to the known posts, found in each new scan and paired
with the map by nearest neighbour inside a Mahalanobis gate; and optionally the IMU yaw.
It reads only what every backend provides (odometry, imu, scan) plus the map, so the
same filter runs in the simulator and on the robot.

Used as a ``turtlelab.run`` estimator, the filter is called once per control step with
the observation and the command just sent::

    ekf = Ekf(world.start_pose, LandmarkMap.from_world(world))
    trace = run(robot, controller, estimator=ekf)      # trace.estimate, and ekf.history
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from .._validate import finite_float, nonnegative_float, pose_array, positive_float, probability_float
from ..errors import ConfigError, unknown_name_error
from ..frames import wrap_angle
from ..readings import Scan
from ._filterpy import ExtendedKalmanFilter
from .consistency import chi2_quantile
from .landmarks import Detections, LandmarkMap, Match, associate, detect_landmarks
from .models import (
    arc_from_poses,
    motion_jacobians,
    motion_model,
    range_bearing_model,
    residual_angle,
    residual_range_bearing,
    yaw_jacobian,
    yaw_measurement,
)

__all__ = ["EkfNoise", "Ekf", "EkfHistory", "MOTION_SOURCES"]

MOTION_SOURCES = ("odometry", "command")


@dataclass(frozen=True)
class EkfNoise:
    """The filter's noise model (its Q and R), all standard deviations, every field >= 0.

    Motion, per step with u = [d, dtheta]  (M = diag(sigma_d^2, sigma_dtheta^2)):
      sigma_d      = distance_fraction * |d| + distance_floor_m
      sigma_dtheta = turn_fraction * |dtheta| + heading_per_m * |d| + heading_drift_radps * dt
    Measurements (R):
      range_sigma_m, bearing_sigma_rad   a post's range and bearing
      yaw_sigma_rad                      the IMU yaw
    gate_probability: a detection pairs with a landmark when its d^2 lies inside this
    share of the chi-square distribution with 2 degrees of freedom.
    initial_sigma: the starting pose's uncertainty [m, m, rad].
    """

    distance_fraction: float = 0.02
    distance_floor_m: float = 0.001
    turn_fraction: float = 0.03
    heading_per_m: float = 0.02
    heading_drift_radps: float = 0.003
    range_sigma_m: float = 0.015
    bearing_sigma_rad: float = 0.01
    yaw_sigma_rad: float = 0.05
    gate_probability: float = 0.99
    initial_sigma: tuple[float, float, float] = (0.02, 0.02, 0.02)

    def __post_init__(self):
        for f in fields(self):
            if f.name in ("initial_sigma", "gate_probability"):
                continue
            nonnegative_float(f.name, getattr(self, f.name))
        for name in ("range_sigma_m", "bearing_sigma_rad", "yaw_sigma_rad"):
            positive_float(name, getattr(self, name))
        probability_float("gate_probability", self.gate_probability)
        sigma = np.array(self.initial_sigma, dtype=float).reshape(-1)
        if sigma.shape != (3,) or not np.all(np.isfinite(sigma) & (sigma > 0.0)):
            raise ConfigError(f"initial_sigma must be 3 finite numbers > 0 [m, m, rad], got {self.initial_sigma!r}")

    @classmethod
    def for_commands(cls, **changes) -> EkfNoise:
        """Defaults for motion="command": the wheels' calibration errors then bend the path
        unseen (0.5 % radius error turns a straight run by about 0.007 rad/s), so the
        heading and distance noise are larger than for gyro-aided odometry."""
        return cls(**{"distance_fraction": 0.05, "heading_per_m": 0.1, **changes})

    def motion_variances(self, d_m: float, dtheta_rad: float, dt_s: float) -> tuple[float, float]:
        """(sigma_d^2, sigma_dtheta^2): the diagonal of M for one step (u's two errors are independent)."""
        sigma_d = self.distance_fraction * abs(d_m) + self.distance_floor_m
        sigma_dtheta = self.turn_fraction * abs(dtheta_rad) + self.heading_per_m * abs(d_m) + self.heading_drift_radps * dt_s
        return sigma_d**2, sigma_dtheta**2

    def motion_covariance(self, d_m: float, dtheta_rad: float, dt_s: float) -> np.ndarray:
        """M (2, 2): the covariance of u = [d, dtheta] for one step."""
        return np.diag(self.motion_variances(d_m, dtheta_rad, dt_s))

    @property
    def R_landmark(self) -> np.ndarray:
        """R (2, 2) of a range-bearing measurement."""
        return np.diag([self.range_sigma_m**2, self.bearing_sigma_rad**2])

    @property
    def R_yaw(self) -> np.ndarray:
        """R (1, 1) of the IMU yaw."""
        return np.array([[self.yaw_sigma_rad**2]])


class _ArcEKF(ExtendedKalmanFilter):
    """filterpy's EKF with the exact-arc motion model (the documented way: override predict_x)."""

    def predict_x(self, u=0):
        # x = f(x, u), not the linearised F x + B u
        self.x = motion_model(self.x, u[0], u[1])


class EkfHistory:
    """What the filter did each time it was called: arrays with one row per call.

    ``t_s`` (n,), ``x`` (n, 3) posterior pose, ``P`` (n, 3, 3) posterior covariance,
    ``n_landmarks`` (n,) posts used in the update (0 when no new scan).
    """

    def __init__(self):
        self._t, self._x, self._P, self._n = [], [], [], []

    def append(self, t_s: float, x: np.ndarray, P: np.ndarray, n_landmarks: int) -> None:
        self._t.append(t_s)
        self._x.append(np.array(x, dtype=float))
        self._P.append(np.array(P, dtype=float))
        self._n.append(n_landmarks)

    def __len__(self) -> int:
        return len(self._t)

    t_s = property(lambda self: np.array(self._t, dtype=float))
    x = property(lambda self: np.array(self._x, dtype=float).reshape(-1, 3))
    P = property(lambda self: np.array(self._P, dtype=float).reshape(-1, 3, 3))
    n_landmarks = property(lambda self: np.array(self._n, dtype=int))

    @property
    def sigma(self) -> np.ndarray:
        """(n, 3) standard deviations sqrt(diag P) [m, m, rad]."""
        return np.sqrt(np.einsum("nii->ni", self.P))


@dataclass(frozen=True)
class _Step:
    """One call of the estimator hook, as its inputs plan it (the same whatever the noise).

    ``before`` and ``after``: the arcs (d [m], dtheta [rad], dt [s]) predicted before and after
    the scan's update (``after`` only when its revolution ended inside the step); ``posts``:
    (scan, its detections) when the scan is new; ``yaw_rad``: the IMU yaw when it is used.
    """

    t_s: float
    before: tuple[float, float, float] | None
    posts: tuple[Scan, Detections] | None
    after: tuple[float, float, float] | None
    yaw_rad: float | None


_SAME_MOMENT_S = 1e-9  # stamps closer than this are one moment (a bag keeps whole nanoseconds)


class Ekf:
    """EKF localisation of a Burger against a known map of posts.

    start_pose: the initial pose [x, y, theta] in the map's frame (W)
    landmarks: the posts (``LandmarkMap``; ``LandmarkMap.from_world(world)`` for a sim world)
    noise: the filter's Q and R (``EkfNoise``)
    motion: "odometry" (increments of the robot's odometry pose) or "command" (the (v, w) sent)
    use_imu: update with the IMU yaw. The Burger's odometry already turns by the gyro,
        so with motion="odometry" the yaw adds no independent information; it is meant for
        motion="command", where the heading otherwise comes from the commands alone.
    detection_radius_m: post radius the detector fits (default: the median radius of the map)
    """

    def __init__(
        self,
        start_pose,
        landmarks: LandmarkMap | None,
        noise: EkfNoise = EkfNoise(),
        *,
        motion: str = "odometry",
        use_imu: bool = False,
        detection_radius_m: float | None = None,
    ):
        if landmarks is not None and not isinstance(landmarks, LandmarkMap):
            raise ConfigError(f"landmarks must be a LandmarkMap or None, got {type(landmarks).__name__}")
        if not isinstance(noise, EkfNoise):
            raise ConfigError(f"noise must be an EkfNoise, got {noise!r}")
        if motion not in MOTION_SOURCES:
            raise unknown_name_error("motion source", motion, MOTION_SOURCES)
        if not isinstance(use_imu, bool):
            raise ConfigError(f"use_imu must be True or False, got {use_imu!r}")
        self.landmarks = landmarks
        self._noise = noise
        self.motion = motion
        self.use_imu = use_imu
        if detection_radius_m is None:
            detection_radius_m = float(np.median(landmarks.radii_m)) if landmarks is not None else 0.05
        self.detection_radius_m = positive_float("detection_radius_m", detection_radius_m)
        self.gate = chi2_quantile(noise.gate_probability, 2)
        self._R_landmark = noise.R_landmark
        self._R_stacked: dict[int, np.ndarray] = {}  # posts in one update -> their block-diagonal R

        self._filter = _ArcEKF(dim_x=3, dim_z=2)
        pose = pose_array("start_pose", start_pose)
        pose[2] = wrap_angle(pose[2])
        self.start_pose = pose.copy()
        self._filter.x = pose
        self._filter.P = np.diag(np.square(noise.initial_sigma))
        self.history = EkfHistory()
        self.last_detections: Detections | None = None
        self.last_matches: list[Match] = []
        # what the run() hook was given, step by step: (observation, command, posts found in a new scan or None)
        self.inputs: list[tuple] = []
        self._steps: list[_Step] = []  # each step as planned from its inputs (a rerun applies them again)
        # what the estimator hook remembers between calls
        self._last_odometry_pose: np.ndarray | None = None
        self._last_command: tuple[float, float] = (0.0, 0.0)
        self._last_t_s: float | None = None
        self._last_scan_stamp_s = -math.inf
        self._yaw_offset_rad: float | None = None

    @property
    def noise(self) -> EkfNoise:
        """The filter's Q and R, fixed when it is made (its gate and stacked R come from them):
        ``rerun(noise)`` filters the same inputs with others."""
        return self._noise

    # ----- the state ---------------------------------------------------------------------------
    @property
    def x(self) -> np.ndarray:
        """The pose estimate [x, y, theta] (a copy)."""
        return np.array(self._filter.x, dtype=float)

    @property
    def P(self) -> np.ndarray:
        """Its covariance (3, 3) (a copy)."""
        return np.array(self._filter.P, dtype=float)

    # ----- predict -----------------------------------------------------------------------------
    def predict(self, d_m: float, dtheta_rad: float, dt_s: float = 0.0) -> None:
        """Predict over one arc of length ``d_m`` turning by ``dtheta_rad``, taking ``dt_s`` seconds."""
        self._predict(finite_float("d_m", d_m), finite_float("dtheta_rad", dtheta_rad), nonnegative_float("dt_s", dt_s))

    def _predict(self, d: float, dtheta: float, dt: float) -> None:
        # predict() once its arguments are checked (a run's steps are numbers the filter made itself)
        F, V = motion_jacobians(self._filter.x, d, dtheta)
        # Q = V M V^T: the noise of u = [d, dtheta] carried into the state; M is diagonal, so V M = V * diag(M)
        self._filter.F = F
        self._filter.Q = (V * self.noise.motion_variances(d, dtheta, dt)) @ V.T
        self._filter.predict(u=(d, dtheta))
        self._filter.x[2] = wrap_angle(self._filter.x[2])

    def predict_odometry(self, pose_before, pose_after, dt_s: float = 0.0) -> tuple[float, float]:
        """Predict with the odometry increment between two odometry poses (any odometry frame).

        Returns the increment, the arc (d [m], dtheta [rad]) predicted with.
        """
        d, dtheta = arc_from_poses(pose_array("pose_before", pose_before), pose_array("pose_after", pose_after))
        self.predict(d, dtheta, dt_s)
        return d, dtheta

    def predict_command(self, v_mps: float, w_radps: float, dt_s: float) -> None:
        """Predict with the command (v, w) held for ``dt_s``:  d = v dt,  dtheta = w dt."""
        dt = nonnegative_float("dt_s", dt_s)
        self.predict(finite_float("v_mps", v_mps) * dt, finite_float("w_radps", w_radps) * dt, dt)

    # ----- update ------------------------------------------------------------------------------
    def update_landmark(self, z, landmark_W, lidar_offset_R=(0.0, 0.0)) -> None:
        """Update with one range-bearing measurement ``z`` = [r, b] of the post at ``landmark_W``."""
        self.update_landmarks(np.reshape(z, (1, 2)), np.reshape(landmark_W, (1, 2)), lidar_offset_R)

    def update_landmarks(self, z, landmarks_W, lidar_offset_R=(0.0, 0.0)) -> None:
        """Update with k range-bearing measurements ``z`` (k, 2) of the posts at ``landmarks_W`` (k, 2), at once.

        One filterpy update with the k pairs stacked: z = [r_1, b_1, ..., r_k, b_k],
        h(x) (2k,) and H (2k, 3) stacked alike, R block-diagonal (each post's noise is its own).
        """
        z = np.asarray(z, dtype=float).reshape(-1, 2)
        landmarks_W = np.asarray(landmarks_W, dtype=float).reshape(-1, 2)
        if z.shape != landmarks_W.shape:
            raise ConfigError(f"z and landmarks_W must have one row per post, got shapes {z.shape} and {landmarks_W.shape}")
        self._update_stacked(z, *range_bearing_model(self._filter.x, landmarks_W, lidar_offset_R))

    def _update_stacked(self, z: np.ndarray, h: np.ndarray, H: np.ndarray) -> None:
        """filterpy's update with k posts stacked: z and h (k, 2), H (k, 2, 3), all at the current x.

        filterpy evaluates ``HJacobian`` and ``Hx`` at its x before the update, where h and H were
        taken, so they are handed over as made (association needed them for every post already).
        """
        k = len(z)
        R = self._R_stacked.get(k)
        if R is None:  # block-diagonal, R_landmark = diag(sigma_r^2, sigma_b^2) per post
            R = self._R_stacked[k] = np.diag(np.tile(np.diag(self.noise.R_landmark), k))
        H_stacked, h_stacked = H.reshape(-1, 3), h.reshape(-1)
        self._filter.update(
            z.reshape(-1),
            HJacobian=lambda x: H_stacked,
            Hx=lambda x: h_stacked,
            R=R,
            residual=residual_range_bearing,
        )
        self._filter.x[2] = wrap_angle(self._filter.x[2])

    def update_scan(self, scan: Scan, detections: Detections | None = None) -> list[Match]:
        """Find posts in ``scan``, pair them with the map, and update with every pair at once (``update_landmarks``).

        ``detections``: the posts already found in this very scan, to skip finding them again.
        """
        if self.landmarks is None:
            return []
        if detections is None:
            detections = detect_landmarks(scan, self.detection_radius_m)
        offset = tuple(scan.lidar_offset_R)
        matches: list[Match] = []
        if len(detections):
            # h and H of every post at the predicted pose: for the gate, then the matched ones for the update
            x, posts_W = self._filter.x, self.landmarks.positions_W
            h, H = range_bearing_model(x, posts_W, offset)
            matches = associate(x, self._filter.P, detections, self.landmarks, self._R_landmark, self.gate, offset, predicted=(h, H))
        if matches:
            rows = [match.landmark for match in matches]
            self._update_stacked(detections.z.take([match.detection for match in matches], axis=0), h.take(rows, axis=0), H.take(rows, axis=0))
        self.last_detections, self.last_matches = detections, matches
        return matches

    def update_yaw(self, yaw_rad: float) -> None:
        """Update with an IMU yaw. The first call fixes the IMU's offset to the map: yaw_offset = theta - yaw."""
        yaw = finite_float("yaw_rad", yaw_rad)
        if self._yaw_offset_rad is None:
            self._yaw_offset_rad = wrap_angle(self._filter.x[2] - yaw)
            return
        self._filter.update(
            np.array([yaw]),
            HJacobian=yaw_jacobian,
            Hx=yaw_measurement,
            R=self.noise.R_yaw,
            args=(self._yaw_offset_rad,),
            hx_args=(self._yaw_offset_rad,),
            residual=residual_angle,
        )
        self._filter.x[2] = wrap_angle(self._filter.x[2])

    # ----- the run() estimator hook ----------------------------------------------------------------
    def __call__(self, obs, sent, detections: Detections | None = None) -> np.ndarray:
        """One control step: predict to now, update with a new scan (and the IMU), return the pose.

        ``sent`` is the command just sent; it drives the *next* prediction when motion="command".
        A scan is used once (by its stamp), at its own time: a revolution that ended during
        this step (an LDS-02's, whose revolutions do not keep step with the loop) splits the
        step's prediction there, predict to the scan, update, predict on to now; an older one
        is applied now. ``detections``: the posts already found in ``obs.scan`` (a rerun passes them on).
        """
        return self._step(obs, sent, detections)

    def _step(self, obs, sent, detections: Detections | None) -> np.ndarray:
        t = float(obs.t_s)
        scan = obs.scan
        new_scan = self.landmarks is not None and scan.stamp_s > self._last_scan_stamp_s
        before = after = None  # the step's prediction, split where the scan's revolution ended
        if self._last_t_s is not None:
            dt = max(0.0, t - self._last_t_s)
            if self.motion == "odometry":
                d, dtheta = arc_from_poses(pose_array("pose_before", self._last_odometry_pose), pose_array("pose_after", obs.odometry.pose))
            else:
                d, dtheta = self._last_command[0] * dt, self._last_command[1] * dt
            # the share of this step before the scan's revolution ended: 1 when it ended now (or before the step);
            # a scan stamped within a nanosecond of now is now (the LDS-01's on the simulator: k * 0.2 s against a sum of 0.1 s steps)
            before_scan = 1.0
            if new_scan and self._last_t_s < scan.stamp_s < t - _SAME_MOMENT_S:
                before_scan = (scan.stamp_s - self._last_t_s) / dt
            # an arc of constant curvature split at a fraction f: the first part is (f d, f dtheta)
            before = (before_scan * d, before_scan * dtheta, before_scan * dt)
            if before_scan < 1.0:
                after_scan = 1.0 - before_scan
                after = (after_scan * d, after_scan * dtheta, after_scan * dt)
        posts = None
        if new_scan:
            self._last_scan_stamp_s = scan.stamp_s
            if detections is None:
                detections = detect_landmarks(scan, self.detection_radius_m)
            posts = (scan, detections)
        step = _Step(t, before, posts, after, obs.imu.yaw_rad if self.use_imu else None)
        self._apply(step)
        self._last_t_s = t
        self._last_odometry_pose = np.array(obs.odometry.pose, dtype=float)
        self._last_command = (float(sent[0]), float(sent[1]))
        self.inputs.append((obs, sent, detections if new_scan else None))
        self._steps.append(step)
        return self.x

    def _apply(self, step: _Step) -> None:
        """One step as planned from its inputs: predict, update with the scan's posts, predict on, the IMU."""
        if step.before is not None:
            self._predict(*step.before)
        n_used = len(self.update_scan(*step.posts)) if step.posts is not None else 0
        if step.after is not None:
            self._predict(*step.after)
        if step.yaw_rad is not None:
            self.update_yaw(step.yaw_rad)
        self.history.append(step.t_s, self._filter.x, self._filter.P, n_used)

    def rerun(self, noise: EkfNoise | None = None, *, motion: str | None = None) -> Ekf:
        """A new filter with ``noise`` (default: this one's) over the same inputs as this one.

        What a tuning slider needs: when the robot steers by its odometry, its run does not
        depend on the filter, so another Q and R need only the filter run again, not the robot.
        Each scan's posts are reused as found, and each step's odometry increment as computed.
        With the same noise the result is this filter's, bit for bit. ``motion`` (default: this
        one's) filters the same run another way: from its commands, say, as a robot without
        encoders would (the IMU stays as it was: a run that did not read it has no yaw to replay).
        """
        other = Ekf(
            self.start_pose,
            self.landmarks,
            self.noise if noise is None else noise,
            motion=self.motion if motion is None else motion,
            use_imu=self.use_imu,
            detection_radius_m=self.detection_radius_m,
        )
        if other.motion != self.motion:  # other predictions: the steps planned anew from the inputs
            for obs, sent, detections in self.inputs:
                other._step(obs, sent, detections)
            return other
        # the steps were planned from the inputs alone (what to predict, which scan's posts to update with):
        # only the filter's arithmetic depends on the noise
        for step in self._steps:
            other._apply(step)
        other.inputs, other._steps = list(self.inputs), list(self._steps)
        other._last_scan_stamp_s, other._last_t_s = self._last_scan_stamp_s, self._last_t_s
        other._last_odometry_pose, other._last_command = self._last_odometry_pose, self._last_command
        return other
