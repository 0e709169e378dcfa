"""Latencies of the ros backend's safety layer against the virtual TurtleBot3, next to their targets.

    python benchmarks/bench_ros_safety.py

Each line: the median of N trials in wall time, the target it should meet, and the ratio.
``stalled_client()`` adds the server's side: a client streaming unterminated JSON, and a
frozen client at ``stop()``.
Everything runs on 127.0.0.1, so network latency is near zero: on Wi-Fi add its round trip.

The signal rows run a client process in a drive loop (humble profile: the robot keeps its
last command for ever) and send it SIGTERM or SIGHUP; they time the signal to the robot's
stop, seen on the robot's side. Their peer is the same client with the signal handlers
left out, as before they existed: how far the robot then drives in the next 3 s.
"""

from __future__ import annotations

import os
import signal
import statistics
import subprocess
import sys
import textwrap
import time
import warnings

import turtlelab
from turtlelab.sim.server import VirtualTurtleBot

TRIALS = 5


def until(condition, timeout_s=5.0):
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise TimeoutError("condition not met")
        time.sleep(0.001)
    return time.monotonic()


DRIVE_LOOP = textwrap.dedent(
    """
    import sys, turtlelab
    if sys.argv[2] == "without handlers":
        import turtlelab.robot.exit_stops as exit_stops
        exit_stops.watch = lambda robot: None
    robot = turtlelab.connect("ros", port=int(sys.argv[1]))
    print("CONNECTED", flush=True)
    while True:
        robot.drive(0.1, 0.0)
        robot.sleep(0.1)
    """
)


def signalled_client(signum: int, handlers: bool) -> tuple[float, float]:
    """(signal -> robot stopped [s] or inf, metres driven in the 3 s after the signal)."""
    with VirtualTurtleBot(world="empty", profile="humble", port=0, seed=1) as bot:
        mode = "with handlers" if handlers else "without handlers"
        with subprocess.Popen([sys.executable, "-c", DRIVE_LOOP, str(bot.port), mode], stdout=subprocess.PIPE, text=True) as client:
            assert client.stdout.readline().strip() == "CONNECTED"
            until(lambda: bot.command() == (0.1, 0.0))
            time.sleep(0.3)
            before = bot.true_pose()
            t_signal = time.monotonic()
            os.kill(client.pid, signum)
            try:
                stopped = until(lambda: bot.command() == (0.0, 0.0), timeout_s=3.0) - t_signal
            except TimeoutError:
                stopped = float("inf")
            client.wait(timeout=10)
            time.sleep(max(0.0, t_signal + 3.0 - time.monotonic()))
            driven = float(((bot.true_pose()[:2] - before[:2]) ** 2).sum() ** 0.5)
        return stopped, driven


def main() -> None:
    warnings.simplefilter("ignore")
    rows = {"connect (to first sensors)": [], "stop() -> robot stopped": [], "deadman: last drive() -> robot stopped": [],
            "keep-alive: largest gap between re-sends": [], "failed connect -> error (timeout 1 s)": []}
    for _ in range(TRIALS):
        bot = VirtualTurtleBot(world="empty", port=0, seed=1)
        sent = []  # arrival times of /cmd_vel at the robot
        original = bot._on_cmd_vel
        bot._on_cmd_vel = lambda m: (sent.append(time.monotonic()), original(m))
        with bot:
            t0 = time.monotonic()
            robot = turtlelab.connect("ros", port=bot.port)
            rows["connect (to first sensors)"].append(time.monotonic() - t0)

            robot.drive(0.1, 0.0)
            robot.sleep(1.0)
            gaps = [b - a for a, b in zip(sent, sent[1:]) if b > t0]
            rows["keep-alive: largest gap between re-sends"].append(max(gaps[1:]))
            t_stop = time.monotonic()
            robot.stop()
            rows["stop() -> robot stopped"].append(until(lambda: bot.command() == (0.0, 0.0)) - t_stop)

            robot.drive(0.1, 0.0)
            t_last = time.monotonic()
            until(lambda: bot.command() != (0.0, 0.0))
            rows["deadman: last drive() -> robot stopped"].append(until(lambda: bot.command() == (0.0, 0.0)) - t_last)
            robot.close()
        t0 = time.monotonic()
        try:
            turtlelab.connect("ros", port=9, connect_timeout_s=1.0)
        except ConnectionError:
            rows["failed connect -> error (timeout 1 s)"].append(time.monotonic() - t0)
    signals = {"SIGTERM": signal.SIGTERM, "SIGHUP": signal.SIGHUP}
    driven = {}
    for name, signum in signals.items():
        rows[f"{name} -> robot stopped"] = []
        for _ in range(TRIALS):
            stopped, metres = signalled_client(signum, handlers=True)
            rows[f"{name} -> robot stopped"].append(stopped)
            driven.setdefault(f"{name} with handlers", []).append(metres)
        stopped, metres = signalled_client(signum, handlers=False)
        driven[f"{name} without handlers (as before)"] = [metres]
    targets = {"SIGTERM -> robot stopped": 0.25, "SIGHUP -> robot stopped": 0.25,
               "connect (to first sensors)": 5.0, "stop() -> robot stopped": 0.1, "deadman: last drive() -> robot stopped": 0.6,
               "keep-alive: largest gap between re-sends": 0.2, "failed connect -> error (timeout 1 s)": 1.5}
    print(f"{'what':45s} {'median [s]':>11s} {'target [s]':>11s} {'ratio':>7s}")
    for name, values in rows.items():
        median = statistics.median(values)
        print(f"{name:45s} {median:11.3f} {targets[name]:11.3f} {median / targets[name]:7.2f}")
    print(f"\n{'a client in a drive loop, then the signal':45s} {'driven in the next 3 s [m]':>27s}")
    for name, values in driven.items():
        print(f"{name:45s} {statistics.median(values):27.3f}")


def _frozen_peer(port: int):
    """A raw socket that completes the WebSocket handshake, subscribes to /scan, and never reads or writes again."""
    import base64
    import os
    import socket

    sock = socket.create_connection(("127.0.0.1", port), timeout=5)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    key = base64.b64encode(os.urandom(16)).decode()
    sock.sendall(f"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                 f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n".encode())
    response = b""
    while b"\r\n\r\n" not in response:
        response += sock.recv(1)
    payload, mask = b'{"op": "subscribe", "topic": "/scan"}', os.urandom(4)
    sock.sendall(bytes([0x81, 0x80 | len(payload)]) + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))
    return sock


def stalled_client() -> None:
    """A client streams 1,000 unterminated 600-character frames while another calls a service every 20 ms; then a frozen client."""
    import json
    import threading

    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect

    rows = {"stalling client: 1,000 frames -> cut off": [], "well-behaved client meanwhile: longest wait": [],
            "stop() with a frozen client": []}
    for _ in range(TRIALS):
        bot = VirtualTurtleBot(world="empty", port=0, seed=1).start()
        waits, halt = [], threading.Event()

        def watch():
            with connect(bot.url) as ws:
                while not halt.is_set():
                    t0 = time.monotonic()
                    ws.send(json.dumps({"op": "call_service", "service": "/rosapi/services", "id": "w"}))
                    while json.loads(ws.recv(timeout=30)).get("id") != "w":
                        pass
                    waits.append(time.monotonic() - t0)
                    time.sleep(0.02)

        watcher = threading.Thread(target=watch, daemon=True)
        watcher.start()
        time.sleep(0.2)
        t0 = time.monotonic()
        with connect(bot.url) as attacker:
            attacker.send('{"op": "publish", "topic": "/cmd_vel", "msg": "')
            try:
                for _ in range(1000):
                    attacker.send("a" * 600)
                attacker.recv(timeout=30)  # a server that keeps the client: whatever it needs to catch up
            except (ConnectionClosed, TimeoutError):
                pass
        rows["stalling client: 1,000 frames -> cut off"].append(time.monotonic() - t0)
        time.sleep(0.5)
        halt.set()
        watcher.join(30)
        rows["well-behaved client meanwhile: longest wait"].append(max(waits))
        frozen = _frozen_peer(bot.port)
        time.sleep(1.0)
        t0 = time.monotonic()
        try:
            bot.stop()
        except RuntimeError:
            pass
        rows["stop() with a frozen client"].append(time.monotonic() - t0)
        frozen.close()
    targets = {"stalling client: 1,000 frames -> cut off": 1.0, "well-behaved client meanwhile: longest wait": 0.5,
               "stop() with a frozen client": 1.0}
    print(f"{'what':45s} {'median [s]':>11s} {'target [s]':>11s} {'ratio':>7s}")
    for name, values in rows.items():
        median = statistics.median(values)
        print(f"{name:45s} {median:11.3f} {targets[name]:11.3f} {median / targets[name]:7.2f}")


if __name__ == "__main__":
    main()
    stalled_client()
