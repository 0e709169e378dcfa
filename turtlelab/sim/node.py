"""The simulated TurtleBot3's ROS side: its topics, its firmware, and what it publishes at each clock step.

What the robot's own nodes do on a real Burger (turtlebot3_node, the LiDAR driver), done
for a :class:`SimRobot`:

==================  ===============================  =================================
topic               type                             what
==================  ===============================  =================================
/cmd_vel            Twist (TwistStamped on jazzy)    to the robot; linear.x, angular.z
/scan               sensor_msgs/LaserScan            LDS-01 at 5 Hz (LDS-02: 5-6 Hz), frame base_scan
/odom               nav_msgs/Odometry                odom -> base_footprint
/imu                sensor_msgs/Imu                  frame imu_link
/joint_states       sensor_msgs/JointState           wheel_left_joint, wheel_right_joint
/battery_state      sensor_msgs/BatteryState         a slow discharge (a stand-in)
/sim/ground_truth   nav_msgs/Odometry                simulator only: the true pose, frame world
/sim/events         std_msgs/String                  simulator only: JSON of collisions
/clock              rosgraph_msgs/Clock              simulated time, 100 Hz (as Gazebo's, for use_sim_time)
==================  ===============================  =================================

plus, simulator only, the service ``/sim/reset`` (std_srvs/Empty) and the topic ``/sim/place``
(geometry_msgs/Pose: put the robot there, stopped, as a student carries it to its start mark). The odom frame starts at
the world's start pose, as the simulator backend's odometry does. Stamps are ROS time:
``epoch_s`` (the wall clock when serving began) plus the simulated time since.

Every method takes the node's lock: the server's loop steps the clock while other
threads read the pose.
"""

from __future__ import annotations

import json
import math
import threading
from typing import Any

import numpy as np

from ..errors import MessageError
from ..kinematics import unicycle_to_wheels
from ..readings import Odometry
from ..ros.definitions import default_message, float32
from ..ros.messages import GRAVITY_MPS2, cmd_vel_from_message, header_message, imu_message, odometry_message, scan_message, stamp_message
from ..ros.profiles import Profile
from ..ros.topics import TOPIC_TYPES
from .clock import CLOCK_HZ, Rates
from .firmware import Firmware
from .robot import SimRobot

__all__ = ["TurtleBotNode", "PUBLISHED_TOPICS"]

# topic -> canonical type of what the robot publishes (turtlelab.ros.topics); /cmd_vel is the profile's
PUBLISHED_TOPICS = {
    topic: TOPIC_TYPES[topic] for topic in ("/scan", "/odom", "/imu", "/joint_states", "/battery_state", "/sim/ground_truth", "/sim/events", "/clock")
}
_BATTERY_FULL_V, _BATTERY_EMPTY_V, _BATTERY_DRAIN_VPS = 12.4, 11.0, 1.0e-4  # the simulator's stand-in
_BATTERY_DESIGN_CAPACITY_AH = 1.8  # the Burger's 11.1 V 1800 mAh LiPo
_MAX_PENDING_S = 0.05  # the robot moves at least this often [s of simulated time], messages due or not


class TurtleBotNode:
    """A SimRobot behind the TurtleBot3's topics, with ``profile``'s firmware, rates and quirks.

    ``invalid_range_m``: what an invalid beam reads (0.0 LDS-01, nan LDS-02, inf Gazebo; None: the LiDAR's own);
    ``publish_clock``: publish simulated time on /clock (a simulator does; False imitates a real robot).
    """

    def __init__(self, profile: Profile, robot_options: dict[str, Any], invalid_range_m: float | None = None, publish_clock: bool = True):
        self.profile = profile
        self.firmware = Firmware(profile)
        self.robot = SimRobot(**robot_options, limits=self.firmware.limits)
        self.invalid_range_m = self.robot.lidar.invalid_value if invalid_range_m is None else invalid_range_m
        self.publish_clock = publish_clock
        self.lock = threading.RLock()
        self.epoch_s = 0.0  # ROS time of simulated time 0 [s]
        self.sim_s = 0.0  # simulated time since serving began; never resets
        self.events: list[dict[str, Any]] = []
        self._rates = Rates()
        self._robot_t0_s = 0.0  # sim_s at the robot's last reset
        self._last_command_s = 0.0
        self._wheel_angles_rad = np.zeros(2)
        self._v_prev_mps = 0.0
        self._accel_x_mps2 = 0.0
        self._pending_s = 0.0  # simulated time the robot has not moved through yet (see step)
        self._new_events: list[dict[str, Any]] = []  # events not yet published
        self._next_scan_s = self.robot.next_revolution_s  # robot time [s] of the next scan to publish

    # ----- commands and resets -----
    def on_cmd_vel(self, message: dict) -> None:
        """A /cmd_vel from a client, through the firmware; a non-finite one stops the robot and raises MessageError."""
        with self.lock:
            self.catch_up()  # the old command drove until now
            try:
                v, w = self.firmware.execute(*cmd_vel_from_message(message, self.profile))
            except MessageError as error:
                self.robot.stop()
                raise MessageError(f"{error}; the robot stops") from None
            self.robot.drive(v, w)
            self._last_command_s = self.sim_s

    def reset(self, start=None, *, seed: int | None = None) -> None:
        """The robot back to ``start`` (default: its first start), stopped; time continues."""
        with self.lock:
            self.catch_up()
            self._new_events.clear()
            self.robot.reset(start, seed=seed)
            self._robot_t0_s = self.sim_s
            self._wheel_angles_rad = np.zeros(2)
            self._v_prev_mps = 0.0
            self._next_scan_s = self.robot.next_revolution_s

    def ros_time_s(self) -> float:
        return self.epoch_s + self.sim_s

    def _ros_stamp_s(self, robot_time_s: float) -> float:
        """The ROS time [s] of a moment of the robot's own clock (which restarts at each reset)."""
        return self.epoch_s + self._robot_t0_s + robot_time_s

    # ----- one clock step -----
    def step(self, dt_s: float, has_subscribers) -> list[tuple[str, dict]]:
        """Advance ``dt_s`` of simulated time; the (topic, message) pairs due now that someone listens to.

        The robot itself moves only when something needs its state (a message is due, a command
        arrives, ``_MAX_PENDING_S`` passed): between those moments it drives its command
        unchanged, so one longer step of the simulator is the same motion, and much cheaper
        when the clock runs many times faster than real time.
        """
        p, robot = self.profile, self.robot
        outgoing: list[tuple[str, dict]] = []
        with self.lock:
            self.sim_s += dt_s
            self._pending_s += dt_s

            def due(topic: str, rate_hz: float) -> bool:
                return self._rates.due(topic, rate_hz, self.sim_s) and has_subscribers(topic)

            scan_due = robot.time() + self._pending_s + 1e-9 >= self._next_scan_s
            due_topics = {topic for topic, rate_hz in self._message_rates().items() if due(topic, rate_hz)}
            if due_topics or scan_due or self._pending_s >= _MAX_PENDING_S:
                outgoing.extend(self._publish_state(due_topics, has_subscribers))
            # /clock last: when a client hears that time t has come, the messages of time t are already there
            if self.publish_clock and due("/clock", CLOCK_HZ):
                outgoing.append(("/clock", {"clock": stamp_message(self.ros_time_s(), p)}))
        return outgoing

    def _message_rates(self) -> dict[str, float]:
        p = self.profile
        return {
            "/odom": p.odom_hz,
            "/sim/ground_truth": p.odom_hz,
            "/imu": p.imu_hz,
            "/joint_states": p.joint_states_hz,
            "/battery_state": p.battery_hz,
        }

    def catch_up(self) -> None:
        """Move the robot through the simulated time that passed since it last moved (under the lock)."""
        with self.lock:
            dt_s, self._pending_s = self._pending_s, 0.0
            if dt_s <= 0.0:
                return
            robot = self.robot
            # the ROS 1 firmware's cmd_vel timeout: the robot stops cmd_timeout_s after the last command,
            # also in the middle of a long step (the catch-up jump of a server that fell behind)
            then_s = self.sim_s - dt_s
            moving_s = dt_s if robot.last_command == (0.0, 0.0) else self.firmware.moving_s(dt_s, then_s, self._last_command_s)
            if moving_s > 0.0:
                self._advance_robot(moving_s)
            if moving_s < dt_s:
                robot.stop()
                self._advance_robot(dt_s - moving_s)
            odom = robot.odometry()
            self._accel_x_mps2 = (odom.v_mps - self._v_prev_mps) / dt_s
            self._v_prev_mps = odom.v_mps
            for event in robot.pop_events():
                record = {"stamp_s": event.stamp_s, "kind": event.kind, **event.detail}
                self.events.append(record)
                self._new_events.append(record)

    def _publish_state(self, due_topics: set[str], has_subscribers) -> list[tuple[str, dict]]:
        p, robot = self.profile, self.robot
        self.catch_up()
        outgoing = [("/sim/events", {"data": json.dumps(record)}) for record in self._new_events]
        self._new_events.clear()
        odom = robot.odometry()
        wheel_mps = np.array(unicycle_to_wheels(odom.v_mps, odom.w_radps, robot.spec.half_track_m))
        if robot.time() + 1e-9 >= self._next_scan_s:
            # one scan per revolution, the latest; the next when the revolution under way ends, also after time jumped
            self._next_scan_s = robot.next_revolution_s
            if has_subscribers("/scan"):
                outgoing.append(("/scan", self._scan_message(robot.scan())))
        if "/odom" in due_topics:
            outgoing.append(("/odom", odometry_message(odom, p, self._ros_stamp_s(odom.stamp_s))))
        if "/sim/ground_truth" in due_topics:
            truth = Odometry(odom.stamp_s, robot.true_pose(), odom.v_mps, odom.w_radps)
            outgoing.append(("/sim/ground_truth", odometry_message(truth, p, self._ros_stamp_s(odom.stamp_s), "world")))
        if "/imu" in due_topics:
            imu = robot.imu()
            # specific force in the body frame: a_x = dv/dt, a_y = v w (centripetal), a_z = g
            accel = (self._accel_x_mps2, odom.v_mps * imu.yaw_rate_radps, GRAVITY_MPS2)
            outgoing.append(("/imu", imu_message(imu, p, self._ros_stamp_s(imu.stamp_s), accel)))
        if "/joint_states" in due_topics:
            outgoing.append(("/joint_states", self._joint_states_message(odom.stamp_s, wheel_mps)))
        if "/battery_state" in due_topics:
            outgoing.append(("/battery_state", self._battery_message(odom.stamp_s)))
        return outgoing

    def _advance_robot(self, dt_s: float) -> None:
        """The robot moves for ``dt_s`` at its current command; the wheels turn: phi += (v_wheel / r) dt."""
        robot = self.robot
        robot.sleep(dt_s)
        odom = robot.odometry()
        wheel_mps = np.array(unicycle_to_wheels(odom.v_mps, odom.w_radps, robot.spec.half_track_m))
        self._wheel_angles_rad += wheel_mps / robot.spec.wheel_radius_m * dt_s

    # ----- the messages only the robot sends -----
    def _scan_message(self, scan) -> dict:
        lidar = self.robot.lidar
        return scan_message(
            scan,
            self.profile,
            self._ros_stamp_s(scan.stamp_s),
            scan_time_s=self.robot.scan_revolution.period_s,  # this revolution's (the LDS-02's vary)
            invalid_range_m=self.invalid_range_m,
            angle_max_rad=lidar.header_angle_max_rad,  # as the driver writes it; the beam count is len(ranges)
            intensities=np.where(scan.valid, 1000.0, 0.0),  # a stand-in: returns have a constant intensity
            header_range_m=lidar.header_range_m,
        )

    def _joint_states_message(self, stamp_s: float, wheel_mps: np.ndarray) -> dict:
        velocity = wheel_mps if self.profile.joint_velocity_in_mps else wheel_mps / self.robot.spec.wheel_radius_m
        message = default_message("sensor_msgs/JointState", self.profile)
        message.update(
            header=header_message(self._ros_stamp_s(stamp_s), "base_link", self.profile),
            name=["wheel_left_joint", "wheel_right_joint"],
            position=self._wheel_angles_rad.tolist(),
            velocity=[float(x) for x in velocity],
            effort=[0.0, 0.0],
        )
        return message

    def _battery_message(self, stamp_s: float) -> dict:
        voltage = max(_BATTERY_EMPTY_V, _BATTERY_FULL_V - _BATTERY_DRAIN_VPS * self.sim_s)
        if self.profile.battery_percentage_0_100:
            percentage = 100.0 * (voltage - _BATTERY_EMPTY_V) / (_BATTERY_FULL_V - _BATTERY_EMPTY_V)
        else:
            percentage = voltage / 11.1  # the ROS 1 firmware's formula
        message = default_message("sensor_msgs/BatteryState", self.profile)
        message.update(
            header=header_message(self._ros_stamp_s(stamp_s), "", self.profile),
            voltage=float32(voltage),
            percentage=float32(percentage),
            design_capacity=float32(_BATTERY_DESIGN_CAPACITY_AH),
            power_supply_status=2,  # DISCHARGING
            power_supply_technology=3,  # LIPO
            present=True,
            temperature=math.nan,  # not measured: NaN, as the message asks
        )
        return message
