"""The virtual TurtleBot3: a simulated Burger served over rosbridge v2, like the real robot.

    with VirtualTurtleBot(world="parking", seed=1, profile="humble", port=0) as bot:
        print(bot.url)              # ws://127.0.0.1:<port>; any rosbridge client connects here
        ...
        bot.true_pose()             # simulator only: ground truth

or from a shell: ``turtlelab serve --world parking --profile humble`` (port 9090).

The parts, one job each:

* this module - the server's life: a background thread with its own asyncio loop, the
  WebSocket connections, and the simulator-side API (``true_pose``, ``reset``, ...);
* :mod:`turtlelab.sim.node` - the robot's topics and what it publishes each step
  (see its table), with the firmware of :mod:`turtlelab.sim.firmware`;
* :mod:`turtlelab.sim.clock` - simulated time paced by the wall clock (``real_time_factor``
  scales it), each topic on its rate, and published on ``/clock`` (a client following it,
  as ROS nodes do with ``use_sim_time``, keeps its timeouts in simulated time);
* :mod:`turtlelab.sim.rosbridge` - the protocol, one session per client;
* :mod:`turtlelab.ros` - the wire format (profiles, message definitions and builders).

Services: ``/rosapi/topics``, ``/rosapi/topic_type``, ``/rosapi/services``,
``/rosapi/service_type`` and, simulator only, ``/sim/reset`` (std_srvs/Empty); the simulator's
topic ``/sim/place`` (geometry_msgs/Pose) puts the robot at a pose, stopped.
"""

from __future__ import annotations

import asyncio
import itertools
import logging
import math
import threading
import time
from typing import Any

import numpy as np

from ..errors import ConfigError, MissingExtraError
from ..ros.messages import yaw_from_quaternion
from ..ros.profiles import Profile, profile_named
from ..ros.topics import TOPIC_TYPES
from .clock import run_in_real_time
from .node import PUBLISHED_TOPICS, TurtleBotNode
from .rosbridge import Graph, InputTooLong, Session

__all__ = ["VirtualTurtleBot", "DEFAULT_PORT"]

DEFAULT_PORT = 9090
_CLIENT_QUEUE_FRAMES = 1000  # frames waiting for a slow client; the oldest is dropped beyond
_CLOSE_GRACE_S = 0.5  # stopping: how long clients get to answer the close handshake before they are cut off
_SERVER_IDS = itertools.count(1)


class VirtualTurtleBot:
    """A simulated TurtleBot3 Burger behind a rosbridge v2 WebSocket server.

    world, start, seed, noise, lidar: as for :class:`turtlelab.sim.SimRobot` (lidar: "lds01", the default, or "lds02")
    profile: "noetic", "humble" or "jazzy" (topic types, rates, firmware quirks)
    host, port: where to listen; port=0 picks a free port (see ``.port`` after ``start()``)
    invalid_range_m: what an invalid beam reads: None (the default: as the LiDAR's driver writes it, 0.0 on the
        LDS-01, nan on the LDS-02), 0.0, nan or inf (Gazebo)
    real_time_factor: simulated seconds per wall second (1.0: real time; 10: ten times faster)
    publish_clock: publish simulated time on /clock (rosgraph_msgs/Clock), as Gazebo does, so that clients
        following it (ROS's use_sim_time) keep their timeouts in the robot's time; simulated time then never
        jumps. None (default): only when real_time_factor is not 1, since at real time wall time and
        simulated time agree, and a robot without /clock is what a real TurtleBot3 is.
    """

    def __init__(
        self,
        world="empty",
        *,
        start=None,
        seed: int | None = None,
        noise=True,
        lidar="lds01",
        profile: str | Profile = "humble",
        host: str = "127.0.0.1",
        port: int = DEFAULT_PORT,
        invalid_range_m: float | None = None,
        real_time_factor: float = 1.0,
        publish_clock: bool | None = None,
    ):
        self.profile = profile_named(profile)
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise ConfigError(f"port must be an integer in 0..65535 (0: any free port), got {port!r}")
        if not isinstance(host, str) or not host:
            raise ConfigError(f"host must be a non-empty string such as '127.0.0.1', got {host!r}")
        invalid = float(invalid_range_m) if isinstance(invalid_range_m, (int, float)) and not isinstance(invalid_range_m, bool) else None
        if invalid_range_m is not None and (invalid is None or not (invalid == 0.0 or math.isnan(invalid) or invalid == math.inf)):
            raise ConfigError(f"invalid_range_m must be 0.0 (LDS-01), nan (LDS-02) or inf (Gazebo), or None (the LiDAR's own), got {invalid_range_m!r}")
        if not (isinstance(real_time_factor, (int, float)) and math.isfinite(real_time_factor) and real_time_factor > 0):
            raise ConfigError(f"real_time_factor must be a finite number > 0, got {real_time_factor!r}")
        self.host, self._requested_port = host, port
        self.real_time_factor = float(real_time_factor)

        if publish_clock is None:
            publish_clock = self.real_time_factor != 1.0
        if not isinstance(publish_clock, bool):
            raise ConfigError(f"publish_clock must be None (when real_time_factor is not 1), True or False, got {publish_clock!r}")
        self._node = TurtleBotNode(self.profile, dict(world=world, start=start, seed=seed, noise=noise, lidar=lidar), invalid, publish_clock)
        self.invalid_range_m = self._node.invalid_range_m
        self._lock = self._node.lock  # every clock step holds it
        self.logger = logging.getLogger(f"{__name__}.{next(_SERVER_IDS)}")
        self._graph: Graph | None = None
        self._thread: threading.Thread | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop_event: asyncio.Event | None = None
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._port: int | None = None
        self._slipped = False

    # ----- simulator-side API, safe from any thread -----------------------------------------------------
    @property
    def port(self) -> int:
        """The port the server listens on (known after ``start()``)."""
        if self._port is None:
            raise RuntimeError("the virtual TurtleBot3 is not running; call start() first")
        return self._port

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    @property
    def world(self):
        return self._node.robot.world

    @property
    def lidar(self):
        """The simulated LiDAR's LidarSpec."""
        return self._node.robot.lidar

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive() and self._port is not None

    def true_pose(self) -> np.ndarray:
        """Simulator only: the ground-truth pose [x, y, theta] in the world."""
        with self._lock:
            self._node.catch_up()
            return self._node.robot.true_pose()

    def command(self) -> tuple[float, float]:
        """The (v [m/s], w [rad/s]) the robot executes now, after the firmware's truncation and clamps."""
        with self._lock:
            return self._node.robot.last_command

    def sim_time(self) -> float:
        """Simulated seconds since the last reset."""
        with self._lock:
            self._node.catch_up()
            return self._node.robot.time()

    def events(self) -> list[dict[str, Any]]:
        """Simulator only: every event (collisions) since the start, oldest first."""
        with self._lock:
            self._node.catch_up()
            return list(self._node.events)

    @property
    def client_count(self) -> int:
        """How many clients are connected."""
        return len(self._graph.sessions) if self._graph is not None else 0

    def reset(self, start=None, *, seed: int | None = None) -> None:
        """Simulator only: the robot back to ``start`` (default: its first start), stopped; time continues."""
        self._node.reset(start, seed=seed)

    def place(self, pose) -> None:
        """Simulator only: put the robot at ``pose`` [x, y, theta], stopped."""
        with self._lock:
            self._node.catch_up()
            self._node.robot.place(pose)

    # ----- running -------------------------------------------------------------------------------------------
    def start(self, timeout_s: float = 5.0) -> VirtualTurtleBot:
        """Start serving in a background thread; returns once the port is bound."""
        if self.running:
            return self
        try:
            import websockets.asyncio.server  # noqa: F401
        except ImportError:
            raise MissingExtraError("websockets", "ros", "the virtual TurtleBot3 server") from None
        self._ready.clear()
        self._error = None
        self._thread = threading.Thread(target=self._thread_main, name="virtual-turtlebot3", daemon=True)
        self._thread.start()
        if not self._ready.wait(timeout_s):
            self.stop()
            raise RuntimeError(f"the virtual TurtleBot3 did not start within {timeout_s} s")
        if self._error is not None:
            self._thread.join(timeout_s)
            error, self._error = self._error, None
            raise ConfigError(f"cannot serve on {self.host}:{self._requested_port}: {error}") from error
        return self

    def stop(self, timeout_s: float = 5.0) -> None:
        """Close every connection and stop the server. Idempotent.

        Clients get ``_CLOSE_GRACE_S`` to answer the close handshake; one that does not (a
        frozen peer) is cut off, so stopping never waits on a client.
        """
        thread, loop = self._thread, self._loop
        if thread is None:
            return
        if loop is not None and self._stop_event is not None and not loop.is_closed():
            try:
                loop.call_soon_threadsafe(self._stop_event.set)
            except RuntimeError:  # the loop closed meanwhile
                pass
        thread.join(timeout_s)
        if thread.is_alive():
            raise RuntimeError(f"the virtual TurtleBot3 server did not stop within {timeout_s} s")
        self._thread = None
        self._port = None

    def __enter__(self) -> VirtualTurtleBot:
        return self.start()

    def __exit__(self, *exc) -> bool:
        self.stop()
        return False

    def serve_forever(self) -> None:
        """Serve in the foreground until Ctrl-C (the ``turtlelab serve`` command); Ctrl-C ends it quietly."""
        try:
            self.start()
            while self.running:
                time.sleep(0.2)
        except KeyboardInterrupt:
            pass
        finally:
            try:
                self.stop()
            except KeyboardInterrupt:  # a second Ctrl-C while stopping: the thread is a daemon, let it go
                pass

    # ----- the server thread ------------------------------------------------------------------------------------
    def _thread_main(self) -> None:
        try:
            asyncio.run(self._main())
        except BaseException as error:  # reported to start(); never escapes the thread
            if not self._ready.is_set():
                self._error = error
            else:
                self.logger.exception("the virtual TurtleBot3 server failed")
        finally:
            self._ready.set()

    async def _main(self) -> None:
        from websockets.asyncio.server import serve

        loop = asyncio.get_running_loop()
        self._loop = loop
        self._stop_event = asyncio.Event()
        self._graph = self._build_graph(loop)
        # no permessage-deflate, as rosbridge_server (its use_compression is False): on a local socket compressing
        # every frame costs both ends CPU for nothing
        async with serve(
            self._handle_client, self.host, self._requested_port, max_size=16 * 2**20, close_timeout=_CLOSE_GRACE_S, compression=None
        ) as server:
            self._port = server.sockets[0].getsockname()[1]
            self._node.epoch_s = time.time() - self._node.sim_s
            clock = asyncio.create_task(
                run_in_real_time(self._step, self.profile.tick_s, self.real_time_factor, self._on_jump, jump=not self._node.publish_clock)
            )
            self._ready.set()
            self.logger.info("virtual TurtleBot3 (%s, world %s) serving on %s", self.profile.name, self.world.name, self.url)
            try:
                await self._stop_event.wait()
            finally:
                clock.cancel()
                try:
                    await clock
                except asyncio.CancelledError:
                    pass
                for session in list(self._graph.sessions):
                    session.close()
                await self._close_connections(server)

    async def _close_connections(self, server) -> None:
        """Close every connection; cut off, after ``_CLOSE_GRACE_S``, any client that does not answer."""
        server.close()
        try:
            await asyncio.wait_for(server.wait_closed(), _CLOSE_GRACE_S)
            return
        except asyncio.TimeoutError:
            pass
        stuck = list(server.all_connections)
        if stuck:
            self.logger.warning("stopping: %d client(s) did not answer the close handshake within %g s; cut off", len(stuck), _CLOSE_GRACE_S)
        for connection in stuck:
            connection.transport.abort()
        for task in list(server.handler_tasks):  # connections still in their opening handshake
            task.cancel()
        try:
            await asyncio.wait_for(server.wait_closed(), _CLOSE_GRACE_S)
        except (asyncio.TimeoutError, asyncio.CancelledError):
            pass

    async def _handle_client(self, websocket) -> None:
        from websockets.exceptions import ConnectionClosed

        outbox: asyncio.Queue[str] = asyncio.Queue()

        def send(text: str) -> None:
            if outbox.qsize() >= _CLIENT_QUEUE_FRAMES:
                outbox.get_nowait()  # a client that cannot keep up loses its oldest frames
            outbox.put_nowait(text)

        peer = websocket.remote_address
        session = Session(self._graph, f"{peer[0]}:{peer[1]}" if peer else str(id(websocket)), send)

        async def write() -> None:
            while True:
                await websocket.send(await outbox.get())

        writer = asyncio.create_task(write())
        try:
            async for frame in websocket:
                if isinstance(frame, bytes):
                    try:
                        frame = frame.decode("utf-8")
                    except UnicodeDecodeError:
                        session.log(logging.ERROR, "dropped a binary frame that is not UTF-8 text (BSON/CBOR are not supported)")
                        continue
                try:
                    session.incoming(frame)
                except InputTooLong as error:
                    session.log(logging.ERROR, f"closing the connection: {error}")
                    await websocket.close(1009, "unfinished JSON too long")
                    break
                # frames already received do not make the loop wait: let the other clients and the clock
                # have their turn, or one client sending as fast as it can keeps everyone else waiting
                await asyncio.sleep(0)
        except ConnectionClosed:
            pass
        finally:
            session.close()
            writer.cancel()
            try:
                await writer
            except (asyncio.CancelledError, ConnectionClosed):
                pass

    # ----- the robot on the graph ---------------------------------------------------------------------------------
    def _build_graph(self, loop: asyncio.AbstractEventLoop) -> Graph:
        graph = Graph(self.profile, self._node.ros_time_s, loop.call_later, self.logger)
        graph.add_topic("/cmd_vel", self.profile.cmd_vel_canonical, on_message=self._on_cmd_vel)
        for name, type_name in PUBLISHED_TOPICS.items():
            if name != "/clock" or self._node.publish_clock:
                graph.add_topic(name, type_name)
        graph.add_service("/sim/reset", "std_srvs/Empty", self._on_reset)
        graph.add_topic("/sim/place", TOPIC_TYPES["/sim/place"], on_message=self._on_place)
        return graph

    def _on_place(self, message: dict) -> None:
        position, q = message["position"], message["orientation"]
        self.place((position["x"], position["y"], yaw_from_quaternion(q["x"], q["y"], q["z"], q["w"])))

    def _on_cmd_vel(self, message: dict) -> None:
        self._node.on_cmd_vel(message)

    def _on_reset(self, request: dict) -> dict:
        self.reset()
        return {}

    def _on_jump(self, behind_s: float) -> None:
        if not self._node.publish_clock:
            self.logger.warning("the server fell %.2f s behind real time; simulated time jumps", behind_s)
        elif not self._slipped:
            self._slipped = True  # said once: at a high real_time_factor on a busy machine it is the rule
            self.logger.info("the server cannot keep %g times real time; simulated time (on /clock) runs slower", self.real_time_factor)

    def _step(self, dt_s: float) -> None:
        graph = self._graph
        for topic, message in self._node.step(dt_s, graph.has_subscribers):
            graph.publish(topic, message)
