"""The ``turtlelab`` command: watch a lab scenario without a browser.

    turtlelab demo square --out square.png      run a scenario in the simulator, write a figure
    turtlelab demo square --bag square.mcap     ... and record the run as a ROS bag (rosbag2/MCAP; .bag: rosbag1)
    turtlelab worlds                            list the shipped worlds
    turtlelab serve --world parking             serve a world as a virtual TurtleBot3 (rosbridge, port 9090)
    turtlelab assignments make COURSE_DIR       the labs as an nbgrader course, with the student versions
    turtlelab assignments list                  every lab's graded exercises and their points

Each subcommand is a function registered in ``COMMANDS``; ``main(argv)`` returns an exit code.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

__all__ = ["main", "COMMANDS"]

# name -> (help, add_arguments(parser), handler(args) -> exit code)
COMMANDS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace], int]]] = {}


def command(name: str, help: str, add_arguments: Callable[[argparse.ArgumentParser], None] = lambda p: None):
    """Register ``handler(args) -> int`` as the subcommand ``name``."""

    def register(handler):
        COMMANDS[name] = (help, add_arguments, handler)
        return handler

    return register


@command("worlds", "list the shipped worlds")
def _worlds(args: argparse.Namespace) -> int:
    from .world import load_world, world_names

    for name in world_names():
        print(f"{name:12s} {load_world(name).description}")
    return 0


def _demo_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", choices=["move_to", "square"], help="lab 02's move to a point, or lab 03's square")
    parser.add_argument("--out", default=None, help="figure file (.png/.pdf/.svg); default turtlelab-demo-SCENARIO.png")
    parser.add_argument("--seed", type=int, default=0, help="the simulator's seed (default 0)")
    parser.add_argument("--gif", default=None, help="also write an animated GIF of the path to this file")
    parser.add_argument("--bag", default=None, help="also record the run as a ROS bag: .mcap (rosbag2, ROS 2) or .bag (rosbag1, Noetic)")


@command("demo", "run a lab scenario in the simulator and write its figure", _demo_arguments)
def _demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    print(run_demo(args.scenario, args.out or f"turtlelab-demo-{args.scenario}.png", seed=args.seed, gif=args.gif, bag=args.bag))
    return 0

def _serve_arguments(parser: argparse.ArgumentParser) -> None:
    from .ros.profiles import PROFILES
    from .spec import LIDARS
    from .world import world_names

    parser.add_argument("--world", default="empty", help=f"a shipped world ({', '.join(world_names())}) or a .toml path")
    parser.add_argument("--profile", default="humble", choices=sorted(PROFILES), help="the ROS distribution to imitate")
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (0.0.0.0: every interface)")
    parser.add_argument("--port", type=int, default=9090, help="WebSocket port (rosbridge's default: 9090)")
    parser.add_argument("--seed", type=int, default=None, help="seed of the robot's noise")
    parser.add_argument("--no-noise", action="store_true", help="a perfect robot: exact odometry and scans")
    parser.add_argument("--lidar", default="lds01", choices=sorted(LIDARS), help="the Burger's LiDAR: lds01 (until 2022) or lds02 (since)")
    parser.add_argument("--rate", type=float, default=1.0, help="simulated seconds per wall second (2: twice as fast); not 1: simulated time on /clock")
    parser.add_argument("--clock", action=argparse.BooleanOptionalAction, default=None, help="publish /clock (default: when --rate is not 1)")


@command("serve", "serve a simulated world as a virtual TurtleBot3 over rosbridge", _serve_arguments)
def _serve(args: argparse.Namespace) -> int:
    import logging

    from .sim.server import VirtualTurtleBot

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(message)s")
    bot = VirtualTurtleBot(
        args.world, seed=args.seed, noise=not args.no_noise, lidar=args.lidar, profile=args.profile, host=args.host, port=args.port,
        real_time_factor=args.rate, publish_clock=args.clock,
    )
    try:
        bot.start()
        print(f"virtual TurtleBot3 ({args.profile}, world {bot.world.name}) on {bot.url}; {bot.lidar.name}; Ctrl-C stops it", flush=True)
        bot.serve_forever()  # returns on Ctrl-C, the server stopped
    except KeyboardInterrupt:  # Ctrl-C while starting
        bot.stop()
    return 0


def _assignments_arguments(parser: argparse.ArgumentParser) -> None:
    actions = parser.add_subparsers(dest="action", required=True)
    make = actions.add_parser("make", help="lay out an nbgrader course from the labs and generate the student versions")
    make.add_argument("course_dir", help="the course folder (created if missing): source/, release/, nbgrader_config.py")
    make.add_argument("--labs", default=None, help="folder of the lab notebooks (default: the checkout's labs/)")
    make.add_argument("--lab", action="append", default=None, help="only this lab, e.g. 02_move_to (repeatable; default: every lab)")
    make.add_argument("--course-id", default="turtlelab", help="nbgrader's course id (default turtlelab)")
    listing = actions.add_parser("list", help="print every lab's graded exercises and points as a Markdown table")
    listing.add_argument("--labs", default=None, help="folder of the lab notebooks (default: the checkout's labs/)")


@command("assignments", "the labs as nbgrader assignments: student versions, exercises and points", _assignments_arguments)
def _assignments(args: argparse.Namespace) -> int:
    from pathlib import Path

    from . import teaching

    labs_dir = Path(args.labs) if args.labs else teaching.default_labs_dir()
    if args.action == "list":
        print("| lab | exercise | grade id | points |\n|---|---|---|---|")
        for lab in teaching.lab_names(labs_dir):
            for graded in teaching.graded_cells(labs_dir / f"{lab}.ipynb"):
                print(f"| `{lab}` | {graded.exercise_id or '—'} | `{graded.grade_id}` | {graded.points:g} |")
        return 0
    names = teaching.make_course(args.course_dir, labs_dir, args.lab, course_id=args.course_id)
    for pattern in ["*"] if args.lab is None else names:  # "*": every lab in one nbgrader run
        teaching.generate_assignments(args.course_dir, pattern)
    release = Path(args.course_dir) / "release"
    print(f"student versions of {len(names)} lab(s) in {release}: {', '.join(names)}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(prog="turtlelab", description="TurtleBot3 course lab tools")
    parser.add_argument("--version", action="version", version=f"turtlelab {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (help_text, add_arguments, handler) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text)
        add_arguments(p)
        p.set_defaults(handler=handler)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
    return args.handler(args)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
