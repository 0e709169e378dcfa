"""The ``turtlelab`` command: watch a lab scenario without a browser.

    turtlelab demo square --out square.png      run a scenario in the simulator, write a figure
    turtlelab worlds                            list the shipped worlds
    turtlelab serve --world parking             serve a world as a virtual TurtleBot3 (rosbridge, port 9090)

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


@command("demo", "run a lab scenario in the simulator and write its figure", _demo_arguments)
def _demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    print(run_demo(args.scenario, args.out or f"turtlelab-demo-{args.scenario}.png", seed=args.seed, gif=args.gif))
    return 0

def _serve_arguments(parser: argparse.ArgumentParser) -> None:
    from .ros.profiles import PROFILES
    from .world import world_names

    parser.add_argument("--world", default="empty", help=f"a shipped world ({', '.join(world_names())}) or a .toml path")
    parser.add_argument("--profile", default="humble", choices=sorted(PROFILES), help="the ROS distribution to imitate")
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (0.0.0.0: every interface)")
    parser.add_argument("--port", type=int, default=9090, help="WebSocket port (rosbridge's default: 9090)")
    parser.add_argument("--seed", type=int, default=None, help="seed of the robot's noise")
    parser.add_argument("--no-noise", action="store_true", help="a perfect robot: exact odometry and scans")


@command("serve", "serve a simulated world as a virtual TurtleBot3 over rosbridge", _serve_arguments)
def _serve(args: argparse.Namespace) -> int:
    import logging

    from .sim.server import VirtualTurtleBot

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(message)s")
    bot = VirtualTurtleBot(args.world, seed=args.seed, noise=not args.no_noise, profile=args.profile, host=args.host, port=args.port)
    try:
        bot.start()
        print(f"virtual TurtleBot3 ({args.profile}, world {bot.world.name}) on {bot.url}; Ctrl-C stops it", flush=True)
        bot.serve_forever()  # returns on Ctrl-C, the server stopped
    except KeyboardInterrupt:  # Ctrl-C while starting
        bot.stop()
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
