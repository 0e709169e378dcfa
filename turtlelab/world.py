"""Worlds: the map of the room on either backend, and the shapes a simulated robot lives among.

A world file plays two parts. For the simulator it *is* the world: walls, posts and boxes
the rays hit. For a lab on the real robot it is the *map of the room*: where the posts
stand, where the goals and the parking bay are. So::

    room = turtlelab.load_world("square")    # the map, on either backend (a file read as data)
    world = turtlelab.sim_world(robot)       # the simulated world; None on a real robot

and a cell that needs what only a simulator knows (the ground truth, the exact shapes the
rays hit) says so with ``if world is not None:``. Nothing here imports the simulator.

A world is a small TOML file an instructor can edit (see ``turtlelab/worlds/``)::

    name = "arena"
    arena = [3.0, 2.0]                 # optional: walls around (0, 0)..(3, 2) [m]
    start = {x = 0.5, y = 0.5, heading_deg = 0}

    [[wall]]                           # any number of each table
    from = [1.0, 0.0]
    to = [1.0, 1.2]

    [[box]]
    center = [2.0, 1.0]
    size = [0.2, 0.3]                  # length along heading, width [m]
    heading_deg = 0                    # optional

    [[circle]]
    center = [0.8, 1.5]
    radius = 0.05

    [[goal]]
    name = "A"
    position = [2.5, 0.5]
    heading_deg = 90                   # optional

    [[bay]]
    name = "P1"
    center = [2.7, 1.6]
    size = [0.30, 0.26]                # clear depth, width [m]
    heading_deg = 90                   # the parked heading; the open side faces the other way
    walls = true                       # optional: build the three-sided box

The file's keys stay short (lengths in metres, headings in degrees); the shapes built from them
name frame and unit: ``center`` -> ``Box.center_W``, ``size`` -> ``Box.size_m`` and ``Bay.size_m``,
``radius`` -> ``Circle.radius_m``, ``position`` -> ``Goal.position_W``, ``from``/``to`` ->
``Wall.start_W``/``Wall.end_W``.

Loading validates everything first and builds the World only at the end, so a bad file is
an error naming the file, the key and the value, and nothing is half-loaded. Every key is
optional, but a file must hold at least one (an empty file is refused as a mistake); without
``start`` the robot starts at (0, 0) facing +x. Coordinates, sizes and radii lie within
100 m (``MAX_EXTENT_M``: a lab room, not a typo of 1e30), headings within +-720 degrees.
The start must leave the robot free: its footprint touching nothing, outside every box
(boxes are solid) and inside the arena.
"""

from __future__ import annotations

import math
import os
import reprlib
import tomllib
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from .contract import ContractError, Robot
from .data import data_path, list_data
from .errors import ConfigError, WorldFileError, unknown_name_error
from .footprint import footprint_collides
from .frames import world_to_robot, wrap_angle
from .shapes import Bay, Box, Circle, Goal, Wall
from .spec import BURGER

__all__ = ["World", "load_world", "world_names", "sim_world", "MAX_EXTENT_M"]

MAX_EXTENT_M = 100.0
"""The largest coordinate, size or radius a world file may give [m]."""
MAX_HEADING_DEG = 720.0
"""Headings in a world file lie within +-720 degrees (two turns either way; 1e308 degrees is no heading)."""

_VALUE_REPR = reprlib.Repr()
_VALUE_REPR.maxstring, _VALUE_REPR.maxother, _VALUE_REPR.maxlong = 80, 80, 40


@dataclass(frozen=True)
class World:
    """Walls, boxes, circles, goals and bays, with a start pose [x, y, theta]."""

    name: str
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    walls: tuple[Wall, ...] = ()
    boxes: tuple[Box, ...] = ()
    circles: tuple[Circle, ...] = ()
    goals: dict[str, Goal] = field(default_factory=dict)
    bays: dict[str, Bay] = field(default_factory=dict)
    description: str = ""
    source: str = "<memory>"
    arena: tuple[float, float] | None = None  # (width, height) [m] of the walled arena at (0, 0), if any

    @cached_property
    def segments(self) -> np.ndarray:
        """(S, 2, 2) every straight edge of the world: walls, box edges, bay walls."""
        parts = [w.segments() for w in self.walls] + [b.segments() for b in self.boxes]
        parts += [b.segments() for b in self.bays.values()]
        parts = [p for p in parts if p.size]
        return np.concatenate(parts) if parts else np.zeros((0, 2, 2))

    @cached_property
    def circle_array(self) -> np.ndarray:
        """(C, 3) circles as rows [cx, cy, r]."""
        if not self.circles:
            return np.zeros((0, 3))
        return np.array([[c.center_W[0], c.center_W[1], c.radius_m] for c in self.circles], dtype=float)

    @cached_property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of all geometry and the start [m]."""
        points = [self.segments.reshape(-1, 2), np.array([self.start[:2]])]
        if self.circles:
            c = self.circle_array
            points += [c[:, :2] - c[:, 2:], c[:, :2] + c[:, 2:]]
        if self.goals:
            points.append(np.array([g.position_W for g in self.goals.values()]))
        allpoints = np.concatenate(points)
        return (*map(float, allpoints.min(axis=0)), *map(float, allpoints.max(axis=0)))

    def placement_problem(self, pose_WR, spec=BURGER) -> str | None:
        """Why the robot may not stand at ``pose_WR`` [x, y, theta], or None when it is free there.

        Free means: the footprint touches no wall, box edge or circle, lies in no box
        (boxes are solid, so a footprint wholly inside one touches no edge yet is not free),
        and stands inside the arena.
        """
        if footprint_collides(self, pose_WR, spec):
            return "puts the robot's footprint inside an obstacle"
        for i, box in enumerate(self.boxes):
            along, across = world_to_robot(np.asarray(pose_WR[:2], dtype=float), (*box.center_W, box.heading_rad))
            if abs(along) <= 0.5 * box.size_m[0] and abs(across) <= 0.5 * box.size_m[1]:
                return f"puts the robot inside box[{i}] at {list(box.center_W)} (boxes are solid)"
        if self.arena is not None:
            width, height = self.arena
            if not (0.0 < pose_WR[0] < width and 0.0 < pose_WR[1] < height):
                return f"puts the robot outside the arena (0, 0)..({width:g}, {height:g})"
        return None

    @property
    def start_pose(self) -> np.ndarray:
        return np.array(self.start, dtype=float)

    def pose_of(self, place: str | None = None) -> np.ndarray:
        """(3,) pose [x, y, theta] of a named goal or bay (a goal without a heading faces +x); None: the start."""
        if place is None:
            return self.start_pose
        if place in self.goals:
            goal = self.goals[place]
            return np.array([*goal.position_W, goal.heading_rad or 0.0])
        if place in self.bays:
            return np.asarray(self.bays[place].pose, dtype=float)
        names = sorted(self.goals) + sorted(self.bays)
        raise ConfigError(f"start {place!r} is no goal or bay of world {self.name!r}; allowed: {names}")


def world_names() -> list[str]:
    """Names of the worlds shipped with the package (turtlelab/data/worlds/)."""
    return [p.stem for p in list_data("worlds", "*.toml")]


def load_world(name_or_path: str | os.PathLike) -> World:
    """Load a world by shipped name ("parking") or by path to a .toml file."""
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise ConfigError(
            f"world must be a shipped world's name ({', '.join(map(repr, world_names()))}) or a path to a .toml file, "
            f"got {_shown(name_or_path)} ({type(name_or_path).__name__})"
        )
    text_path = Path(name_or_path)
    if text_path.suffix == ".toml" or text_path.is_file():
        path = text_path
    else:
        names = world_names()
        if str(name_or_path) not in names:
            raise unknown_name_error("world", str(name_or_path), names)
        path = data_path("worlds", f"{name_or_path}.toml")
    return _WorldParser(path).parse(_read_toml(path))


def _shown(value: object) -> str:
    """``repr(value)``, shortened when long (an integer of 400 digits shows its ends)."""
    text = repr(value)
    return text if len(text) <= 120 else _VALUE_REPR.repr(value)


def _read_toml(path: Path) -> dict:
    """The parsed TOML of ``path``; WorldFileError naming the file for whatever keeps it from being read."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise WorldFileError(f"{path}: no such world file") from None
    except IsADirectoryError:
        raise WorldFileError(f"{path}: is a directory, not a world file") from None
    except PermissionError:
        raise WorldFileError(f"{path}: cannot be read: permission denied") from None
    except OSError as error:  # a symlink loop, a name too long, an I/O error
        raise WorldFileError(f"{path}: cannot be read: {error.strerror or error}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise WorldFileError(
            f"{path}: not a text file (a world file is UTF-8 TOML): byte {data[error.start:error.start + 1]!r} at offset {error.start}"
        ) from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise WorldFileError(f"{path}: not valid TOML: {error}") from None
    except RecursionError:
        raise WorldFileError(f"{path}: not valid TOML for a world: arrays or tables nested too deeply") from None
    except ValueError as error:  # an integer of more than 4300 digits
        raise WorldFileError(f"{path}: not valid TOML for a world: {error}") from None
    if not raw:
        raise WorldFileError(
            f"{path}: the file holds no keys; a world needs at least a start, "
            "e.g. arena = [4.0, 4.0] and start = { x = 2.0, y = 2.0, heading_deg = 0 }"
        )
    return raw


class _WorldParser:
    """Turns the parsed TOML into a World, checking every key and value on the way."""

    TOP_KEYS = {"name", "description", "arena", "start", "wall", "box", "circle", "goal", "bay"}

    def __init__(self, path: Path):
        self.path = path

    def fail(self, key: str, problem: str, value: object) -> WorldFileError:
        return WorldFileError(f"{self.path}: {key}: {problem}, got {_shown(value)}")

    # ----- field readers -----
    def table(self, key: str, value: object, required: set[str], optional: set[str]) -> dict:
        if not isinstance(value, dict):
            raise self.fail(key, "must be a table", value)
        for name in value:
            if name not in required | optional:
                allowed = ", ".join(sorted(required | optional))
                raise self.fail(f"{key}.{name}", f"unknown key (allowed: {allowed})", value[name])
        for name in sorted(required):
            if name not in value:
                raise self.fail(key, f"missing required key {name!r}", value)
        return value

    def number(self, key: str, value: object, positive: bool = False, limit: float = MAX_EXTENT_M, unit: str = "m") -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, "must be a number", value)
        if isinstance(value, float) and not math.isfinite(value):
            raise self.fail(key, "must be finite", value)
        if not -limit <= value <= limit:  # compared exactly: an int such as 10**400 is no float
            raise self.fail(key, f"must lie within +-{limit:g} {unit}", value)
        if positive and value <= 0:
            raise self.fail(key, "must be > 0", value)
        return float(value)

    def pair(self, key: str, value: object, positive: bool = False) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            raise self.fail(key, "must be a list of 2 numbers", value)
        return (self.number(f"{key}[0]", value[0], positive), self.number(f"{key}[1]", value[1], positive))

    def heading(self, key: str, table: dict) -> float:
        """``heading_deg`` in radians, wrapped to (-pi, pi] (270 deg is -90 deg)."""
        degrees = self.number(f"{key}.heading_deg", table.get("heading_deg", 0.0), limit=MAX_HEADING_DEG, unit="degrees")
        return wrap_angle(math.radians(degrees))

    def name(self, key: str, value: object) -> str:
        if not isinstance(value, str) or not value.strip():
            raise self.fail(key, "must be a non-empty string", value)
        return value

    def entries(self, raw: dict, key: str) -> list:
        value = raw.get(key, [])
        if not isinstance(value, list):
            raise self.fail(key, f"must be an array of tables ([[{key}]])", value)
        return value

    # ----- the whole file -----
    def parse(self, raw: dict) -> World:
        for key in raw:
            if key not in self.TOP_KEYS:
                raise unknown_world_key(self.path, key, self.TOP_KEYS)
        name = self.name("name", raw.get("name", self.path.stem))
        description = raw.get("description", "")
        if not isinstance(description, str):
            raise self.fail("description", "must be a string", description)

        walls = []
        arena = None
        if "arena" in raw:
            width, height = arena = self.pair("arena", raw["arena"], positive=True)
            corners = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)]
            walls += [Wall(corners[i], corners[(i + 1) % 4]) for i in range(4)]
        for i, entry in enumerate(self.entries(raw, "wall")):
            key = f"wall[{i}]"
            t = self.table(key, entry, {"from", "to"}, set())
            start, end = self.pair(f"{key}.from", t["from"]), self.pair(f"{key}.to", t["to"])
            if math.dist(start, end) < 1e-6:
                raise self.fail(key, "has zero length (from == to)", entry)
            walls.append(Wall(start, end))

        boxes = []
        for i, entry in enumerate(self.entries(raw, "box")):
            key = f"box[{i}]"
            t = self.table(key, entry, {"center", "size"}, {"heading_deg"})
            boxes.append(Box(self.pair(f"{key}.center", t["center"]), self.pair(f"{key}.size", t["size"], positive=True), self.heading(key, t)))

        circles = []
        for i, entry in enumerate(self.entries(raw, "circle")):
            key = f"circle[{i}]"
            t = self.table(key, entry, {"center", "radius"}, set())
            circles.append(Circle(self.pair(f"{key}.center", t["center"]), self.number(f"{key}.radius", t["radius"], positive=True)))

        goals: dict[str, Goal] = {}
        for i, entry in enumerate(self.entries(raw, "goal")):
            key = f"goal[{i}]"
            t = self.table(key, entry, {"name", "position"}, {"heading_deg"})
            goal_name = self.name(f"{key}.name", t["name"])
            if goal_name in goals:
                raise self.fail(f"{key}.name", "is used by an earlier goal", goal_name)
            heading = self.heading(key, t) if "heading_deg" in t else None
            goals[goal_name] = Goal(goal_name, self.pair(f"{key}.position", t["position"]), heading)

        bays: dict[str, Bay] = {}
        for i, entry in enumerate(self.entries(raw, "bay")):
            key = f"bay[{i}]"
            t = self.table(key, entry, {"name", "center", "size"}, {"heading_deg", "walls"})
            bay_name = self.name(f"{key}.name", t["name"])
            if bay_name in bays:
                raise self.fail(f"{key}.name", "is used by an earlier bay", bay_name)
            walls_flag = t.get("walls", True)
            if not isinstance(walls_flag, bool):
                raise self.fail(f"{key}.walls", "must be true or false", walls_flag)
            bays[bay_name] = Bay(
                bay_name,
                self.pair(f"{key}.center", t["center"]),
                self.pair(f"{key}.size", t["size"], positive=True),
                self.heading(key, t),
                walls_flag,
            )

        start = (0.0, 0.0, 0.0)
        if "start" in raw:
            t = self.table("start", raw["start"], {"x", "y"}, {"heading_deg"})
            start = (self.number("start.x", t["x"]), self.number("start.y", t["y"]), self.heading("start", t))

        world = World(name, start, tuple(walls), tuple(boxes), tuple(circles), goals, bays, description, str(self.path), arena)
        self.check_start_is_free(world, raw.get("start"))
        return world

    def check_start_is_free(self, world: World, start_value: object) -> None:
        problem = world.placement_problem(world.start_pose, BURGER)
        if problem is None:
            return
        if start_value is None:
            raise WorldFileError(
                f"{self.path}: start: missing, so the robot starts at (0, 0) facing +x, which {problem}; "
                "add start = { x = ..., y = ..., heading_deg = ... }"
            )
        raise self.fail("start", problem, start_value)


def unknown_world_key(path: Path, key: str, allowed: set[str]) -> WorldFileError:
    message = str(unknown_name_error("key", key, allowed))
    return WorldFileError(f"{path}: {message}")


def sim_world(robot: Robot) -> World | None:
    """The world ``robot`` is simulated in, or None when it is a real robot.

    None exactly when there is no ground truth either (``robot.true_pose()`` is None), so
    one test guards every simulator-only check of a lab.
    """
    if not isinstance(robot, Robot):
        raise ConfigError(f"robot must be a turtlelab.Robot (from turtlelab.connect()), got {type(robot).__name__} {robot!r}")
    if robot.true_pose() is None:
        return None
    world = getattr(robot, "world", None)
    if world is None:
        raise ContractError(f"{type(robot).__name__} reports a ground-truth pose but has no .world; a simulator gives both")
    return world
