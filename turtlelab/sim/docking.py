"""Simulator only: docking scenarios, perturbed like the parking sweep, judged on ground truth.

Scenario ``index`` (seeded by ``[seed, index]``, so it repeats exactly):

- the parking world with its obstacles and bay moved by up to +-3 cm (``perturbed_world``);
- the robot starts where an approach would leave it, by the map: facing the nominal bay,
  its front 0.25 m before the entrance, off by up to +-3 cm along, +-8 cm across and +-12 deg;
- a new noise seed.

A run ends when the docking step returns None, stands still for 2 s without doing so, hits
something, or after 20 s. It is judged like a park (``judge_parking``) and, on top, the
step must have said it was done. The failure is told in words: which wall was hit and where,
how far the footprint is outside the bay, "timed out", "stood still".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..docking import Docker, DockStep
from ..frames import compose, relative_pose, robot_to_world
from ..run import Trace, run
from ..spec import BURGER
from ..world import World, load_world
from .parking import ParkingOutcome, judge_parking, perturbed_world
from .robot import SimRobot

__all__ = ["DockingScenario", "docking_scenario", "DockingRun", "run_docking", "MAX_TIME_S"]

MAX_TIME_S = 20.0
PREDOCK_GAP_M = 0.25


@dataclass(frozen=True)
class DockingScenario:
    world: World  # the truth (perturbed)
    nominal: World  # the map the robot has
    start_W: np.ndarray  # (3,) true start pose
    seed: int  # the simulator's noise seed


def docking_scenario(index: int, *, seed: int = 0, world: str = "parking", bay: str = "P") -> DockingScenario:
    """Docking scenario ``index``: a perturbed world, a start in front of the bay, a noise seed."""
    nominal = load_world(world)
    rng = np.random.default_rng([seed, index])
    truth = perturbed_world(nominal, rng, shift_m=0.03, bay=bay)
    target = nominal.bays[bay]
    front_m = float(BURGER.footprint[:, 0].max())
    dx, dy, dtheta = rng.uniform(-0.03, 0.03), rng.uniform(-0.08, 0.08), rng.uniform(-math.radians(12), math.radians(12))
    start = compose(target.pose, [-(0.5 * target.size_m[0] + PREDOCK_GAP_M + front_m) + dx, dy, dtheta])
    return DockingScenario(truth, nominal, start, int(rng.integers(2**31)))


@dataclass(frozen=True)
class DockingRun:
    """One docking run: the trace, the park's outcome, the controller, and the verdict in words."""

    scenario: DockingScenario
    trace: Trace
    outcome: ParkingOutcome
    docker: Docker
    success: bool
    kind: str  # "" on success, else e.g. "collision-back", "outside-entrance", "stalled"
    words: str


def run_docking(step: DockStep, scenario: DockingScenario | int = 0, *, bay: str = "P", noise=True) -> DockingRun:
    """Dock with ``step`` on ``scenario`` (an index or a DockingScenario) and judge the run."""
    if not isinstance(scenario, DockingScenario):
        scenario = docking_scenario(scenario, bay=bay)
    target = scenario.nominal.bays[bay]
    docker = Docker(step, target.pose, target.size_m)
    robot = SimRobot(scenario.world, start=scenario.start_W, seed=scenario.seed, noise=noise)
    trace = run(robot, docker, dt_s=0.1, max_time_s=MAX_TIME_S, stop_on_collision=True)
    outcome = judge_parking(trace, scenario.world, bay=bay, method="docking")
    kind, words = _verdict(trace, outcome, docker, scenario.world.bays[bay])
    return DockingRun(scenario, trace, outcome, docker, kind == "", kind, words)


def _verdict(trace: Trace, outcome: ParkingOutcome, docker: Docker, bay) -> tuple[str, str]:
    """(kind, words) of a run: ("", "parked ...") on success."""
    if outcome.collided:
        event = trace.events_of("collision")[0]
        pose = np.asarray(event.detail["pose"], dtype=float)
        return _collision(pose, bay, event.stamp_s)
    if docker.stalled:
        return "stalled", f"stood still for {docker.still_s:.0f} s without returning None (return None once parked)"
    if trace.events_of("timeout"):
        return "timeout", f"timed out after {MAX_TIME_S:.0f} s, never returned None"
    if not outcome.parked:
        out_m, where = _outside(trace.truth[-1], bay)
        return f"outside-{where}", f"stopped with the footprint outside the bay by {100 * out_m:.1f} cm ({'short of the entrance' if where == 'entrance' else 'over a side'})"
    if not outcome.success:
        return "heading", f"parked at {abs(math.degrees(outcome.heading_error_rad)):.0f} deg from the bay's heading ({math.degrees(outcome.heading_tol_rad):.0f} deg allowed)"
    return "", f"parked, {100 * outcome.position_error_m:.1f} cm from the bay's centre"


def _corners_in_bay(pose_WR, bay) -> np.ndarray:
    """(k, 2) footprint corners in the bay frame B (x into the bay, origin at its centre)."""
    corners_W = robot_to_world(BURGER.footprint, pose_WR)
    return np.array([relative_pose(bay.pose, [x, y, 0.0])[:2] for x, y in corners_W])


def _collision(pose_WR, bay, t_s: float) -> tuple[str, str]:
    q = _corners_in_bay(pose_WR, bay)
    depth, width = bay.size_m
    # which wall the footprint reached: the one it overlaps most
    over = {"back": q[:, 0].max() - 0.5 * depth, "left": q[:, 1].max() - 0.5 * width, "right": -q[:, 1].min() - 0.5 * width}
    wall = max(over, key=over.get)
    kind = "collision-back" if wall == "back" else "collision-side"
    return kind, f"collision with the bay's {wall} wall at ({pose_WR[0]:.2f}, {pose_WR[1]:.2f}) m after {t_s:.1f} s"


def _outside(pose_WR, bay) -> tuple[float, str]:
    """How far [m] the footprint sticks out of the bay, and where: "entrance" or "side"."""
    q = _corners_in_bay(pose_WR, bay)
    depth, width = bay.size_m
    short = max(0.0, float(-q[:, 0].min() - 0.5 * depth))
    side = max(0.0, float(np.abs(q[:, 1]).max() - 0.5 * width), float(q[:, 0].max() - 0.5 * depth))
    return (short, "entrance") if short >= side else (side, "side")
