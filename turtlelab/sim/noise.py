"""The simulator's noise settings: what makes odometry drift away from the truth."""

from __future__ import annotations

from dataclasses import dataclass, fields

from .._validate import nonnegative_float
from ..errors import ConfigError

__all__ = ["SimNoise"]


@dataclass(frozen=True)
class SimNoise:
    """Noise of a simulated Burger. Every field is >= 0; ``SimNoise.off()`` is a perfect robot.

    Drawn once per robot (calibration errors, as every real unit has its own):
      wheel_radius_error              relative std of each wheel's true radius against the nominal 33 mm
      half_track_error                relative std of the true half-track against the nominal 80 mm
      gyro_bias_radps                 std of the gyro's constant yaw-rate bias [rad/s]
    Drawn every internal step (10 ms):
      wheel_slip                      relative std of each wheel's ground speed (slip on the floor)
      gyro_noise_density_radps_rthz   white gyro noise density [rad/s/sqrt(Hz)]: at a step of h
                                      seconds each sample's std is density / sqrt(h)
    Drawn per beam:
      lidar_range                     scale of the LiDAR's datasheet range noise (1 = the datasheet, 0 = none)
      lidar_dropout                   probability that a beam returns nothing (reported invalid)
    """

    wheel_slip: float = 0.05
    wheel_radius_error: float = 0.005
    half_track_error: float = 0.01
    gyro_bias_radps: float = 0.001
    gyro_noise_density_radps_rthz: float = 0.002
    lidar_range: float = 1.0
    lidar_dropout: float = 0.005

    def __post_init__(self):
        for f in fields(self):
            nonnegative_float(f.name, getattr(self, f.name))
        if self.lidar_dropout > 1.0:
            raise ConfigError(f"lidar_dropout must be a probability in [0, 1], got {self.lidar_dropout!r}")

    @classmethod
    def off(cls) -> SimNoise:
        """No noise at all: odometry equals the truth and scans are exact."""
        return cls(**{f.name: 0.0 for f in fields(cls)})

    @classmethod
    def coerce(cls, value: object) -> SimNoise:
        """``True`` -> the defaults, ``False`` -> off, a SimNoise as it is."""
        if value is True:
            return cls()
        if value is False:
            return cls.off()
        if isinstance(value, cls):
            return value
        raise ConfigError(f"noise must be True, False or a turtlelab.sim.SimNoise, got {value!r}")
