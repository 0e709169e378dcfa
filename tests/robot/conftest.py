"""Fixtures of the ros backend's end-to-end tests: virtual TurtleBot3s on 127.0.0.1, and robots connected to them.

``serve(world=..., profile=..., **options)`` starts a :class:`VirtualTurtleBot` on an
ephemeral port (its options as the class takes them); ``connect(bot, **options)`` is
``turtlelab.connect("ros", port=bot.port, ...)``. Whatever a test started is closed after
it, the robots before their servers.
"""

from __future__ import annotations

import pytest


@pytest.fixture
def serve():
    pytest.importorskip("websockets", reason="the virtual TurtleBot3 needs websockets (the ros extra)")
    from turtlelab.sim.server import VirtualTurtleBot

    bots = []

    def start(world="empty", profile="humble", port=0, **options):
        bot = VirtualTurtleBot(world=world, profile=profile, port=port, **options).start()
        bots.append(bot)
        return bot

    yield start
    for bot in bots:
        bot.stop()


@pytest.fixture
def connect(serve):  # after serve: its robots close before the servers stop
    pytest.importorskip("roslibpy", reason="the ros backend needs roslibpy (the ros extra)")
    import turtlelab

    robots = []

    def make(bot, **options):
        robot = turtlelab.connect("ros", port=bot.port, **options)
        robots.append(robot)
        return robot

    yield make
    for robot in robots:
        robot.close()
