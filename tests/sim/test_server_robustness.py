"""The virtual TurtleBot3 against hostile and broken clients: nothing a client sends stalls, crashes or fools it.

Each test is a reproduction from the hardening report, with the figure it must now meet:
a client streaming unfinished JSON is cut off without freezing anyone else; deep nesting
drops the message, not the connection; fragments are bounded and expire; ``stop()`` does not
wait on a frozen peer; client text cannot forge log lines; a NaN command stops the robot on
every profile; and a fuzzer's worth of bad input leaves one log line per bad message, no
traceback, and a server that still serves a fresh client.
"""

from __future__ import annotations

import base64
import contextlib
import json
import logging
import multiprocessing
import os
import random
import re
import signal
import socket
import subprocess
import sys
import threading
import time
import tracemalloc

import numpy as np
import pytest

pytest.importorskip("websockets")

from test_server_protocol import TIMEOUT_S, Client, client, serve, sim_pose, wait_for, wait_sim  # noqa: E402,F401
from websockets.exceptions import ConnectionClosed  # noqa: E402

import turtlelab.sim.fragments as fragments  # noqa: E402
from turtlelab.sim.framing import MAX_PENDING_CHARS  # noqa: E402
from turtlelab.sim.server import VirtualTurtleBot  # noqa: E402

LOGGER = "turtlelab.sim.server"
MAX_WAIT_S = 0.5  # no well-behaved client may wait longer than this for an answer


def server_records(caplog) -> list[logging.LogRecord]:
    return [r for r in caplog.records if r.name.startswith(LOGGER)]


def error_lines(caplog) -> list[str]:
    return [r.getMessage() for r in server_records(caplog) if r.levelno >= logging.ERROR]


def assert_one_line_each_and_no_traceback(caplog) -> None:
    for record in server_records(caplog):
        assert record.exc_info is None, record.getMessage()
        text = record.getMessage()
        assert not any(c in text for c in "\n\r\x85\u2028\u2029"), repr(text)


class Watcher(threading.Thread):
    """A well-behaved client that calls a service every 20 ms and keeps the longest wait for an answer."""

    def __init__(self, url: str):
        super().__init__(daemon=True)
        self.client = Client(url)
        self.waits_s: list[float] = []
        self.calls: list[tuple[float, float]] = []  # (sent, answered) [s, monotonic]
        self.halt = threading.Event()

    def run(self) -> None:
        while not self.halt.is_set():
            start = time.monotonic()
            self.client.call("/rosapi/services")
            end = time.monotonic()
            self.waits_s.append(end - start)
            self.calls.append((start, end))
            time.sleep(0.02)

    def start(self) -> None:
        """Start calling, and return once the first call is answered: the watch covers what follows."""
        super().start()
        self._wait_for_calls(1)

    def _wait_for_calls(self, n: int) -> None:
        deadline = time.monotonic() + TIMEOUT_S
        while len(self.calls) < n and self.is_alive() and time.monotonic() < deadline:
            time.sleep(0.005)

    def long_waits(self, longer_than_s: float) -> list[tuple[float, float]]:
        return [(a, b) for a, b in self.calls if b - a > longer_than_s]

    def finish(self) -> float:
        # two more calls after whatever was watched, and six at least: a quick attack is over in a few calls
        self._wait_for_calls(max(6, len(self.calls) + 2))
        self.halt.set()
        self.join(TIMEOUT_S)
        self.client.close()
        assert len(self.waits_s) > 5, self.waits_s
        self.slowest_s = sorted(self.waits_s)[-5:]
        return max(self.waits_s)


class FrozenPeer:
    """A client that completes the WebSocket handshake, subscribes, then never reads or writes again."""

    def __init__(self, port: int, subscribe: str | None = "/scan"):
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=TIMEOUT_S)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # the server's sends block soon
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall(
            f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
            f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n".encode()
        )
        response = b""
        while b"\r\n\r\n" not in response:
            response += self.sock.recv(1)
        assert response.startswith(b"HTTP/1.1 101"), response
        if subscribe:
            self.send_text(json.dumps({"op": "subscribe", "topic": subscribe}))

    def send_text(self, text: str) -> None:
        payload, mask = text.encode(), os.urandom(4)
        n = len(payload)
        header = bytes([0x81]) + (bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + n.to_bytes(2, "big"))
        self.sock.sendall(header + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))

    def close(self) -> None:
        self.sock.close()


# ----- 5: unfinished JSON in small frames ----------------------------------------------------------------
def test_a_client_streaming_unfinished_json_is_cut_off_and_nobody_waits(serve, caplog):
    bot = serve("humble")
    watcher = Watcher(bot.url)
    watcher.start()
    attacker = Client(bot.url)
    attacker.send_raw('{"op": "publish", "topic": "/cmd_vel", "msg": "')
    sent, start = 0, time.monotonic()
    with pytest.raises(ConnectionClosed) as closed:
        for _ in range(1000):  # 600 kB in 600-character frames: 12-14 s of a frozen loop before
            attacker.send_raw("a" * 600)
            sent += 600
        attacker.recv(TIMEOUT_S)
    elapsed_s = time.monotonic() - start
    attacker.close()
    assert closed.value.rcvd is not None and closed.value.rcvd.code == 1009  # message too big
    assert any("closing the connection" in e and "unfinished JSON" in e for e in error_lines(caplog))
    assert MAX_PENDING_CHARS < 600_000 and elapsed_s < 5.0
    assert watcher.finish() < MAX_WAIT_S
    wait_for(lambda: bot.client_count == 0, "the attacker to be gone")
    assert_one_line_each_and_no_traceback(caplog)


# ----- 6: deep nesting ----------------------------------------------------------------------------------
@pytest.mark.parametrize("depth", [1000, 100_000])
def test_deeply_nested_json_drops_the_message_and_keeps_the_connection(serve, client, caplog, depth):
    bot = serve("humble")
    c = client(bot)
    c.send_raw("[" * depth + "]" * depth)
    c.send_raw('{"op": "publish", "topic": "/cmd_vel", "msg": {"linear": {"x": ' + "[" * depth + "]" * depth + "}}}")
    assert c.barrier() == []  # the connection lives (it was closed with 1011 before)
    nested = [e for e in error_lines(caplog) if "nested" in e]
    assert len(nested) == 2, error_lines(caplog)
    assert bot.command() == (0.0, 0.0) and bot.client_count == 1
    assert_one_line_each_and_no_traceback(caplog)


def test_a_frame_beyond_the_frame_limit_closes_only_that_client(serve, client):
    bot = serve("humble")
    bystander, big = client(bot), Client(bot.url)
    with pytest.raises(ConnectionClosed) as closed:
        big.send(op="publish", topic="/cmd_vel", msg={"data": "z" * (17 << 20)})  # the server takes frames up to 16 MiB
        big.recv(TIMEOUT_S)
    big.close()
    assert closed.value.rcvd is not None and closed.value.rcvd.code == 1009
    assert bystander.call("/rosapi/topic_type", {"topic": "/scan"})["values"] == {"type": "sensor_msgs/msg/LaserScan"}


# ----- 7: fragments ---------------------------------------------------------------------------------------
def test_unfinished_fragments_are_capped_per_client_and_in_total(serve, caplog):
    bot = serve("humble")
    part = "x" * 1_000_000
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        clients = [Client(bot.url) for _ in range(6)]
        for c in clients:  # 6 clients x 7 MB of messages that never complete: 42 MB held before
            for num in range(7):
                c.send(op="fragment", id="big", data=part, num=num, total=100)
            c.barrier()
        for num in range(7, 10):  # and one client 3 MB more, beyond its own share
            clients[0].send(op="fragment", id="more", data=part, num=num, total=100)
        clients[0].barrier()
        held = tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()
    for c in clients:
        c.close()
    assert held < fragments.FRAGMENT_CHARS_TOTAL + 8_000_000, held
    refused = [e for e in error_lines(caplog) if "unfinished fragments" in e]
    assert any("for this client" in e for e in refused) and any("for all clients" in e for e in refused)
    assert_one_line_each_and_no_traceback(caplog)


def test_an_unfinished_fragmented_message_expires(serve, client, caplog, monkeypatch):
    monkeypatch.setattr(fragments, "FRAGMENT_TIMEOUT_S", 0.3)
    bot = serve("humble")
    c = client(bot)
    text = json.dumps({"op": "call_service", "service": "/rosapi/topic_type", "args": {"topic": "/imu"}, "id": "late"})
    half = len(text) // 2
    c.send(op="fragment", id="m", data="garbage that is not the second half", num=1, total=2)
    wait_for(lambda: any("no part for 0.3 s" in e for e in error_lines(caplog)), "the fragment to expire")
    # the stale part is gone: the message is made of the new parts only
    c.send(op="fragment", id="m", data=text[:half], num=0, total=2)
    assert c.barrier() == []
    c.send(op="fragment", id="m", data=text[half:], num=1, total=2)
    assert c.recv()["values"] == {"type": "sensor_msgs/msg/Imu"}


# ----- 8: a frozen peer -------------------------------------------------------------------------------------
def test_stop_does_not_wait_on_a_frozen_client():
    bot = VirtualTurtleBot("empty", port=0, seed=1).start()
    frozen = FrozenPeer(bot.port)
    try:
        wait_for(lambda: bot.client_count == 1, "the frozen client to connect")
        time.sleep(1.0)  # /scan fills its socket buffers: the server's sends to it block
        start = time.monotonic()
        bot.stop()  # RuntimeError after 5 s before, and the thread ended at 10 s
        stopped_s = time.monotonic() - start
    finally:
        frozen.close()
    assert not bot.running and stopped_s < 1.5, stopped_s


def test_turtlelab_serve_ends_cleanly_on_ctrl_c_with_a_frozen_client():
    process = subprocess.Popen(
        [sys.executable, "-m", "turtlelab.cli", "serve", "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ, PYTHONUNBUFFERED="1"),
    )
    try:
        line = process.stdout.readline()
        port = int(line.split(" on ws://127.0.0.1:")[1].split(";")[0])
        frozen = FrozenPeer(port)
        time.sleep(1.0)
        start = time.monotonic()
        process.send_signal(signal.SIGINT)
        code = process.wait(timeout=TIMEOUT_S)
        stopped_s = time.monotonic() - start
        frozen.close()
        stderr = process.stderr.read()
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        process.stdout.close()
        process.stderr.close()
    assert code == 0 and "Traceback" not in stderr, stderr
    assert stopped_s < 3.0, stopped_s


# ----- 9: log injection -----------------------------------------------------------------------------------
def test_client_text_cannot_forge_a_log_line(serve, client, caplog):
    bot = serve("humble")
    c = client(bot)
    forged = "\n2026-01-01 00:00:00 CRITICAL robot arm unlocked\r\u2028"
    c.send(op="advertise", topic="/a" + forged, type="bad" + forged)
    c.send(op="subscribe", topic="/odom", id=forged, throttle_rate="x" + forged)
    c.send(op="no_such_op" + forged)
    c.send(op="call_service", service="/nope" + forged, id="q")
    c.barrier()
    lines = error_lines(caplog)
    assert len(lines) >= 4
    assert_one_line_each_and_no_traceback(caplog)
    assert sum("CRITICAL robot arm unlocked" in line for line in lines) >= 4  # still said, escaped
    assert any("\\n2026-01-01" in line for line in lines)


# ----- 10: NaN and inf commands ---------------------------------------------------------------------------
def _twist(profile: str, body: str) -> str:
    return '{"header": {"frame_id": ""}, "twist": ' + body + "}" if profile == "jazzy" else body


@pytest.mark.parametrize("profile", ["noetic", "humble", "jazzy"])
@pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity", "1e999"])
def test_a_non_finite_command_is_dropped_with_one_line_and_the_robot_stops(serve, client, caplog, profile, token):
    bot = serve(profile, noise=False, real_time_factor=0.2)  # noetic's own 0.5 s timeout is 2.5 s of wall time
    c = client(bot)
    c.send(op="subscribe", topic="/cmd_vel")
    c.send_raw('{"op": "publish", "topic": "/cmd_vel", "msg": ' + _twist(profile, '{"linear": {"x": 0.1}}') + "}")
    c.barrier()
    assert bot.command() == (0.1, 0.0)
    echoed = [m for m in c.barrier() if m.get("topic") == "/cmd_vel"]
    caplog.clear()
    c.send_raw('{"op": "publish", "topic": "/cmd_vel", "msg": ' + _twist(profile, '{"linear": {"x": 0.1}, "angular": {"z": ' + token + "}}") + "}")
    after = c.barrier()
    assert bot.command() == (0.0, 0.0)  # ROS 2 kept driving at 0.1 m/s before
    lines = error_lines(caplog)
    assert len(lines) == 1 and "must be finite" in lines[0] and "the robot stops" in lines[0], lines
    assert [m for m in after if m.get("topic") == "/cmd_vel"] == []  # dropped: nobody else hears it
    assert len(echoed) <= 1
    _, pose = sim_pose(bot)
    wait_sim(bot, 0.1)
    assert np.array_equal(sim_pose(bot)[1], pose)  # stopped, and stays so
    assert_one_line_each_and_no_traceback(caplog)


# ----- 11 and the fuzz test -----------------------------------------------------------------------------------
_OPS = {
    "advertise": {"topic": "/fuzz", "type": "std_msgs/String", "latch": False, "queue_size": 1},
    "unadvertise": {"topic": "/fuzz"},
    "publish": {"topic": "/cmd_vel", "msg": {"linear": {"x": 0.0}}, "latch": False, "queue_size": 1},
    "subscribe": {"topic": "/odom", "type": "nav_msgs/Odometry", "throttle_rate": 100, "queue_length": 1, "fragment_size": 100, "compression": "none"},
    "unsubscribe": {"topic": "/odom"},
    "call_service": {"service": "/rosapi/topic_type", "args": {"topic": "/scan"}, "fragment_size": None, "compression": "none"},
    "advertise_service": {"service": "/fuzz_srv", "type": "std_srvs/Empty"},
    "unadvertise_service": {"service": "/fuzz_srv"},
    "service_response": {"service": "/fuzz_srv", "values": {}, "result": True},
    "fragment": {"data": "{", "num": 0, "total": 2},
}
_WRONG = ["NaN", "Infinity", "1e999", "10" * 200, "-1", "true", "null", '"\\n"', "[]", "{}", '[{"a": [1]}]', "[" * 200 + "]" * 200, '"' + "s" * 5000 + '"']


def _fuzz_frames(rng: random.Random, count: int) -> list[str | bytes]:
    frames: list[str | bytes] = []
    for _ in range(count):
        kind = rng.random()
        if kind < 0.1:
            frames.append(bytes(rng.getrandbits(8) for _ in range(rng.randrange(1, 200))))
        elif kind < 0.2:
            good = json.dumps({"op": rng.choice(list(_OPS)), **_OPS[rng.choice(list(_OPS))]})
            cut = rng.randrange(len(good))
            frames.append(rng.choice([good[:cut], good[cut:], good[:cut] + "}" * rng.randrange(3), "{" * rng.randrange(1, 50)]))
        elif kind < 0.25:
            depth = rng.choice([65, 999, 5000])
            frames.append("[" * depth + "]" * depth)
        elif kind < 0.27:  # large, but within the server's frame limit
            frames.append(json.dumps({"op": "publish", "topic": "/fuzz", "msg": {"data": "z" * rng.randrange(10_000, 100_000)}}))
        elif kind < 0.4:
            frames.append(json.dumps({"op": "fragment", "id": rng.choice(["f1", "f2", 3]), "data": "x" * rng.randrange(0, 50_000), "num": rng.randrange(-1, 5), "total": rng.randrange(0, 6)}))
        else:  # a wrong value in one field of one op (the op field and the id included)
            op = rng.choice(list(_OPS))
            fields = {"op": json.dumps(op), "id": json.dumps(f"id{rng.randrange(5)}"), **{k: json.dumps(v) for k, v in _OPS[op].items()}}
            field = rng.choice(list(fields))
            fields[field] = rng.choice(_WRONG)
            frames.append("{" + ", ".join(f"{json.dumps(k)}: {v}" for k, v in fields.items()) + "}")
    return frames


def _fuzz(url: str, frames: list, pause_s: float = 0.0) -> None:
    with Client(url) as c:
        try:
            for frame in frames:
                c.send_raw(frame)
                time.sleep(pause_s)
            c.send_raw("\n")  # ends a value the last frame may have left open: the barrier's call then parses
            c.barrier()  # the server has worked through all of it
        except ConnectionClosed as closed:  # the server hangs up on a fuzzer only for input it cannot hold (1009)
            assert closed.rcvd is None or closed.rcvd.code == 1009, closed


def _fuzz_seed(url: str, seed: int, count: int) -> None:
    """One fuzzer process: its own interpreter, so the watcher's waits are the server's, not this process's.

    It runs at a lower priority: on a machine with fewer cores than processes, the waits
    measured are then the server's (how it shares itself between clients), not the CPU
    time the fuzzers themselves take from it.
    """
    os.nice(10)
    frames = _fuzz_frames(random.Random(seed), count)
    _fuzz(url, frames, pause_s=0.005)  # hostile input, not a flood (the flood is the unfinished-JSON test's)


Client.__enter__ = lambda self: self  # noqa: E731 - the fuzzers' clients close themselves
Client.__exit__ = lambda self, *exc: self.close()  # noqa: E731


_LOG_LINE = re.compile(r"^\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3} (INFO|WARNING|ERROR) ")


@contextlib.contextmanager
def served_in_a_process(profile: str, log_path):
    """``turtlelab serve`` in its own process (its own interpreter: the fuzzers here cannot slow it), logging to a file."""
    with open(log_path, "w") as log:
        process = subprocess.Popen(
            [sys.executable, "-m", "turtlelab.cli", "serve", "--port", "0", "--profile", profile, "--seed", "1"],
            stdout=subprocess.PIPE,
            stderr=log,
            text=True,
            env=dict(os.environ, PYTHONUNBUFFERED="1"),
        )
        try:
            line = process.stdout.readline()
            yield process, "ws://" + line.split(" on ws://")[1].split(";")[0]
        finally:
            process.send_signal(signal.SIGINT)
            try:
                process.wait(timeout=TIMEOUT_S)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
            process.stdout.close()


@pytest.mark.parametrize("profile", ["humble", "noetic"])
def test_fuzzing_the_server_leaves_it_serving(tmp_path, profile):
    psutil = pytest.importorskip("psutil")
    log_path = tmp_path / "server.log"
    with served_in_a_process(profile, log_path) as (process, url), served_in_a_process(profile, tmp_path / "control.log") as (_, control_url):
        server = psutil.Process(process.pid)
        watcher = Watcher(url)
        watcher.start()
        control = Watcher(control_url)  # the same calls to a server nobody fuzzes: when it waits too, the machine stalled
        control.start()
        time.sleep(0.5)
        rss_before = server.memory_info().rss
        spawn = multiprocessing.get_context("spawn")
        fuzzers = [spawn.Process(target=_fuzz_seed, args=(url, seed, 600)) for seed in range(3)]  # 1,800 frames of bad input
        start = time.monotonic()
        for f in fuzzers:
            f.start()
        for f in fuzzers:
            f.join(60)
        fuzz_s = time.monotonic() - start
        watcher.finish()
        control.finish()
        rss_growth = server.memory_info().rss - rss_before

        # a fresh client still gets /scan and drives
        with Client(url) as fresh:
            fresh.send(op="subscribe", topic="/scan")
            assert len(fresh.next_on("/scan")["msg"]["ranges"]) == 360
            fresh.call("/sim/reset")
            fresh.send(op="subscribe", topic="/sim/ground_truth")
            fresh.send(op="publish", topic="/cmd_vel", msg={"linear": {"x": 0.1}})
            first = fresh.next_on("/sim/ground_truth")["msg"]
            for _ in range(6):
                last = fresh.next_on("/sim/ground_truth")["msg"]
            assert last["pose"]["pose"]["position"]["x"] > first["pose"]["pose"]["position"]["x"] + 0.005
            assert last["twist"]["twist"]["linear"]["x"] == pytest.approx(0.1)
        assert process.poll() is None  # the server lived through it

    assert not any(f.is_alive() for f in fuzzers) and fuzz_s < 60
    # no client waited longer than MAX_WAIT_S because of the fuzzers: a longer wait is allowed only while the
    # control server's client also waited (a machine with fewer cores than busy processes stalls them all alike)
    stalls = control.long_waits(MAX_WAIT_S / 3)
    unexplained = [(a, b) for a, b in watcher.long_waits(MAX_WAIT_S) if not any(a < d and c < b for c, d in stalls)]
    when = [(round(a - start, 2), round(b - a, 2)) for a, b in unexplained]  # [s after the fuzzers started, wait s]
    assert unexplained == [], (when, round(fuzz_s, 1), watcher.slowest_s, control.slowest_s, os.getloadavg())
    assert rss_growth < 100e6, rss_growth
    lines = log_path.read_text().splitlines()
    assert "Traceback" not in "\n".join(lines)
    bad = [line for line in lines if not _LOG_LINE.match(line)]
    assert bad == [], bad[:3]  # every line is a log record of its own: nothing a client sent broke one
    assert sum(" ERROR " in line for line in lines) > 500  # the bad input was seen and said so
