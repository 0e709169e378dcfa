"""A fake rosbridge link with a tiny fake Burger behind it, for the safety-layer tests.

The fake robot integrates the last /cmd_vel it received (ROS 2 semantics: it keeps it) and
publishes /odom at 50 Hz, /imu at 50 Hz and /scan at 10 Hz on a thread; each topic can be
silenced. The link records every /cmd_vel that went out, with its time. With ``clock_rate``
it is a simulator too: it publishes /clock every 5 ms of wall time, ``clock_rate`` times as
fast as the wall clock, until ``freeze_clock()``.
"""

from __future__ import annotations

import math
import threading
import time


class FakeLink:
    url = "ws://fake-robot:9090"

    def __init__(self, cmd_vel_type="geometry_msgs/msg/Twist", sensors=("odom", "scan", "imu"), clock_rate=None):
        self.cmd_vel_type = cmd_vel_type
        self.clock_rate = clock_rate
        self.clock_frozen = threading.Event()
        self.on_connection = lambda connected: None
        self.connected = False
        self.generation = 0
        self.closed = False
        self.sent: list[tuple[float, float, float]] = []  # (monotonic time, v, w) of each /cmd_vel that went out
        self.refused = 0  # publishes refused because disconnected or of an old generation
        self.advertised: dict[str, str] = {}
        self.subscriptions: dict[str, tuple[str, object]] = {}
        self.silent: set[str] = {k for k in ("odom", "scan", "imu") if k not in sensors}
        self.bad: set[str] = set()  # topics that send malformed messages
        self.pose = [0.0, 0.0, 0.0]
        self._command = (0.0, 0.0)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = None

    # ----- the link interface ------------------------------------------------------------------
    def open(self, timeout_s):
        self.connected, self.generation = True, 1
        self.on_connection(True)
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        if self.clock_rate is not None:
            threading.Thread(target=self._run_clock, daemon=True).start()

    def topic_type(self, topic, timeout_s):
        if topic == "/clock" and self.clock_rate is not None:
            return "rosgraph_msgs/msg/Clock"
        return self.cmd_vel_type if topic == "/cmd_vel" else ""

    def subscribe(self, topic, type_name, callback, queue_length=1, throttle_rate_ms=0):
        self.subscriptions[topic] = (type_name, callback)

    def advertise(self, topic, type_name):
        self.advertised[topic] = type_name

    def publish(self, topic, msg, generation):
        if not self.connected or generation != self.generation:
            self.refused += 1
            return False
        twist = msg.get("twist", msg)
        command = (twist["linear"]["x"], twist["angular"]["z"])
        with self._lock:
            self.sent.append((time.monotonic(), *command))
            self._command = command
        return True

    def close(self, timeout_s=2.0):
        self.closed, self.connected = True, False
        self._stop.set()

    # ----- test controls -------------------------------------------------------------------------
    def drop(self):
        self.connected = False
        self.on_connection(False)

    def restore(self):
        self.generation += 1
        self.connected = True
        self.on_connection(True)

    def sent_since(self, t):
        with self._lock:
            return [s for s in self.sent if s[0] >= t]

    @property
    def last_sent(self):
        with self._lock:
            return self.sent[-1][1:] if self.sent else None

    def freeze_clock(self):
        self.clock_frozen.set()

    # ----- the fake Burger -----------------------------------------------------------------------
    def _run_clock(self):
        t0 = time.monotonic()
        while not self._stop.wait(0.005) and not self.clock_frozen.is_set():
            sim_s = 100.0 + self.clock_rate * (time.monotonic() - t0)
            if "/clock" in self.subscriptions and self.connected:
                sec = int(sim_s)
                self.subscriptions["/clock"][1]({"clock": {"sec": sec, "nanosec": int((sim_s - sec) * 1e9)}})

    def _run(self):
        dt, k = 0.02, 0
        while not self._stop.wait(dt):
            with self._lock:
                v, w = self._command
            x, y, th = self.pose
            self.pose = [x + v * dt * math.cos(th), y + v * dt * math.sin(th), math.remainder(th + w * dt, 2 * math.pi)]
            self._emit("odom", self._odom(v, w))
            self._emit("imu", self._imu(w))
            if k % 5 == 0:
                self._emit("scan", self._scan())
            k += 1

    def _emit(self, key, msg):
        topic = f"/{key}"
        if key in self.silent or topic not in self.subscriptions or not self.connected:
            return
        self.subscriptions[topic][1]({"garbage": True} if key in self.bad else msg)

    def _quaternion(self):
        th = self.pose[2]
        return {"x": 0.0, "y": 0.0, "z": math.sin(th / 2), "w": math.cos(th / 2)}

    def _odom(self, v, w):
        x, y, _ = self.pose
        return {
            "pose": {"pose": {"position": {"x": x, "y": y, "z": 0.0}, "orientation": self._quaternion()}},
            "twist": {"twist": {"linear": {"x": v, "y": 0.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": w}}},
        }

    def _imu(self, w):
        return {"orientation": self._quaternion(), "angular_velocity": {"x": 0.0, "y": 0.0, "z": w}}

    def _scan(self):
        return {
            "angle_min": 0.0,
            "angle_increment": math.radians(1.0),
            "range_min": 0.12,
            "range_max": 3.5,
            "ranges": [1.0 if i % 7 else 0.0 for i in range(360)],
        }
