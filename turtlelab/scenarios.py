"""The labs' simulator scenarios, in one place: the notebooks, the ``turtlelab demo`` command,
the tests and the benchmark all run exactly these.

Simulator only: each function builds its own :class:`turtlelab.sim.SimRobot`, so a slider
can re-run a whole closed loop from the same start and seed on every change.
"""

from __future__ import annotations

from dataclasses import dataclass


from .control import Gains, move_to_controller, p_law_controller
from .run import Trace, run
from .spec import BURGER, LAB_LIMITS, Limits
from .trajectory import WaypointResult, follow, square_waypoints

__all__ = ["MOVE_TO", "SQUARE", "MoveToScenario", "SquareScenario", "simulate_move_to", "simulate_square", "move_to_panel", "record_square_lap", "SQUARE_LAP_BAG"]


@dataclass(frozen=True)
class MoveToScenario:
    """Lab 02: from ``start`` to the point ``goal_W`` in ``world`` (behind and to the left, so
    the robot must first turn, then drive)."""

    world: str = "empty"
    start: tuple[float, float, float] = (2.6, 1.2, 0.0)
    goal_W: tuple[float, float] = (1.4, 2.6)
    dt_s: float = 0.1
    max_time_s: float = 40.0


@dataclass(frozen=True)
class SquareScenario:
    """Lab 03: the report's Figure 4, a 1 m square counter-clockwise from the square world's start."""

    world: str = "square"
    side_m: float = 1.0
    labels: str = "ABCD"
    dt_s: float = 0.1


MOVE_TO = MoveToScenario()
SQUARE = SquareScenario()


def _sim_robot(world: str, start, seed, noise, limits):
    from .sim import SimRobot  # the simulator, imported where it is used

    return SimRobot(world, start=start, seed=seed, noise=noise, limits=limits)


def simulate_move_to(
    k_x: float = 0.8,
    k_theta: float = 2.5,
    max_linear_mps: float = LAB_LIMITS.max_linear_mps,
    max_angular_radps: float = LAB_LIMITS.max_angular_radps,
    *,
    seed: int | None = 0,
    noise: bool = True,
    scenario: MoveToScenario = MOVE_TO,
    p_law=None,
) -> Trace:
    """One closed-loop move_to run in the simulator with these gains and limits.

    The keyword names are the sliders of lab 02. The trace carries ``goal_W`` and
    ``limits`` for the figures. ``p_law``, if given, replaces ``move_to``'s P-law (see
    ``turtlelab.control.p_law_controller``): lab 02 drives the loop with the student's own.
    """
    gains = Gains(k_x, k_theta)
    limits = Limits(max_linear_mps, max_angular_radps, BURGER.half_track_m)
    robot = _sim_robot(scenario.world, scenario.start, seed, noise, limits)
    if p_law is None:
        controller = move_to_controller(scenario.goal_W, gains, limits)
    else:
        controller = p_law_controller(p_law, scenario.goal_W, gains, limits)
    return run(robot, controller, dt_s=scenario.dt_s, max_time_s=scenario.max_time_s, goal_W=scenario.goal_W)


def simulate_square(
    gains: Gains = Gains(),
    *,
    seed: int | None = 0,
    noise: bool = True,
    scenario: SquareScenario = SQUARE,
    **follower_options,
) -> tuple[Trace, list[WaypointResult]]:
    """The square of lab 03 with stop-and-scan at each corner: (trace, per-corner results)."""
    robot = _sim_robot(scenario.world, None, seed, noise, LAB_LIMITS)
    corners = square_waypoints(scenario.side_m, robot.odometry().pose)
    return follow(robot, corners, dt_s=scenario.dt_s, gains=gains, labels=scenario.labels, **follower_options)


def move_to_panel(*, seed: int | None = 0, noise: bool = True, scenario: MoveToScenario = MOVE_TO, figsize=(10.0, 4.2), p_law=None):
    """Lab 02's tuning panel: sliders for K_x, K_theta and both limits; each change re-runs and redraws.

    ``p_law``: the P-law the loop runs (default ``move_to``'s), as in ``simulate_move_to``.
    """
    from .plotting import draw_move_to
    from .widgets import TuningPanel, slider

    def simulate(k_x, k_theta, max_linear_mps, max_angular_radps):
        return simulate_move_to(k_x, k_theta, max_linear_mps, max_angular_radps, seed=seed, noise=noise, scenario=scenario, p_law=p_law)

    return TuningPanel(
        simulate=simulate,
        draw=draw_move_to,
        sliders={
            "k_x": slider(0.8, 0.0, 3.0, 0.05, "K_x [1/s]"),
            "k_theta": slider(2.5, 0.0, 30.0, 0.1, "K_θ [1/s]"),  # past 2 / dt = 20: the discrete loop goes unstable
            "max_linear_mps": slider(LAB_LIMITS.max_linear_mps, 0.02, 0.22, 0.01, "v max [m/s]"),
            "max_angular_radps": slider(LAB_LIMITS.max_angular_radps, 0.2, 2.84, 0.02, "ω max [rad/s]"),
        },
        figsize=figsize,
    )


SQUARE_LAP_BAG = ("runs", "square_lap.mcap")  # the shipped recording: data_path(*SQUARE_LAP_BAG)


def record_square_lap(path, *, seed: int = 3, profile: str = "humble"):
    """One lap of lab 04's course on the simulator, recorded step by step as a ROS bag at ``path``; returns the path.

    The bag shipped as ``data_path("runs", "square_lap.mcap")`` is this, with the defaults
    (a test checks that it still is): /odom, /tf, /cmd_vel, /imu and every scan, with the
    ground truth and the events under /sim/.
    """
    from .backends import connect
    from .bag import Recorder
    from .localisation import square_course
    from .world import load_world

    robot = Recorder(connect("sim", world="square", seed=seed))
    square_course(robot, load_world("square"), laps=1)
    return robot.save_bag(path, profile=profile)
