"""The virtual TurtleBot3: a simulated Burger served over rosbridge v2, like the real robot.

    with VirtualTurtleBot(world="parking", seed=1, profile="humble", port=0) as bot:
        print(bot.url)              # ws://127.0.0.1:<port>; any rosbridge client connects here
        ...
        bot.true_pose()             # simulator only: ground truth

or from a shell: ``turtlelab serve --world parking --profile humble`` (port 9090).

The server runs in a background thread with its own asyncio loop. Simulated time runs in
real time: a clock task advances the robot in steps of ``profile.tick_s`` paced by the wall
clock (``real_time_factor`` scales it) and publishes each topic at its rate:

==================  ===============================  =================================
topic               type                             what
==================  ===============================  =================================
/cmd_vel            Twist (TwistStamped on jazzy)    to the robot; linear.x, angular.z
/scan               sensor_msgs/LaserScan            LDS-01, 5 Hz, frame base_scan
/odom               nav_msgs/Odometry                odom -> base_footprint
/imu                sensor_msgs/Imu                  frame imu_link
/joint_states       sensor_msgs/JointState           wheel_left_joint, wheel_right_joint
/battery_state      sensor_msgs/BatteryState         a slow discharge (a stand-in)
/sim/ground_truth   nav_msgs/Odometry                simulator only: the true pose, frame world
/sim/events         std_msgs/String                  simulator only: JSON of collisions
==================  ===============================  =================================

Services: ``/rosapi/topics``, ``/rosapi/topic_type``, ``/rosapi/services``,
``/rosapi/service_type`` and, simulator only, ``/sim/reset`` (std_srvs/Empty).

The firmware's behaviour is kept (see :mod:`turtlelab.ros.profiles`): commands are
truncated and clamped as the firmware does; on ROS 2 profiles the robot keeps its last
command for ever when a client disappears (there is no cmd_vel timeout on a real ROS 2
TurtleBot3); on noetic it stops 0.5 s after the last command. The odom frame starts at
the world's start pose, as the simulator backend's odometry does.

Stamps are ROS time: the wall clock at ``start()`` plus the simulated time since.
"""

from __future__ import annotations

import argparse
import asyncio
import itertools
import json
import logging
import math
import threading
import time
from typing import Any

import numpy as np

from ..errors import ConfigError, MissingExtraError
from ..kinematics import unicycle_to_wheels, wheels_to_unicycle
from ..spec import Limits
from ..readings import Imu, Odometry
from ..ros.definitions import default_message, float32
from ..ros.messages import GRAVITY_MPS2, header_message, imu_message, odometry_message, scan_message
from ..ros.profiles import PROFILES, Profile, profile_named
from .robot import SimRobot
from .rosbridge import Graph, Session

__all__ = ["VirtualTurtleBot", "DEFAULT_PORT", "add_serve_arguments", "serve_command"]

DEFAULT_PORT = 9090
_CLIENT_QUEUE_FRAMES = 1000  # frames waiting for a slow client; the oldest is dropped beyond
_MAX_CATCH_UP_S = 0.5  # if the loop fell further behind than this, time jumps instead of replaying
_BATTERY_FULL_V, _BATTERY_EMPTY_V, _BATTERY_DRAIN_VPS = 12.4, 11.0, 1.0e-4  # the simulator's stand-in
_SERVER_IDS = itertools.count(1)


def _truncate(value: float, step: float) -> float:
    """``value`` truncated toward zero to a multiple of ``step`` (the 1e-9 absorbs float noise: 0.29 stays 0.29)."""
    return math.copysign(math.floor(abs(value) / step + 1e-9) * step, value)


class VirtualTurtleBot:
    """A simulated TurtleBot3 Burger behind a rosbridge v2 WebSocket server.

    world, start, seed, noise: as for :class:`turtlelab.sim.SimRobot`
    profile: "noetic", "humble" or "jazzy" (topic types, rates, firmware quirks)
    host, port: where to listen; port=0 picks a free port (see ``.port`` after ``start()``)
    invalid_range_m: what an invalid beam reads: 0.0 (LDS-01, the default), nan (LDS-02) or inf (Gazebo)
    real_time_factor: simulated seconds per wall second (1.0: real time)
    """

    def __init__(
        self,
        world="empty",
        *,
        start=None,
        seed: int | None = None,
        noise=True,
        profile: str | Profile = "humble",
        host: str = "127.0.0.1",
        port: int = DEFAULT_PORT,
        invalid_range_m: float = 0.0,
        real_time_factor: float = 1.0,
    ):
        self.profile = profile_named(profile)
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise ConfigError(f"port must be an integer in 0..65535 (0: any free port), got {port!r}")
        if not isinstance(host, str) or not host:
            raise ConfigError(f"host must be a non-empty string such as '127.0.0.1', got {host!r}")
        invalid = float(invalid_range_m) if isinstance(invalid_range_m, (int, float)) and not isinstance(invalid_range_m, bool) else None
        if invalid is None or not (invalid == 0.0 or math.isnan(invalid) or invalid == math.inf):
            raise ConfigError(f"invalid_range_m must be 0.0 (LDS-01), nan (LDS-02) or inf (Gazebo), got {invalid_range_m!r}")
        if not (isinstance(real_time_factor, (int, float)) and math.isfinite(real_time_factor) and real_time_factor > 0):
            raise ConfigError(f"real_time_factor must be a finite number > 0, got {real_time_factor!r}")
        self.host, self._requested_port = host, port
        self.invalid_range_m = invalid
        self.real_time_factor = float(real_time_factor)

        p = self.profile
        half_track = 0.080
        # the robot itself never clamps further than the firmware model below already did
        body_wheel_max = p.max_wheel_mps or (p.max_linear_mps + half_track * p.max_angular_radps)
        limits = Limits(p.max_linear_mps, p.max_angular_radps, half_track, body_wheel_max)
        self._robot = SimRobot(world, start=start, seed=seed, noise=noise, limits=limits)
        self._lock = threading.RLock()
        self.logger = logging.getLogger(f"{__name__}.{next(_SERVER_IDS)}")
        self._thread: threading.Thread | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop_event: asyncio.Event | None = None
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._port: int | None = None
        self._reset_clock_state()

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
        return self._robot.world

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive() and self._port is not None

    def true_pose(self) -> np.ndarray:
        """Simulator only: the ground-truth pose [x, y, theta] in the world."""
        with self._lock:
            return self._robot.true_pose()

    def command(self) -> tuple[float, float]:
        """The (v [m/s], w [rad/s]) the robot executes now, after the firmware's truncation and clamps."""
        with self._lock:
            return self._robot.last_command

    def sim_time(self) -> float:
        """Simulated seconds since the last reset."""
        with self._lock:
            return self._robot.time()

    def events(self) -> list[dict[str, Any]]:
        """Simulator only: every event (collisions) since the start, oldest first."""
        with self._lock:
            return list(self._events)

    @property
    def client_count(self) -> int:
        """How many clients are connected."""
        return len(self._graph.sessions) if self._graph is not None else 0

    def reset(self, start=None, *, seed: int | None = None) -> None:
        """Simulator only: the robot back to ``start`` (default: its first start), stopped; time continues."""
        with self._lock:
            self._robot.reset(start, seed=seed)
            self._robot_t0_s = self._sim_s
            self._wheel_angles_rad = np.zeros(2)
            self._v_prev_mps = 0.0
            self._next_scan_s = self._robot.lidar.period_s

    def place(self, pose) -> None:
        """Simulator only: put the robot at ``pose`` [x, y, theta], stopped."""
        with self._lock:
            self._robot.place(pose)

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
        """Close every connection and stop the server. Idempotent."""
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
        """Serve in the foreground until Ctrl-C (the ``turtlelab serve`` command)."""
        self.start()
        try:
            while self.running:
                time.sleep(0.2)
        except KeyboardInterrupt:
            pass
        finally:
            self.stop()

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
        async with serve(self._handle_client, self.host, self._requested_port, max_size=16 * 2**20) as server:
            self._port = server.sockets[0].getsockname()[1]
            clock = asyncio.create_task(self._run_clock())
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
                session.incoming(frame)
        except ConnectionClosed:
            pass
        finally:
            session.close()
            writer.cancel()
            try:
                await writer
            except (asyncio.CancelledError, ConnectionClosed):
                pass

    # ----- the ROS graph of the robot ------------------------------------------------------------------------
    def _build_graph(self, loop: asyncio.AbstractEventLoop) -> Graph:
        graph = Graph(self.profile, self._ros_time, loop.call_later, self.logger)
        graph.add_topic("/cmd_vel", self.profile.cmd_vel_canonical, on_message=self._on_cmd_vel)
        for name, type_name in (
            ("/scan", "sensor_msgs/LaserScan"),
            ("/odom", "nav_msgs/Odometry"),
            ("/imu", "sensor_msgs/Imu"),
            ("/joint_states", "sensor_msgs/JointState"),
            ("/battery_state", "sensor_msgs/BatteryState"),
            ("/sim/ground_truth", "nav_msgs/Odometry"),
            ("/sim/events", "std_msgs/String"),
        ):
            graph.add_topic(name, type_name)
        graph.add_service("/sim/reset", "std_srvs/Empty", self._on_reset)
        return graph

    def _on_reset(self, request: dict) -> dict:
        self.reset()
        return {}

    def _on_cmd_vel(self, message: dict) -> None:
        """The firmware: truncate to the command resolution, clamp the body, then each wheel on its own."""
        p = self.profile
        twist = message["twist"] if p.cmd_vel_stamped else message
        v, w = twist["linear"]["x"], twist["angular"]["z"]
        if p.command_step:
            v, w = _truncate(v, p.command_step), _truncate(w, p.command_step)
        v = min(max(v, -p.max_linear_mps), p.max_linear_mps)
        w = min(max(w, -p.max_angular_radps), p.max_angular_radps)
        # r phi_l = v - L w,  r phi_r = v + L w, each limited alone: a large v + w loses curvature
        wheels = unicycle_to_wheels(v, w)
        if p.max_wheel_mps and max(abs(wheels[0]), abs(wheels[1])) > p.max_wheel_mps:
            v_left, v_right = (min(max(x, -p.max_wheel_mps), p.max_wheel_mps) for x in wheels)
            v, w = wheels_to_unicycle(v_left, v_right)
        with self._lock:
            self._robot.drive(float(v), float(w))
            self._last_command_s = self._sim_s

    # ----- the clock ----------------------------------------------------------------------------------------------
    def _reset_clock_state(self) -> None:
        self._graph: Graph | None = None
        self._epoch_s = time.time()
        self._sim_s = 0.0  # simulated time since start(); never resets
        self._robot_t0_s = 0.0  # _sim_s at the robot's last reset
        self._last_command_s = 0.0
        self._wheel_angles_rad = np.zeros(2)
        self._v_prev_mps = 0.0
        self._events: list[dict[str, Any]] = []
        self._next_due: dict[str, float] = {}
        self._next_scan_s = self._robot.lidar.period_s

    def _ros_time(self) -> float:
        return self._epoch_s + self._sim_s

    def _ros_stamp_s(self, robot_time_s: float) -> float:
        """The ROS time [s] of a moment of the robot's own clock."""
        return self._epoch_s + self._robot_t0_s + robot_time_s

    async def _run_clock(self) -> None:
        loop = asyncio.get_running_loop()
        tick = self.profile.tick_s
        wall_start, ticks_done = loop.time(), 0
        self._epoch_s = time.time() - self._sim_s
        while True:
            due = int((loop.time() - wall_start) * self.real_time_factor / tick)
            if (due - ticks_done) * tick > _MAX_CATCH_UP_S:
                self.logger.warning("the server fell %.2f s behind real time; simulated time jumps", (due - ticks_done) * tick)
                self._step((due - ticks_done - 1) * tick)
                ticks_done = due - 1
            while ticks_done < due:
                self._step(tick)
                ticks_done += 1
            next_wall = wall_start + (ticks_done + 1) * tick / self.real_time_factor
            await asyncio.sleep(max(0.0, next_wall - loop.time()))

    def _due(self, topic: str, rate_hz: float) -> bool:
        """True once per period of ``rate_hz``, and only if someone listens."""
        period = 1.0 / rate_hz
        if self._sim_s + 1e-9 < self._next_due.get(topic, period):
            return False
        # the next multiple of the period: evenly spaced stamps, also after time jumped
        self._next_due[topic] = (math.floor(self._sim_s / period + 1e-9) + 1) * period
        return self._graph.has_subscribers(topic)

    def _advance_robot(self, dt_s: float) -> None:
        """The robot moves for ``dt_s`` at its current command; the wheels turn: phi += (v_wheel / r) dt."""
        robot = self._robot
        robot.sleep(dt_s)
        odom = robot.odometry()
        wheel_mps = np.array(unicycle_to_wheels(odom.v_mps, odom.w_radps, robot.spec.half_track_m))
        self._wheel_angles_rad += wheel_mps / robot.spec.wheel_radius_m * dt_s

    def _step(self, dt_s: float) -> None:
        p, robot, graph = self.profile, self._robot, self._graph
        outgoing: list[tuple[str, dict]] = []
        with self._lock:
            # the ROS 1 firmware's cmd_vel timeout: the robot stops cmd_timeout_s after the last command,
            # also in the middle of a long step (the catch-up jump of a server that fell behind)
            moving_s = dt_s
            if p.cmd_timeout_s is not None and robot.last_command != (0.0, 0.0):
                moving_s = min(dt_s, max(0.0, self._last_command_s + p.cmd_timeout_s - self._sim_s))
            if moving_s > 0.0:
                self._advance_robot(moving_s)
            if moving_s < dt_s:
                robot.stop()
                self._advance_robot(dt_s - moving_s)
            self._sim_s += dt_s
            odom = robot.odometry()
            wheel_mps = np.array(unicycle_to_wheels(odom.v_mps, odom.w_radps, robot.spec.half_track_m))
            accel_x = (odom.v_mps - self._v_prev_mps) / dt_s
            self._v_prev_mps = odom.v_mps
            for event in robot.pop_events():
                record = {"stamp_s": event.stamp_s, "kind": event.kind, **event.detail}
                self._events.append(record)
                outgoing.append(("/sim/events", {"data": json.dumps(record)}))

            if robot.time() + 1e-9 >= self._next_scan_s:
                # the next revolution after now: one scan per revolution, also after time jumped
                period_s = robot.lidar.period_s
                self._next_scan_s = (math.floor(robot.time() / period_s + 1e-9) + 1) * period_s
                if graph.has_subscribers("/scan"):
                    outgoing.append(("/scan", self._scan_message(robot.scan())))
            if self._due("/odom", p.odom_hz):
                outgoing.append(("/odom", self._odometry_message(odom.stamp_s, odom.pose, odom.v_mps, odom.w_radps, "odom")))
            if self._due("/sim/ground_truth", p.odom_hz):
                outgoing.append(("/sim/ground_truth", self._odometry_message(odom.stamp_s, robot.true_pose(), odom.v_mps, odom.w_radps, "world")))
            if self._due("/imu", p.imu_hz):
                outgoing.append(("/imu", self._imu_message(robot.imu(), accel_x, odom.v_mps)))
            if self._due("/joint_states", p.joint_states_hz):
                outgoing.append(("/joint_states", self._joint_states_message(odom.stamp_s, wheel_mps)))
            if self._due("/battery_state", p.battery_hz):
                outgoing.append(("/battery_state", self._battery_message(odom.stamp_s)))
        for topic, message in outgoing:
            graph.publish(topic, message)

    # ----- messages ------------------------------------------------------------------------------------------------
    def _scan_message(self, scan) -> dict:
        return scan_message(
            scan,
            self.profile,
            self._ros_stamp_s(scan.stamp_s),
            scan_time_s=self._robot.lidar.period_s,
            invalid_range_m=self.invalid_range_m,
            angle_max_rad=2.0 * math.pi,  # as the LDS-01 driver writes it; the beam count is len(ranges)
            intensities=np.where(scan.valid, 1000.0, 0.0),  # a stand-in: returns have a constant intensity, invalid beams none
        )

    def _odometry_message(self, stamp_s, pose, v_mps, w_radps, frame_id) -> dict:
        return odometry_message(Odometry(stamp_s, pose, v_mps, w_radps), self.profile, self._ros_stamp_s(stamp_s), frame_id)

    def _imu_message(self, imu: Imu, accel_x_mps2, v_mps) -> dict:
        # specific force in the body frame: a_x = dv/dt, a_y = v w (centripetal), a_z = g
        accel = (accel_x_mps2, v_mps * imu.yaw_rate_radps, GRAVITY_MPS2)
        return imu_message(imu, self.profile, self._ros_stamp_s(imu.stamp_s), accel)

    def _joint_states_message(self, stamp_s, wheel_mps) -> dict:
        velocity = wheel_mps if self.profile.joint_velocity_in_mps else wheel_mps / self._robot.spec.wheel_radius_m
        message = default_message("sensor_msgs/JointState", self.profile)
        message.update(
            header=header_message(self._ros_stamp_s(stamp_s), "base_link", self.profile),
            name=["wheel_left_joint", "wheel_right_joint"],
            position=self._wheel_angles_rad.tolist(),
            velocity=[float(x) for x in velocity],
            effort=[0.0, 0.0],
        )
        return message

    def _battery_message(self, stamp_s) -> dict:
        voltage = max(_BATTERY_EMPTY_V, _BATTERY_FULL_V - _BATTERY_DRAIN_VPS * self._sim_s)
        if self.profile.battery_percentage_0_100:
            percentage = 100.0 * (voltage - _BATTERY_EMPTY_V) / (_BATTERY_FULL_V - _BATTERY_EMPTY_V)
        else:
            percentage = voltage / 11.1  # the ROS 1 firmware's formula
        message = default_message("sensor_msgs/BatteryState", self.profile)
        message.update(
            header=header_message(self._ros_stamp_s(stamp_s), "", self.profile),
            voltage=float32(voltage),
            percentage=float32(percentage),
            design_capacity=float32(1.8),  # the Burger's 11.1 V 1800 mAh LiPo
            power_supply_status=2,  # DISCHARGING
            power_supply_technology=3,  # LIPO
            present=True,
            temperature=math.nan,  # not measured: NaN, as the message asks
        )
        return message


# ----- the command line -------------------------------------------------------------------------------------
def add_serve_arguments(parser: argparse.ArgumentParser) -> None:
    from ..world import world_names

    parser.add_argument("--world", default="empty", help=f"a shipped world ({', '.join(world_names())}) or a .toml path")
    parser.add_argument("--profile", default="humble", choices=sorted(PROFILES), help="the ROS distribution to imitate")
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (0.0.0.0: every interface)")
    parser.add_argument("--port", type=int, default=DEFAULT_PORT, help="WebSocket port (rosbridge's default: 9090)")
    parser.add_argument("--seed", type=int, default=None, help="seed of the robot's noise")
    parser.add_argument("--no-noise", action="store_true", help="a perfect robot: exact odometry and scans")


def serve_command(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(message)s")
    bot = VirtualTurtleBot(
        args.world, seed=args.seed, noise=not args.no_noise, profile=args.profile, host=args.host, port=args.port
    )
    bot.start()
    print(f"virtual TurtleBot3 ({args.profile}, world {bot.world.name}) on {bot.url}; Ctrl-C stops it", flush=True)
    bot.serve_forever()
    return 0
