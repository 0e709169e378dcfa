"""The swept contact test against the end-of-step test it replaced, on bench_minute's minute.

    python benchmarks/bench_contact.py [--rounds 9]

``SimRobot`` tests the whole arc of every 10 ms step (no speed tunnels through a wall).
Its peer here is the first version, which tested the footprint only at the end of each
step and bisected the step that touched: kept below as a subclass, it shows what the
continuous test costs. Cases, each one simulated minute of bench_minute's closed loop
around the parking world's box and circle (``turtlelab.run``, noise on, LiDAR at 5 Hz):

- swept: today's ``SimRobot``;
- end of step: the same robot with the first version's contact test.

Both runs must agree bit for bit (this loop never grazes a shape between two step ends),
and the swept one must stay within 10 % of the other's time.
"""

from __future__ import annotations

import argparse
import platform

import numpy as np

import timing
from bench_minute import simulated_minute
from turtlelab.footprint import footprint_collides
from turtlelab.kinematics import integrate_pose
from turtlelab.sim import SimRobot


class EndOfStepSimRobot(SimRobot):
    """SimRobot with the first contact test: the footprint at the end of each step, bisection in the step that touches."""

    def _first_contact(self, poses, v_true, w_true, h):
        radius = self.spec.bounding_radius_m
        travel = float(np.sum(np.abs(v_true) * h + radius * np.abs(w_true) * h))
        if not self._in_contact and self._clear_by_more_than(radius + travel):
            return None
        previous = self._pose_true
        for k, pose in enumerate(poses):
            if footprint_collides(self.world, pose, self.spec):
                free, touching = 0.0, 1.0
                for _ in range(16):
                    mid = 0.5 * (free + touching)
                    if footprint_collides(self.world, integrate_pose(previous, v_true[k], w_true[k], mid * h), self.spec):
                        touching = mid
                    else:
                        free = mid
                return k, integrate_pose(previous, v_true[k], w_true[k], free * h)
            previous = pose
        return None


def minute(robot: SimRobot) -> np.ndarray:
    """bench_minute's simulated minute on ``robot``; the (n, 3) true poses of the trace."""
    return np.asarray(simulated_minute(robot)[1].truth)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=9, help="interleaved runs per case")
    args = parser.parse_args(argv)
    swept, end_of_step = SimRobot("parking", seed=1), EndOfStepSimRobot("parking", seed=1)
    assert np.array_equal(minute(swept), minute(end_of_step)), "the two contact tests disagree on this loop"
    cases = {"swept (today)": lambda: minute(swept), "end of step (first version)": lambda: minute(end_of_step)}
    samples = timing.interleaved(cases, rounds=args.rounds, calls=1)
    print(f"wall time of one simulated minute; {args.rounds} interleaved runs each; {platform.python_version()}, numpy {np.__version__}")
    print(timing.report(samples, unit="s ", scale=1.0, baseline="end of step (first version)"))
    ratio = timing.median(samples["swept (today)"]) / timing.median(samples["end of step (first version)"])
    print(f"\nswept / end of step, wall time: {ratio:.3f} (target: at most 1.10)")
    # on a shared machine the process's own CPU time moves less with the other jobs than wall time
    cpu = timing.interleaved_cpu(cases, rounds=args.rounds)
    cpu_ratio = timing.median(cpu["swept (today)"]) / timing.median(cpu["end of step (first version)"])
    print(f"swept / end of step, CPU time: {cpu_ratio:.3f} (medians {timing.median(cpu['swept (today)']):.3f} s and "
          f"{timing.median(cpu['end of step (first version)']):.3f} s)")


if __name__ == "__main__":
    main()
