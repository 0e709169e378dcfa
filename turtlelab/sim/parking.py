"""Simulator only: run a parking method on a world, judge it on ground truth, sweep perturbed scenarios.

Both methods are judged the same way, on the true pose the simulator knows:

- parked: every corner of the footprint lies inside the bay's clear area (``Bay.contains``);
- no collision: the trace recorded no "collision" event;
- heading: |theta - bay heading| <= ``heading_tol_rad`` at the end.

Also reported: the smallest gap between the footprint and anything over the run
(``footprint_clearances_m``), the final position error, the divergence from the desired path
(the report's method) and the run's duration.

A sweep draws a case per index and changes the noise seed: by default (``NARROW``, lab 06)
the bay and the obstacles off the map by a few centimetres; ``perturbation="wide"`` (``WIDE``)
varies the course as real ones vary (bay moved, turned, resized; obstacles and start moved;
the course mirrored; the map's bay off by 12 cm). Every case is checked first
(``case_problem``: the footprint fits the bay with 2 cm a side, a corridor leads to it) and
drawn again if it cannot be parked in. A failed park says why (``ParkingOutcome.failure``). Cases are independent, so they run in parallel processes when ``workers`` > 1,
or on any ``concurrent.futures.Executor`` (a Dask cluster among them: docs/grading_at_scale.md).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, replace

import numpy as np

from .._validate import nonnegative_float
from ..errors import ConfigError, unknown_name_error
from ..frames import compose, robot_to_world, wrap_angle
from ..gridplan import ClearanceGrid, NoPathError, plan_path
from ..bayparker import footprint_centre_R
from ..parking import BayParker, ReportParker, path_divergence_m, report_path
from ..run import Trace, run
from ..offsets import SearchBox
from ..spec import BURGER, RobotSpec
from ..footprint import footprint_clearances_m, footprint_rectangle, footprints_touch
from ..shapes import Wall
from .robot import SimRobot
from ..world import World, load_world

__all__ = [
    "HEADING_TOL_RAD",
    "ParkingOutcome",
    "judge_parking",
    "METHODS",
    "run_parking",
    "perturbed_world",
    "Perturbation",
    "NARROW",
    "WIDE",
    "Case",
    "perturbed_case",
    "case_problem",
    "feasible_case",
    "SweepResult",
    "sweep",
]

HEADING_TOL_RAD = math.radians(10.0)
"""Final heading tolerance of a successful park: 10 degrees."""

GIVE_UP_EVENTS = ("no fix", "no path")
"""The events a parker notes when it gives up (``BayParker``'s), each with a reason."""

METHODS = ("report", "report-proportional", "bay")
"""The parking methods: the report's with constant or proportional offsets, and ours."""


@dataclass(frozen=True)
class ParkingOutcome:
    """How one parking run ended, judged on ground truth."""

    method: str
    parked: bool  # footprint inside the bay
    collided: bool
    heading_error_rad: float
    position_error_m: float  # of the footprint's centre from the bay's centre
    min_clearance_m: float  # smallest footprint gap to anything over the run
    max_divergence_m: float  # from the desired path (NaN when the method has none)
    duration_s: float
    finished: bool  # the controller said it was done (no timeout)
    heading_tol_rad: float = HEADING_TOL_RAD
    gave_up: str = ""  # the controller's own failure event ("no fix", "no path"), if it noted one

    @property
    def success(self) -> bool:
        return self.parked and not self.collided and abs(self.heading_error_rad) <= self.heading_tol_rad

    @property
    def failure(self) -> str:
        """Why the park failed, in one word or two ("" on success): the controller's own event
        first, else "collision", "timeout", "outside the bay" or "heading"."""
        if self.success:
            return ""
        if self.gave_up:
            return self.gave_up
        if self.collided:
            return "collision"
        if not self.finished:
            return "timeout"
        return "outside the bay" if not self.parked else "heading"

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
            "failure": self.failure,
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
    clearance = float(footprint_clearances_m(world, np.vstack([truth[::2], final]), spec).min())
    divergence = float(np.max(path_divergence_m(desired_path, truth[:, :2]))) if desired_path is not None else math.nan
    return ParkingOutcome(
        method=method,
        parked=footprint_in_bay(target, final, spec),
        collided=trace.collided,
        heading_error_rad=wrap_angle(final[2] - target.heading_rad),
        position_error_m=float(np.hypot(*(robot_to_world(footprint_centre_R(spec), final) - np.asarray(target.center_W)))),
        min_clearance_m=float(clearance),
        max_divergence_m=divergence,
        duration_s=trace.duration_s,
        finished=bool(trace.events_of("done")),
        heading_tol_rad=heading_tol_rad,
        gave_up=next((e.kind for e in trace.events if e.kind in GIVE_UP_EVENTS), ""),
    )


def make_parker(method: str, nominal: World, *, bay: str = "P", box: SearchBox = SearchBox(), shift_target=None):
    """The controller of ``method`` for a world whose map is ``nominal`` (the robot's prior).

    ``shift_target``: the report's methods only, a function that shifts the point ahead on
    the path instead of the method's offset rule (``ReportParker``; lab 06's exercise 6.1).
    """
    target = nominal.bays[bay]
    if method in ("report", "report-proportional"):
        rule = "proportional" if method == "report-proportional" else "constant"
        return ReportParker(report_path(nominal.start_pose, target.pose), box=box, rule=rule, shift_target=shift_target)
    if shift_target is not None and method in METHODS:
        raise ConfigError(f"shift_target is for the report's methods ('report', 'report-proportional'), got method {method!r}")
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
    shift_target=None,
    lidar="lds01",
) -> tuple[Trace, ParkingOutcome, object]:
    """Run ``method`` in ``world`` (the truth) with the map ``nominal`` (default: the same world).

    Returns (trace, outcome, controller); the controller keeps what it decided on the way.
    ``shift_target``: see ``make_parker``; ``lidar``: the simulated robot's ("lds01" or "lds02").
    """
    world = world if isinstance(world, World) else load_world(world)
    nominal = world if nominal is None else nominal if isinstance(nominal, World) else load_world(nominal)
    parker = make_parker(method, nominal, bay=bay, box=box, shift_target=shift_target)
    robot = SimRobot(world, seed=seed, noise=noise, lidar=lidar)

    # a touch already fails the park: end the run there rather than push on to the timeout
    trace = run(robot, parker, dt_s=0.1, max_time_s=max_time_s, stop_on_collision=True)
    desired = parker.path if isinstance(parker, ReportParker) else None
    return trace, judge_parking(trace, world, bay=bay, method=method, desired_path=desired), parker


@dataclass(frozen=True)
class Perturbation:
    """One kind of sweep case: how its course differs from the world, and its truth from its map.

    The *course* is the world as built for the case, and the map the parkers get: the bay
    moved by up to +-``bay_shift_m`` in x and y and turned by up to +-``bay_turn_rad``, each
    box and circle moved by up to +-``obstacle_shift_m``, the start moved by up to
    +-``start_shift_m`` and turned by up to +-``start_turn_rad``, the course mirrored across
    the arena's long axis (with probability ``mirror``), the bay's depth and width drawn from
    ``bay_depth_m`` / ``bay_width_m`` (ranges [m], None: unchanged).

    The *truth* is the course as the robot finds it: the bay, the boxes and the circles each
    off the map by up to +-``jitter_m`` in x and y, and the bay a further ``map_bay_off_m`` at
    most, in any direction (a map measured badly). The robot knows where it starts.
    """

    name: str
    bay_shift_m: float = 0.0
    bay_turn_rad: float = 0.0
    obstacle_shift_m: float = 0.0
    start_shift_m: float = 0.0
    start_turn_rad: float = 0.0
    mirror: float = 0.0
    bay_depth_m: tuple[float, float] | None = None
    bay_width_m: tuple[float, float] | None = None
    jitter_m: float = 0.03
    map_bay_off_m: float = 0.0


NARROW = (Perturbation("jitter"),)
"""The narrow sweep of lab 06: the bay and the obstacles off the map by up to +-3 cm."""

WIDE = (
    Perturbation("jitter"),
    Perturbation("bay moved", bay_shift_m=0.15),
    Perturbation("bay turned", bay_turn_rad=math.radians(10.0)),
    Perturbation("obstacles moved", obstacle_shift_m=0.15),
    Perturbation("start moved", start_shift_m=0.10, start_turn_rad=math.radians(15.0)),
    Perturbation("mirrored", mirror=1.0),
    Perturbation("bay size", bay_depth_m=(0.19, 0.40), bay_width_m=(0.25, 0.36)),
    Perturbation("map off", map_bay_off_m=0.12),
    Perturbation(
        "all at once",
        bay_shift_m=0.15,
        bay_turn_rad=math.radians(10.0),
        obstacle_shift_m=0.15,
        start_shift_m=0.10,
        start_turn_rad=math.radians(15.0),
        mirror=0.5,
        bay_depth_m=(0.19, 0.40),
        bay_width_m=(0.25, 0.36),
        map_bay_off_m=0.12,
    ),
)
"""The widened sweep: case i is of kind ``WIDE[i % 9]``; "all at once" mirrors half of its cases."""

PRESETS = {"narrow": NARROW, "wide": WIDE}

BAY_SIDE_ROOM_M = 0.02
"""A feasible case leaves the footprint at least this much room on each side in the bay [m]."""
CORRIDOR_ROOM_M = 0.02
"""A feasible case has a path to the pre-dock pose keeping the turning circle this much clear [m]."""
PREDOCK_GAP_M = 0.20
"""Where a feasible case's approach ends: the robot's front this far before the entrance [m]."""


@dataclass(frozen=True)
class Case:
    """A sweep case: its kind, the map the parkers get, and the truth the robot drives in."""

    kind: str
    map: World
    truth: World


def _mirrored(world: World) -> World:
    """``world`` mirrored across the arena's long axis, y -> H - y (headings change sign)."""
    height = world.arena[1] if world.arena is not None else world.bounds[1] + world.bounds[3]

    def flip(point):
        return (point[0], height - point[1])

    walls = tuple(Wall(flip(w.start_W), flip(w.end_W)) for w in world.walls)
    boxes = tuple(replace(b, center_W=flip(b.center_W), heading_rad=-b.heading_rad) for b in world.boxes)
    circles = tuple(replace(c, center_W=flip(c.center_W)) for c in world.circles)
    goals = {k: replace(g, position_W=flip(g.position_W), heading_rad=None if g.heading_rad is None else -g.heading_rad) for k, g in world.goals.items()}
    bays = {k: replace(b, center_W=flip(b.center_W), heading_rad=-b.heading_rad) for k, b in world.bays.items()}
    x, y, theta = world.start
    return replace(world, walls=walls, boxes=boxes, circles=circles, goals=goals, bays=bays, start=(x, height - y, -theta))


def perturbed_case(world: World, rng: np.random.Generator, kind: Perturbation = NARROW[0], *, bay: str = "P") -> Case:
    """A case of ``kind`` drawn with ``rng``: the course (the map) and its truth. Not checked for
    feasibility (``case_problem`` does that)."""
    if bay not in world.bays:
        raise unknown_name_error(f"bay of world {world.name!r}", bay, world.bays)

    def moved(center, shift_m):
        dx, dy = rng.uniform(-shift_m, shift_m, size=2)
        return (center[0] + dx, center[1] + dy)

    # the course: draws only for what this kind changes, so the narrow kind draws as it always did
    mirror = kind.mirror >= 1.0 or (kind.mirror > 0.0 and rng.uniform() < kind.mirror)
    course = _mirrored(world) if mirror else world
    target = course.bays[bay]
    if kind.bay_shift_m:
        target = replace(target, center_W=moved(target.center_W, kind.bay_shift_m))
    if kind.bay_turn_rad:
        target = replace(target, heading_rad=wrap_angle(target.heading_rad + rng.uniform(-kind.bay_turn_rad, kind.bay_turn_rad)))
    if kind.bay_depth_m is not None or kind.bay_width_m is not None:
        depth = rng.uniform(*kind.bay_depth_m) if kind.bay_depth_m is not None else target.size_m[0]
        width = rng.uniform(*kind.bay_width_m) if kind.bay_width_m is not None else target.size_m[1]
        target = replace(target, size_m=(float(depth), float(width)))
    boxes, circles = course.boxes, course.circles
    if kind.obstacle_shift_m:
        boxes = tuple(replace(b, center_W=moved(b.center_W, kind.obstacle_shift_m)) for b in boxes)
        circles = tuple(replace(c, center_W=moved(c.center_W, kind.obstacle_shift_m)) for c in circles)
    start = course.start
    if kind.start_shift_m or kind.start_turn_rad:
        x, y = moved(start[:2], kind.start_shift_m)
        start = (x, y, wrap_angle(start[2] + rng.uniform(-kind.start_turn_rad, kind.start_turn_rad)))
    course = replace(course, boxes=boxes, circles=circles, bays={**course.bays, bay: target}, start=start, name=f"{world.name} ({kind.name})")

    # the truth: the course as the robot finds it
    boxes = tuple(replace(b, center_W=moved(b.center_W, kind.jitter_m)) for b in course.boxes)
    circles = tuple(replace(c, center_W=moved(c.center_W, kind.jitter_m)) for c in course.circles)
    center = moved(target.center_W, kind.jitter_m)
    if kind.map_bay_off_m:
        off_m, direction = kind.map_bay_off_m * math.sqrt(rng.uniform()), rng.uniform(-math.pi, math.pi)
        center = (center[0] + off_m * math.cos(direction), center[1] + off_m * math.sin(direction))
    truth = replace(course, boxes=boxes, circles=circles, bays={**course.bays, bay: replace(target, center_W=center)}, name=f"{course.name} (truth)")
    return Case(kind.name, course, truth)


def perturbed_world(world: World, rng: np.random.Generator, *, shift_m: float = 0.03, bay: str = "P") -> World:
    """``world`` with its boxes, circles and the bay each moved by up to +-``shift_m`` in x and y:
    the truth of a narrow case (``perturbed_case``) whose map is ``world`` itself."""
    shift_m = nonnegative_float("shift_m", shift_m)
    truth = perturbed_case(world, rng, Perturbation("jitter", jitter_m=shift_m), bay=bay).truth
    return replace(truth, name=f"{world.name} (perturbed)")


def _outline_points(world: World, step_m: float) -> np.ndarray:
    """(n, 2) points every ``step_m`` or closer along every edge and circle of ``world``."""
    parts = []
    for a, b in world.segments:
        n = max(2, int(math.ceil(math.dist(a, b) / step_m)) + 1)
        parts.append(a + np.linspace(0.0, 1.0, n)[:, None] * (b - a))
    for cx, cy, r in world.circle_array:
        phi = np.linspace(0.0, 2.0 * math.pi, max(8, int(math.ceil(2.0 * math.pi * r / step_m))), endpoint=False)
        parts.append(np.column_stack([cx + r * np.cos(phi), cy + r * np.sin(phi)]))
    return np.concatenate(parts) if parts else np.zeros((0, 2))


def case_problem(case: Case, *, bay: str = "P", spec: RobotSpec = BURGER, cell_m: float = 0.025) -> str | None:
    """Why a case cannot be parked in, or None when it can. Checked on its truth:

    - the bay leaves the footprint ``BAY_SIDE_ROOM_M`` on every side, lies inside the arena
      and nothing reaches into its clear area;
    - the robot's start is free (``World.placement_problem``);
    - a path exists from the start to the pose in front of the bay (front ``PREDOCK_GAP_M``
      before the entrance) that keeps the footprint's turning circle ``CORRIDOR_ROOM_M`` clear
      (``turtlelab.gridplan`` on the world's outline), and the straight drive from there into
      the bay keeps the footprint clear of everything but the bay's own walls.
    """
    world = case.truth
    target = world.bays[bay]
    x_min, y_min, x_max, y_max = footprint_rectangle(spec)
    depth, width = target.size_m
    need_depth, need_width = x_max - x_min + 2 * BAY_SIDE_ROOM_M, y_max - y_min + 2 * BAY_SIDE_ROOM_M
    if depth < need_depth - 1e-9 or width < need_width - 1e-9:
        return f"the bay ({depth:.3f} m x {width:.3f} m) leaves the footprint less than {100 * BAY_SIDE_ROOM_M:.0f} cm a side (needs {need_depth:.3f} m x {need_width:.3f} m)"
    if world.arena is not None:
        corners = target.corners()
        if np.any(corners < 0.0) or np.any(corners > np.asarray(world.arena)):
            return "the bay reaches outside the arena"
    others = replace(world, bays={k: b for k, b in world.bays.items() if k != bay})
    inside = _outline_points(others, 0.01)
    if len(inside) and np.any(target.contains(inside)):
        return "an obstacle or wall reaches into the bay"
    problem = world.placement_problem(world.start_pose, spec)
    if problem is not None:
        return f"the start {problem}"
    centre_R = 0.5 * np.array([x_min + x_max, y_min + y_max])
    parked = compose(target.pose, [-centre_R[0], 0.0, 0.0])
    predock = compose(target.pose, [-(0.5 * depth + PREDOCK_GAP_M + x_max), 0.0, 0.0])
    lane = parked[None, :] + np.linspace(0.0, 1.0, 40)[:, None] * (predock - parked)[None, :]
    outside_bay = np.array([not np.all(target.contains(robot_to_world(spec.footprint, p))) for p in lane])
    if np.any(footprints_touch(others, lane[outside_bay], spec, margin_m=CORRIDOR_ROOM_M)) or np.any(footprints_touch(world, lane, spec)):
        return "the straight drive into the bay is blocked"
    points = _outline_points(world, 0.5 * cell_m)
    lo, hi = points.min(axis=0), points.max(axis=0)
    grid = ClearanceGrid.from_points(points, (*lo, *hi), cell_m)
    try:
        plan_path(grid, world.start_pose[:2], predock[:2], spec.bounding_radius_m + CORRIDOR_ROOM_M)
    except NoPathError as error:
        return f"no corridor to the bay: {error}"
    return None


def feasible_case(world: World, rng: np.random.Generator, kind: Perturbation = NARROW[0], *, bay: str = "P", tries: int = 50) -> tuple[Case, int]:
    """The first feasible case of ``kind`` drawn with ``rng`` (``case_problem``), and how many were redrawn."""
    for redrawn in range(tries):
        case = perturbed_case(world, rng, kind, bay=bay)
        if case_problem(case, bay=bay) is None:
            return case, redrawn
    raise ConfigError(f"no feasible case of kind {kind.name!r} in {tries} draws: the perturbation is too wide for world {world.name!r}")


def _run_case(args) -> list[dict]:
    """One sweep case: every method on one feasible case of kind ``kinds[index % len(kinds)]``
    drawn with the generator of ``[base_seed, index]``, and one noise seed."""
    index, base_seed, methods, kinds, world_name = args
    nominal = load_world(world_name)
    rng = np.random.default_rng([base_seed, index])
    kind = kinds[index % len(kinds)]
    case, redrawn = feasible_case(nominal, rng, kind)
    rows = []
    for method in methods:
        _, outcome, _ = run_parking(method, case.truth, seed=int(rng.integers(2**31)), nominal=case.map)
        rows.append({"case": index, "kind": kind.name, "redrawn": redrawn, **outcome.row()})
    return rows


def _kinds(perturbation, shift_m: float) -> tuple[Perturbation, ...]:
    """The kinds of a sweep: a preset's name, a Perturbation or a tuple of them; None: the narrow
    sweep with ``shift_m``."""
    if perturbation is None:
        return (Perturbation("jitter", jitter_m=nonnegative_float("shift_m", shift_m)),)
    if isinstance(perturbation, str):
        if perturbation not in PRESETS:
            raise unknown_name_error("perturbation preset", perturbation, PRESETS)
        return PRESETS[perturbation]
    kinds = (perturbation,) if isinstance(perturbation, Perturbation) else tuple(perturbation)
    if not kinds or not all(isinstance(k, Perturbation) for k in kinds):
        raise ConfigError(f"perturbation must be 'narrow', 'wide', a Perturbation or a tuple of them, got {perturbation!r}")
    return kinds


@dataclass(frozen=True)
class SweepResult:
    """Rows of a sweep (one per case and method) and each method's success rate.

    ``complete`` is False when the sweep was interrupted (Ctrl-C, the kernel's stop button):
    the rows then hold the cases that had finished, ``n_cases`` says how many were asked
    for, and the rates are over the finished cases only.
    """

    rows: list[dict]
    methods: tuple[str, ...]
    n_cases: int | None = None  # cases asked for (None: as many as the rows hold)
    complete: bool = True

    @property
    def cases_done(self) -> int:
        """How many cases finished."""
        return len({r["case"] for r in self.rows})

    def success_rate(self, method: str) -> float:
        rows = [r for r in self.rows if r["method"] == method]
        if method not in self.methods:
            raise unknown_name_error("method in this sweep", method, self.methods)
        if not rows:
            raise ConfigError(f"the sweep finished no case of method {method!r} (interrupted after {self.cases_done} of {self.n_cases} cases)")
        return sum(r["success"] for r in rows) / len(rows)

    def by_kind(self) -> list[dict]:
        """Per perturbation kind and method: cases, successes, and the failures by reason."""
        table = []
        kinds = list(dict.fromkeys(r.get("kind", "") for r in self.rows))
        for kind in kinds:
            for method in self.methods:
                rows = [r for r in self.rows if r["method"] == method and r.get("kind", "") == kind]
                failures = [r["failure"] for r in rows if not r["success"]]
                table.append(
                    {
                        "kind": kind,
                        "method": method,
                        "cases": len(rows),
                        "success_rate": sum(r["success"] for r in rows) / len(rows),
                        "collisions": sum(r["collided"] for r in rows),
                        "failures": ", ".join(f"{n}x {why}" for why, n in sorted(Counter(failures).items())),
                    }
                )
        return table

    def summary(self) -> list[dict]:
        """Per method: cases, success rate, collisions, worst clearance and heading error."""
        table = []
        for method in self.methods:
            rows = [r for r in self.rows if r["method"] == method]
            if not rows:
                continue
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
    perturbation: str | Perturbation | tuple[Perturbation, ...] | None = None,
    world: str = "parking",
    workers: int | None = 1,
    executor: Executor | None = None,
    progress: bool | Callable[[int, int], None] | None = None,
) -> SweepResult:
    """Run every method on ``n_cases`` perturbed copies of ``world``.

    perturbation: "narrow" (lab 06's: the bay and obstacles off the map by +-``shift_m``, the
    default), "wide" (``WIDE``: case i of kind i mod 9) or your own Perturbation(s); every case
    is checked for feasibility (``case_problem``) and redrawn until it is one.

    Where the cases run:
      workers: 1 (default) runs them here, one after the other; more (or None: one per CPU)
        in a pool of that many fresh processes, made and closed by the sweep;
      executor: instead, any ``concurrent.futures.Executor`` you made (a process pool, or a
        Dask cluster's ``client.get_executor()``); the sweep submits one task per case and
        leaves the executor open.
    The result does not depend on where the cases ran: case i always uses the same world and
    seed, and the rows come back sorted by case and method.

    progress: True shows a tqdm bar (a widget in a notebook, text in a terminal);
    a callable ``progress(done, total)`` is called after each case instead.

    Interrupting the sweep (KeyboardInterrupt: Ctrl-C, a notebook's stop button) cancels the
    cases not started and returns the finished ones: a SweepResult with ``complete=False``.
    """
    if not (isinstance(n_cases, int) and n_cases > 0):
        raise ConfigError(f"n_cases must be a positive integer, got {n_cases!r}")
    for method in methods:
        if method not in METHODS:
            raise unknown_name_error("parking method", method, METHODS)
    if workers is not None and not (isinstance(workers, int) and workers >= 1):
        raise ConfigError(f"workers must be None or an integer >= 1, got {workers!r}")
    if executor is not None and not isinstance(executor, Executor):
        raise ConfigError(f"executor must be a concurrent.futures.Executor (e.g. a Dask client's get_executor()), got {executor!r}")
    if executor is not None and workers != 1:
        raise ConfigError(f"pass workers or executor, not both: got workers={workers!r} and an executor (its own workers run the cases)")
    kinds = _kinds(perturbation, shift_m)
    jobs = [(i, seed, tuple(methods), kinds, world) for i in range(n_cases)]
    rows: list[dict] = []
    report = _progress_reporter(progress, n_cases)
    complete = True
    try:
        if executor is not None:
            _run_on(executor, jobs, rows, report)
        elif workers == 1:
            for job in jobs:
                rows.extend(_run_case(job))
                report(len(rows) // len(methods))
        else:
            import multiprocessing

            # "spawn": a clean interpreter per worker, safe inside a Jupyter kernel's threads
            pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
            try:
                _run_on(pool, jobs, rows, report)
            finally:
                pool.shutdown(wait=True, cancel_futures=True)
    except KeyboardInterrupt:
        complete = False
    finally:
        report(None)
    rows.sort(key=lambda r: (r["case"], methods.index(r["method"])))
    return SweepResult(rows, tuple(methods), n_cases, complete)


def _run_on(executor: Executor, jobs: list, rows: list[dict], report) -> None:
    """Submit one task per case to ``executor``, collect the rows as cases finish; on any error, cancel the rest."""
    futures = [executor.submit(_run_case, job) for job in jobs]
    try:
        for done, future in enumerate(as_completed(futures), 1):
            rows.extend(future.result())
            report(done)
    finally:
        for future in futures:
            future.cancel()


def _progress_reporter(progress, total: int):
    """``report(done)`` after each case and ``report(None)`` at the end, for the kind of ``progress`` given."""
    if progress is None or progress is False:
        return lambda done: None
    if progress is True:
        from tqdm.auto import tqdm

        bar = tqdm(total=total, desc="sweep", unit="case")

        def report(done):
            if done is None:
                bar.close()
            else:
                bar.update(done - bar.n)

        return report
    if callable(progress):
        return lambda done: None if done is None else progress(done, total)
    raise ConfigError(f"progress must be True, False, None or a callable progress(done, total), got {progress!r}")
