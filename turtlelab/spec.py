"""TurtleBot3 Burger, LDS-01 and LDS-02 numbers, and the velocity limits every command passes through.

Sources: the ROBOTIS e-Manual specification page, the turtlebot3 description and bringup
parameters, the LD08 driver (ROBOTIS-GIT/ld08_driver) for the LDS-02, and the lab report this course grew from (which derated the robot to
0.16 m/s and 2.5 rad/s "to avoid uncertainties").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ._validate import finite_float, instance_of, positive_float
from .errors import ConfigError, unknown_name_error

__all__ = ["Limits", "SPEC_MAX_LINEAR_MPS", "SPEC_MAX_ANGULAR_RADPS", "RobotSpec", "LidarSpec", "BURGER", "LDS01", "LDS02", "LIDARS", "lidar_named", "given_lidar", "modelled_lidar", "LAB_LIMITS", "SPEC_LIMITS"]


# the Burger's spec sheet (ROBOTIS e-Manual): the top speeds a Limits may ask for by default
SPEC_MAX_LINEAR_MPS = 0.22
SPEC_MAX_ANGULAR_RADPS = 2.84
# beyond_spec=True lifts the spec check up to this factor: anything faster is a typo, not a robot
BEYOND_SPEC_FACTOR = 100.0


@dataclass(frozen=True)
class Limits:
    """Velocity limits of a differential-drive robot.

    ``clamp`` first limits the body velocities the way the report does,
    ``|v| <= max_linear_mps`` and ``|w| <= max_angular_radps``, then scales (v, w) down
    together until neither wheel is faster than ``max_wheel_mps``. Scaling both keeps the
    curvature w / v, so a clamped command still drives the intended arc, only slower.

    ``max_wheel_mps`` defaults to the larger of the two body limits expressed at the wheel,
    ``max(max_linear_mps, max_angular_radps * half_track_m)``.

    The body limits may not exceed the Burger's spec sheet, 0.22 m/s and 2.84 rad/s: a
    faster simulated robot needs ``beyond_spec=True`` (up to 100 times the spec), and a real
    Burger's firmware caps its speed anyway. The wheel limit can only slow a command
    further, so it is not held to the spec.
    """

    max_linear_mps: float = 0.16
    max_angular_radps: float = 2.5
    half_track_m: float = 0.080
    max_wheel_mps: float | None = None
    beyond_spec: bool = field(default=False, kw_only=True)

    def __post_init__(self):
        if not isinstance(self.beyond_spec, bool):
            raise ConfigError(f"beyond_spec must be True or False, got {self.beyond_spec!r}")
        for name, spec_max, unit in (("max_linear_mps", SPEC_MAX_LINEAR_MPS, "m/s"), ("max_angular_radps", SPEC_MAX_ANGULAR_RADPS, "rad/s")):
            value = positive_float(name, getattr(self, name))
            object.__setattr__(self, name, value)
            if value > BEYOND_SPEC_FACTOR * spec_max:
                raise ConfigError(f"{name} must be at most {BEYOND_SPEC_FACTOR:g} times the Burger's {spec_max:g} {unit}, got {value!r}")
            if value > spec_max and not self.beyond_spec:
                raise ConfigError(
                    f"{name} must be at most the Burger's spec-sheet {spec_max:g} {unit}, got {value!r}; "
                    "for a faster simulated robot pass beyond_spec=True"
                )
        object.__setattr__(self, "half_track_m", positive_float("half_track_m", self.half_track_m))
        if self.max_wheel_mps is None:
            derived = max(self.max_linear_mps, self.max_angular_radps * self.half_track_m)
            object.__setattr__(self, "max_wheel_mps", derived)
        object.__setattr__(self, "max_wheel_mps", positive_float("max_wheel_mps", self.max_wheel_mps))

    def clamp(self, v_mps: float, w_radps: float) -> tuple[float, float]:
        """(v, w) limited to this envelope; inputs must already be finite."""
        v = min(max(v_mps, -self.max_linear_mps), self.max_linear_mps)
        w = min(max(w_radps, -self.max_angular_radps), self.max_angular_radps)
        # wheel surface speeds: r*phi_r = v + L*w, r*phi_l = v - L*w
        fastest_wheel = abs(v) + self.half_track_m * abs(w)
        if fastest_wheel > self.max_wheel_mps:
            scale = self.max_wheel_mps / fastest_wheel
            v, w = v * scale, w * scale
        return v, w

    def allows(self, v_mps: float, w_radps: float, tol: float = 1e-9) -> bool:
        """True when (v, w) lies inside the envelope (up to ``tol``)."""
        return (
            abs(v_mps) <= self.max_linear_mps + tol
            and abs(w_radps) <= self.max_angular_radps + tol
            and abs(v_mps) + self.half_track_m * abs(w_radps) <= self.max_wheel_mps + tol
        )


@dataclass(frozen=True)
class LidarSpec:
    """A 2D LiDAR: beam geometry, range window and the accuracy band of its datasheet.

    Beam i points at ``angle_min_rad + i * angle_increment_rad`` in the sensor frame,
    counter-clockwise from forward. The simulator draws range noise with a standard
    deviation of half the datasheet's accuracy band (the band read as +-2 sigma).

    A LiDAR whose revolutions are not all alike (the LDS-02) says so in three fields; the
    simulator draws each revolution from them (``turtlelab.sim.lidar``):
      beams_per_revolution   (lo, hi): each revolution holds a whole number of beams in it,
                             spread over the full turn; None: always ``n_beams`` at ``angle_increment_rad``
      rate_range_hz          (lo, hi): each unit turns at its own rate in it, and each revolution
                             wobbles by ``rate_wobble`` (a fraction) around that, staying inside;
                             None: always ``rate_hz``
      header_range_m         (range_min, range_max) as the ROS driver writes them in each
                             LaserScan, when it does not write the sensor's window (the LD08's
                             driver writes 0-100 m); None: the window
    ``header_angle_max_rad`` is the LaserScan's angle_max as the driver writes it (the LDS-01's:
    2 pi); None: the last beam's angle (the LD08's driver: its last return's).
    ``rate_hz`` and ``n_beams`` are then the nominal values.
    """

    name: str = "LDS-01"
    n_beams: int = 360
    angle_min_rad: float = 0.0
    angle_increment_rad: float = 2.0 * math.pi / 360
    range_min_m: float = 0.12
    range_max_m: float = 3.5
    rate_hz: float = 5.0
    invalid_value: float = 0.0
    accuracy_near_m: float = 0.015
    accuracy_far_fraction: float = 0.05
    near_far_split_m: float = 0.5
    beams_per_revolution: tuple[int, int] | None = None
    rate_range_hz: tuple[float, float] | None = None
    rate_wobble: float = 0.0
    header_range_m: tuple[float, float] | None = None
    header_angle_max_rad: float | None = 2.0 * math.pi

    def __post_init__(self):
        if not (isinstance(self.n_beams, int) and self.n_beams > 0):
            raise ConfigError(f"n_beams must be a positive integer, got {self.n_beams!r}")
        if self.beams_per_revolution is not None:
            lo, hi = self.beams_per_revolution
            if not (isinstance(lo, int) and isinstance(hi, int) and 0 < lo <= hi):
                raise ConfigError(f"beams_per_revolution must be (lo, hi) whole numbers with 0 < lo <= hi, got {self.beams_per_revolution!r}")
        if self.rate_range_hz is not None:
            lo, hi = (positive_float("rate_range_hz", x) for x in self.rate_range_hz)
            if not lo <= self.rate_hz <= hi:
                raise ConfigError(f"rate_range_hz must hold rate_hz = {self.rate_hz!r}, got {self.rate_range_hz!r}")
        if not 0.0 <= finite_float("rate_wobble", self.rate_wobble) < 1.0:
            raise ConfigError(f"rate_wobble must be a fraction in [0, 1), got {self.rate_wobble!r}")
        finite_float("angle_min_rad", self.angle_min_rad)
        positive_float("angle_increment_rad", self.angle_increment_rad)
        positive_float("range_min_m", self.range_min_m)
        positive_float("rate_hz", self.rate_hz)
        if not positive_float("range_max_m", self.range_max_m) > self.range_min_m:
            raise ConfigError(f"range_max_m must exceed range_min_m, got {self.range_max_m!r}")

    @property
    def beam_angles_rad(self) -> np.ndarray:
        """(n_beams,) beam angles in the sensor frame [rad]."""
        return self.angle_min_rad + self.angle_increment_rad * np.arange(self.n_beams)

    @property
    def period_s(self) -> float:
        """Time of one revolution at the nominal rate [s]."""
        return 1.0 / self.rate_hz

    @property
    def longest_period_s(self) -> float:
        """The longest a revolution takes [s]: at the slowest rate of ``rate_range_hz`` (a steady LiDAR: ``period_s``).

        Waiting k of these holds at least k whole revolutions, whatever the unit's own rate.
        """
        return 1.0 / (self.rate_hz if self.rate_range_hz is None else self.rate_range_hz[0])

    def range_sigma_m(self, range_m: np.ndarray) -> np.ndarray:
        """Standard deviation of the range noise at each true range [m]."""
        range_m = np.asarray(range_m, dtype=float)
        band = np.where(range_m < self.near_far_split_m, self.accuracy_near_m, self.accuracy_far_fraction * range_m)
        return 0.5 * band


@dataclass(frozen=True)
class RobotSpec:
    """Geometry of a differential-drive robot, in its base frame (x forward, y left) [m]."""

    name: str = "TurtleBot3 Burger"
    wheel_radius_m: float = 0.033
    half_track_m: float = 0.080  # wheel separation 0.160 m; the report's L = 79 mm
    radius_m: float = 0.105
    # footprint polygon, counter-clockwise; the ROBOTIS navigation footprint of the Burger
    footprint_m: tuple[tuple[float, float], ...] = (
        (-0.105, -0.105),
        (0.041, -0.105),
        (0.041, 0.105),
        (-0.105, 0.105),
    )
    lidar_offset_R: tuple[float, float] = (-0.032, 0.0)  # the LiDAR (base_scan) in the robot frame R (base_link) [m], behind the axle
    spec_limits: Limits = field(default_factory=lambda: Limits(SPEC_MAX_LINEAR_MPS, SPEC_MAX_ANGULAR_RADPS, 0.080))

    @property
    def footprint(self) -> np.ndarray:
        """(k, 2) footprint polygon in the robot frame [m]."""
        return np.array(self.footprint_m, dtype=float)

    @cached_property
    def bounding_radius_m(self) -> float:
        """Radius of the smallest origin-centred circle holding the footprint [m]."""
        return float(np.max(np.hypot(*self.footprint.T)))


BURGER = RobotSpec()
"""The TurtleBot3 Burger."""

LDS01 = LidarSpec()
"""The LDS-01 LiDAR of the Burger (until about 2022): 360 beams at 1 deg, 0.12-3.5 m, 5 Hz, invalid = 0.0."""

LDS02 = LidarSpec(
    name="LDS-02",
    n_beams=250,  # nominal; 240-260 from one revolution to the next
    angle_min_rad=0.0,
    angle_increment_rad=2.0 * math.pi / 250,
    range_min_m=0.16,
    range_max_m=8.0,
    rate_hz=5.5,  # nominal; each unit its own in 5-6 Hz, each revolution a little off it
    invalid_value=math.nan,
    accuracy_near_m=0.010,  # +-10 mm at 0.16-0.3 m
    accuracy_far_fraction=0.03,  # +-3 % at 0.3-6 m (the datasheet stops at 6 m; kept beyond)
    near_far_split_m=0.3,
    beams_per_revolution=(240, 260),
    rate_range_hz=(5.0, 6.0),
    rate_wobble=0.02,
    header_range_m=(0.0, 100.0),  # the LD08 driver's LaserScan header, whatever the sensor's window
    header_angle_max_rad=None,  # the LD08 driver writes its last return's angle
)
"""The LDS-02 (LD08) LiDAR of the Burger (since about 2022): 240-260 beams a revolution, 0.16-8.0 m, 5-6 Hz, invalid = NaN."""

LIDARS = {"lds01": LDS01, "lds02": LDS02}
"""The Burger's LiDARs by name, as ``lidar=`` takes them."""


def lidar_named(name) -> LidarSpec:
    """The LidarSpec called ``name`` ("lds01" or "lds02"; any case, "LDS-02" too), or a LidarSpec as it is.

    An unknown name is a ConfigError naming the argument ``lidar``, the value and the allowed names.
    """
    if isinstance(name, LidarSpec):
        return name
    key = name.strip().lower().replace("-", "") if isinstance(name, str) else name
    if not (isinstance(key, str) and key in LIDARS):
        raise unknown_name_error("lidar", name, LIDARS)
    return LIDARS[key]

def given_lidar(lidar) -> LidarSpec | None:
    """A scan consumer's ``lidar=`` checked: a LidarSpec, or None for the robot's own (``modelled_lidar``)."""
    return None if lidar is None else instance_of("lidar", lidar, LidarSpec, "turtlelab.LidarSpec")


def modelled_lidar(given: LidarSpec | None, obs=None) -> LidarSpec:
    """The LiDAR whose noise a scan consumer models: the one ``given``, else the one the robot
    says it carries (``obs.lidar``), else the LDS-01."""
    return given or getattr(obs, "lidar", None) or LDS01


SPEC_LIMITS = BURGER.spec_limits
"""The Burger's spec-sheet limits: 0.22 m/s, 2.84 rad/s."""

LAB_LIMITS = Limits(0.16, 2.5, BURGER.half_track_m)
"""The report's derated lab limits, the default for every robot: 0.16 m/s, 2.5 rad/s."""
