"""Simulator only: run a parking method on a world, judge it on ground truth, sweep perturbed scenarios.

Both methods are judged the same way, on the true pose the simulator knows:

- parked: every corner of the footprint lies inside the bay's clear area (``Bay.contains``);
- no collision: the trace recorded no "collision" event;
- heading: |theta - bay heading| <= ``heading_tol_rad`` at the end.

Also reported: the smallest gap between the footprint and anything over the run
(``footprint_clearance_m``), the final position error, the divergence from the desired path
(the report's method) and the run's duration.

A sweep moves the bay and the obstacles by a few centimetres and changes the noise seed,
case by case. Cases are independent, so they run in parallel processes when ``workers`` > 1.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace

import numpy as np

from .._validate import nonnegative_float
from ..errors import ConfigError, unknown_name_error
from ..frames import robot_to_world, wrap_angle
from ..parking import BayParker, ReportParker, path_divergence_m, report_path
from ..run import Trace, run
from ..offsets import SearchBox
from ..spec import BURGER, RobotSpec
from ..footprint import footprint_clearance_m
from ..shapes import Box, Circle
from .robot import SimRobot
from ..world import World, load_world

__all__ = [
    "HEADING_TOL_RAD",
    "ParkingOutcome",
    "judge_parking",
    "METHODS",
    "run_parking",
    "perturbed_world",
    "SweepResult",
    "sweep",
]

HEADING_TOL_RAD = math.radians(10.0)
"""Final heading tolerance of a successful park: 10 degrees."""

METHODS = ("report", "report-proportional", "bay")
"""The parking methods: the report's with constant or proportional offsets, and ours."""


@dataclass(frozen=True)
class ParkingOutcome:
    """How one parking run ended, judged on ground truth."""

    method: str
    parked: bool  # footprint inside the bay
    collided: bool
    heading_error_rad: float
    position_error_m: float  # from the bay's parked pose
    min_clearance_m: float  # smallest footprint gap to anything over the run
    max_divergence_m: float  # from the desired path (NaN when the method has none)
    duration_s: float
    finished: bool  # the controller said it was done (no timeout)
    heading_tol_rad: float = HEADING_TOL_RAD

    @property
    def success(self) -> bool:
        return self.parked and not self.collided and abs(self.heading_error_rad) <= self.heading_tol_rad

    def row(self) -> dict:
        """The outcome as a flat dict (a table row), angles in degrees, lengths in cm."""
        return {
            "method": self.method,
            "success": self.success,
            "parked": self.parked,
            "collided": self.collided,
            "heading_err_deg": math.degrees(self.heading_error_rad),
            "position_err_cm": 100 * self.position_error_m,
            "min_clearance_cm": 100 * self.min_clearance_m,
            "max_divergence_cm": 100 * self.max_divergence_m,
            "duration_s": self.duration_s,
        }


def footprint_in_bay(bay, pose_WR, spec: RobotSpec = BURGER) -> bool:
    """True when every footprint corner at ``pose_WR`` lies inside the bay's clear area."""
    return bool(np.all(bay.contains(robot_to_world(spec.footprint, pose_WR))))


def judge_parking(
    trace: Trace,
    world: World,
    *,
    bay: str = "P",
    method: str = "",
    desired_path=None,
    heading_tol_rad: float = HEADING_TOL_RAD,
    spec: RobotSpec = BURGER,
) -> ParkingOutcome:
    """Judge a finished run on its ground truth (needs a simulator trace)."""
    if bay not in world.bays:
        raise unknown_name_error(f"bay of world {world.name!r}", bay, world.bays)
    truth = trace.truth
    if not len(truth) or not np.all(np.isfinite(truth)):
        raise ConfigError("judge_parking needs a trace with ground truth at every step (a simulator run)")
    target = world.bays[bay]
    final = truth[-1]
    # every 2nd row is enough: at 0.16 m/s the robot moves 1.6 cm per 0.1 s step
    clearance = min(footprint_clearance_m(world, pose, spec) for pose in truth[::2])
    clearance = min(clearance, footprint_clearance_m(world, final, spec))
    divergence = float(np.max(path_divergence_m(desired_path, truth[:, :2]))) if desired_path is not None else math.nan
    return ParkingOutcome(
        method=method,
        parked=footprint_in_bay(target, final, spec),
        collided=trace.collided,
        heading_error_rad=wrap_angle(final[2] - target.heading_rad),
        position_error_m=float(np.hypot(*(final[:2] - np.asarray(target.center_W)))),
        min_clearance_m=float(clearance),
        max_divergence_m=divergence,
        duration_s=trace.duration_s,
        finished=bool(trace.events_of("done")),
        heading_tol_rad=heading_tol_rad,
    )


def make_parker(method: str, nominal: World, *, bay: str = "P", box: SearchBox = SearchBox()):
    """The controller of ``method`` for a world whose map is ``nominal`` (the robot's prior)."""
    target = nominal.bays[bay]
    if method in ("report", "report-proportional"):
        rule = "proportional" if method == "report-proportional" else "constant"
        return ReportParker(report_path(nominal.start_pose, target.pose), box=box, rule=rule)
    if method == "bay":
        return BayParker(target.pose, target.size_m)
    raise unknown_name_error("parking method", method, METHODS)


def run_parking(
    method: str,
    world: World | str = "parking",
    *,
    seed: int | None = 0,
    nominal: World | str | None = None,
    noise=True,
    bay: str = "P",
    box: SearchBox = SearchBox(),
    max_time_s: float = 60.0,
) -> tuple[Trace, ParkingOutcome, object]:
    """Run ``method`` in ``world`` (the truth) with the map ``nominal`` (default: the same world).

    Returns (trace, outcome, controller); the controller keeps what it decided on the way.
    """
    world = world if isinstance(world, World) else load_world(world)
    nominal = world if nominal is None else nominal if isinstance(nominal, World) else load_world(nominal)
    parker = make_parker(method, nominal, bay=bay, box=box)
    robot = SimRobot(world, seed=seed, noise=noise)

    # a touch already fails the park: end the run there rather than push on to the timeout
    trace = run(robot, parker, dt_s=0.1, max_time_s=max_time_s, stop_on_collision=True)
    desired = parker.path if isinstance(parker, ReportParker) else None
    return trace, judge_parking(trace, world, bay=bay, method=method, desired_path=desired), parker


def perturbed_world(world: World, rng: np.random.Generator, *, shift_m: float = 0.03, bay: str = "P") -> World:
    """``world`` with its boxes, circles and the bay each moved by up to +-``shift_m`` in x and y."""
    shift_m = nonnegative_float("shift_m", shift_m)

    def moved(center):
        dx, dy = rng.uniform(-shift_m, shift_m, size=2)
        return (center[0] + dx, center[1] + dy)

    boxes = tuple(Box(moved(b.center_W), b.size_m, b.heading_rad) for b in world.boxes)
    circles = tuple(Circle(moved(c.center_W), c.radius_m) for c in world.circles)
    bays = dict(world.bays)
    bays[bay] = replace(world.bays[bay], center_W=moved(world.bays[bay].center_W))
    return replace(world, boxes=boxes, circles=circles, bays=bays, name=f"{world.name} (perturbed)")


def _run_case(args) -> list[dict]:
    """One sweep case: every method on one perturbed world with one noise seed."""
    index, base_seed, methods, shift_m, world_name = args
    nominal = load_world(world_name)
    rng = np.random.default_rng([base_seed, index])
    world = perturbed_world(nominal, rng, shift_m=shift_m)
    rows = []
    for method in methods:
        _, outcome, _ = run_parking(method, world, seed=int(rng.integers(2**31)), nominal=nominal)
        rows.append({"case": index, **outcome.row()})
    return rows


@dataclass(frozen=True)
class SweepResult:
    """Rows of a sweep (one per case and method) and each method's success rate."""

    rows: list[dict]
    methods: tuple[str, ...]

    def success_rate(self, method: str) -> float:
        rows = [r for r in self.rows if r["method"] == method]
        if not rows:
            raise unknown_name_error("method in this sweep", method, self.methods)
        return sum(r["success"] for r in rows) / len(rows)

    def summary(self) -> list[dict]:
        """Per method: cases, success rate, collisions, worst clearance and heading error."""
        table = []
        for method in self.methods:
            rows = [r for r in self.rows if r["method"] == method]
            table.append(
                {
                    "method": method,
                    "cases": len(rows),
                    "success_rate": self.success_rate(method),
                    "collisions": sum(r["collided"] for r in rows),
                    "parked": sum(r["parked"] for r in rows),
                    "min_clearance_cm": min(r["min_clearance_cm"] for r in rows),
                    "max_heading_err_deg": max(abs(r["heading_err_deg"]) for r in rows),
                    "max_position_err_cm": max(r["position_err_cm"] for r in rows),
                }
            )
        return table


def sweep(
    n_cases: int = 50,
    *,
    methods: tuple[str, ...] = ("report", "bay"),
    seed: int = 0,
    shift_m: float = 0.03,
    world: str = "parking",
    workers: int | None = 1,
    progress: Callable[[int, int], None] | None = None,
) -> SweepResult:
    """Run every method on ``n_cases`` perturbed copies of ``world``.

    workers: 1 runs the cases here, one after the other; more (or None: one per CPU) runs
    them in parallel processes. ``progress(done, total)`` is called after each case.
    The result does not depend on ``workers``: case i always uses the same world and seed.
    """
    if not (isinstance(n_cases, int) and n_cases > 0):
        raise ConfigError(f"n_cases must be a positive integer, got {n_cases!r}")
    for method in methods:
        if method not in METHODS:
            raise unknown_name_error("parking method", method, METHODS)
    if workers is not None and not (isinstance(workers, int) and workers >= 1):
        raise ConfigError(f"workers must be None or an integer >= 1, got {workers!r}")
    jobs = [(i, seed, tuple(methods), shift_m, world) for i in range(n_cases)]
    rows: list[dict] = []

    def collect(done, case_rows):
        rows.extend(case_rows)
        if progress is not None:
            progress(done, n_cases)

    if workers == 1:
        for done, job in enumerate(jobs, 1):
            collect(done, _run_case(job))
    else:
        import multiprocessing

        # "spawn": a clean interpreter per worker, safe inside a Jupyter kernel's threads
        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            for done, case_rows in enumerate(pool.map(_run_case, jobs), 1):
                collect(done, case_rows)
    rows.sort(key=lambda r: (r["case"], methods.index(r["method"])))
    return SweepResult(rows, tuple(methods))
