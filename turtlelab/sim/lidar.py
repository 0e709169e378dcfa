"""The simulated LiDAR's revolutions: how many beams each one holds, where they point, how long it takes.

The LDS-01 turns at a steady 5 Hz with 360 beams 1 deg apart, so every revolution is the
same and nothing is drawn. The LDS-02 (LD08) is not as steady: its driver packs each
revolution's returns into however many beams that turn gave (about 240-260), with the first
beam where the turn's first return fell, and its rate differs from unit to unit and drifts
a little from turn to turn. For a ``LidarSpec`` with ``beams_per_revolution`` and
``rate_range_hz`` (see ``turtlelab.spec``), revolution k is drawn as

    n_k        uniform integer in [lo, hi]                       beams in the turn
    increment  2 pi / n_k                                        so the n_k beams span the full turn
    angle_min  uniform in [0, increment)                         the first beam's angle
    f_k        f_unit (1 + u_k),  u_k uniform in [-wobble, wobble], clipped to [f_lo, f_hi]
    period_k   1 / f_k

with ``f_unit`` drawn once per robot, uniform in [f_lo, f_hi], as every unit has its own.
Beam i of revolution k points at angle_min + i increment, i = 0 .. n_k - 1.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..spec import LidarSpec

__all__ = ["Revolution", "RevolutionSource"]


class Revolution(NamedTuple):
    """One LiDAR revolution's geometry and timing."""

    n_beams: int
    angle_min_rad: float
    angle_increment_rad: float
    period_s: float

    @property
    def beam_angles_rad(self) -> np.ndarray:
        """(n_beams,) beam angles in the sensor frame [rad]: angle_min + i * increment."""
        return self.angle_min_rad + self.angle_increment_rad * np.arange(self.n_beams)


class RevolutionSource:
    """The revolutions of one robot's ``lidar``, drawn from ``rng`` (its own generator) in turn.

    A steady LiDAR (no ``beams_per_revolution``, no ``rate_range_hz``) draws nothing: every
    revolution is ``lidar``'s own beams at ``lidar.rate_hz``.
    """

    def __init__(self, lidar: LidarSpec, rng: np.random.Generator):
        self.lidar, self._rng = lidar, rng
        self.steady = lidar.beams_per_revolution is None and lidar.rate_range_hz is None
        self._fixed = Revolution(lidar.n_beams, lidar.angle_min_rad, lidar.angle_increment_rad, lidar.period_s)
        # this unit's own rate: drawn once, as every unit turns at its own speed
        self.unit_rate_hz = lidar.rate_hz if lidar.rate_range_hz is None else float(rng.uniform(*lidar.rate_range_hz))

    def next(self) -> Revolution:
        """The next revolution (the same one every time for a steady LiDAR)."""
        if self.steady:
            return self._fixed
        lidar, rng = self.lidar, self._rng
        if lidar.beams_per_revolution is None:
            n, angle_min, increment = self._fixed[:3]
        else:
            lo, hi = lidar.beams_per_revolution
            n = int(rng.integers(lo, hi, endpoint=True))
            increment = 2.0 * math.pi / n
            angle_min = float(rng.uniform(0.0, increment))
        rate_hz = self.unit_rate_hz
        if lidar.rate_range_hz is not None:
            rate_hz = rate_hz * (1.0 + float(rng.uniform(-lidar.rate_wobble, lidar.rate_wobble)))
            rate_hz = min(max(rate_hz, lidar.rate_range_hz[0]), lidar.rate_range_hz[1])
        return Revolution(n, angle_min, increment, 1.0 / rate_hz)
