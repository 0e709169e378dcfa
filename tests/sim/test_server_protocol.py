"""The virtual TurtleBot3 speaks rosbridge v2 as the reference server does: one test per op.

A raw WebSocket client (websockets' sync client) talks JSON to a server on an ephemeral
port. Errors are checked where the reference puts them: in the server's log, with the
connection still open. A service call after the bad input is the barrier that proves it:
the session answers messages in order.

The server runs in real time, and these tests must hold on a loaded machine too: rates are
checked from the messages' stamps (simulated time), never from arrival times; motion from
simulated time; throttling by the order of messages around a barrier and by counts that a
working throttle can never exceed; waits poll for a condition with a generous timeout
rather than sleep a fixed time and hope. ``stall`` freezes the server's clock, as a
starved CPU does, to test what happens after it.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import time

import numpy as np
import pytest

pytest.importorskip("websockets")

from websockets.sync.client import connect  # noqa: E402

from turtlelab.errors import ConfigError  # noqa: E402
from turtlelab.sim.server import VirtualTurtleBot  # noqa: E402

LOGGER = "turtlelab.sim.server"
TIMEOUT_S = 10.0  # how long anything may take on a loaded machine before a test gives up


def _no_nan(token):
    raise AssertionError(f"the server sent the non-JSON token {token}")


class Client:
    """A bare rosbridge client: JSON in, JSON out, nothing else."""

    def __init__(self, url: str):
        self._stack = contextlib.ExitStack()
        self.ws = self._stack.enter_context(connect(url, open_timeout=5, close_timeout=1))
        self._ids = 0

    def send(self, **message) -> None:
        self.ws.send(json.dumps(message))

    def send_raw(self, frame) -> None:
        self.ws.send(frame)

    def recv(self, timeout_s: float = TIMEOUT_S) -> dict:
        return json.loads(self.ws.recv(timeout=timeout_s), parse_constant=_no_nan)

    def collect(self, duration_s: float) -> list[dict]:
        """Every message that arrives within ``duration_s``."""
        end, out = time.monotonic() + duration_s, []
        while (left := end - time.monotonic()) > 0:
            try:
                out.append(self.recv(left))
            except TimeoutError:
                break
        return out

    def next_on(self, topic: str, timeout_s: float = TIMEOUT_S) -> dict:
        end = time.monotonic() + timeout_s
        while True:
            message = self.recv(max(end - time.monotonic(), 0.001))
            if message.get("topic") == topic:
                return message

    def take(self, topic: str, count: int, timeout_s: float = TIMEOUT_S) -> list[dict]:
        """The next ``count`` messages on ``topic`` (others skipped), however long they take up to ``timeout_s``."""
        end = time.monotonic() + timeout_s
        return [self.next_on(topic, max(end - time.monotonic(), 0.001)) for _ in range(count)]

    def take_each(self, counts: dict[str, int], timeout_s: float = TIMEOUT_S) -> dict[str, list[dict]]:
        """The next ``counts[topic]`` messages on each topic, gathered in one pass."""
        end = time.monotonic() + timeout_s
        got: dict[str, list[dict]] = {topic: [] for topic in counts}
        while any(len(got[topic]) < n for topic, n in counts.items()):
            message = self.recv(max(end - time.monotonic(), 0.001))
            if len(got.get(message.get("topic"), counts)) < counts.get(message.get("topic"), 0):
                got[message["topic"]].append(message)
        return got

    def publish_together(self, topic: str, messages: list[dict]) -> None:
        """Several publishes in one frame: the server handles them in one go, microseconds apart."""
        self.send_raw("".join(json.dumps({"op": "publish", "topic": topic, "msg": m}) for m in messages))

    def call(self, service: str, args=None, **extra) -> dict:
        """call_service and wait for its reply, skipping topic traffic."""
        self._ids += 1
        cid = f"call:{self._ids}"
        message = {"op": "call_service", "service": service, "id": cid, **extra}
        if args is not None:
            message["args"] = args
        self.send(**message)
        end = time.monotonic() + TIMEOUT_S
        while True:
            reply = self.recv(max(end - time.monotonic(), 0.001))
            if reply.get("op") == "service_response" and reply.get("id") == cid:
                return reply

    def barrier(self) -> list[dict]:
        """Everything the server sent before it answered a service call made now."""
        self._ids += 1
        cid = f"barrier:{self._ids}"
        self.send(op="call_service", service="/rosapi/services", id=cid)
        seen = []
        end = time.monotonic() + TIMEOUT_S
        while True:
            message = self.recv(max(end - time.monotonic(), 0.001))
            if message.get("id") == cid:
                return seen
            seen.append(message)

    def close(self) -> None:
        self._stack.close()


@pytest.fixture
def serve():
    """serve(profile=..., world=..., **options) -> a running VirtualTurtleBot, stopped after the test."""
    bots = []

    def start(profile="humble", world="empty", **options):
        options.setdefault("seed", 1)
        bot = VirtualTurtleBot(world, profile=profile, port=0, **options).start(timeout_s=5)
        bots.append(bot)
        return bot

    yield start
    for bot in bots:
        bot.stop(timeout_s=5)


@pytest.fixture
def client(serve):
    clients = []

    def open_client(bot):
        c = Client(bot.url)
        clients.append(c)
        return c

    yield open_client
    for c in clients:
        c.close()


def errors(caplog) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.name.startswith(LOGGER) and r.levelno >= logging.ERROR]


def time_jumps(caplog) -> int:
    """How often the server fell so far behind real time that simulated time jumped (it logs each)."""
    return sum(1 for r in caplog.records if r.name.startswith(LOGGER) and "simulated time jumps" in r.getMessage())


def stamp_s(message: dict) -> float:
    """The header stamp of a published message [s of ROS time]."""
    stamp = message["msg"]["header"]["stamp"]
    return stamp["sec"] + 1e-9 * stamp["nanosec"] if "sec" in stamp else stamp["secs"] + 1e-9 * stamp["nsecs"]


def wait_for(condition, what: str, timeout_s: float = TIMEOUT_S) -> None:
    """Poll ``condition()`` until it holds; fail naming ``what`` after ``timeout_s``."""
    end = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > end:
            raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")
        time.sleep(0.005)


def sim_pose(bot) -> tuple[float, np.ndarray]:
    """(simulated time [s], true pose) read at one instant: no clock step between the two."""
    while True:
        t_s = bot.sim_time()
        pose = bot.true_pose()
        if bot.sim_time() == t_s:
            return t_s, pose


def wait_sim(bot, duration_s: float) -> None:
    """Wait until ``duration_s`` of simulated time has passed, however long that takes in wall time."""
    t_end = bot.sim_time() + duration_s
    wait_for(lambda: bot.sim_time() >= t_end, f"{duration_s} s of simulated time")


def stall(bot, duration_s: float) -> None:
    """Freeze the server's clock for ``duration_s`` of wall time, as a starved CPU would."""
    with bot._lock:  # every clock step takes this lock: the server's loop waits inside its next step
        time.sleep(duration_s)


def assert_on_grid(stamps: list[float], period_s: float, jumps: int) -> None:
    """Each message newer than the one before, and exactly one period after it.

    Only a logged time jump may break the rhythm, at most twice each: the topic's first
    message after the jump is stamped when the jump ends, and the next one on the period's
    grid again (as a ROS timer that fired late keeps its phase).
    """
    gaps = np.diff(stamps)
    assert np.all(gaps > 0), gaps
    assert np.count_nonzero(~np.isclose(gaps, period_s, rtol=0, atol=5e-6)) <= 2 * jumps, gaps


# ----- subscribe / unsubscribe --------------------------------------------------------------------------
def test_subscribe_delivers_odom_and_scan_at_their_rates(serve, client, caplog):
    wall_before_s = time.time()
    bot = serve("humble")
    c = client(bot)
    c.send(op="subscribe", topic="/odom", id="odom")
    c.send(op="subscribe", topic="/scan", type="sensor_msgs/msg/LaserScan")
    got = c.take_each({"/odom": 8, "/scan": 3})
    odom, scans = got["/odom"], got["/scan"]
    wall_after_s = time.time()
    assert all(m["op"] == "publish" and set(m) == {"op", "topic", "msg"} for m in odom + scans)
    # the rates, in ROS time: /odom at 20 Hz on ROS 2, the LDS-01 turning at 5 Hz
    for messages_on, period_s in ((odom, 0.05), (scans, 0.2)):
        assert_on_grid([stamp_s(m) for m in messages_on], period_s, time_jumps(caplog))
    # ROS time is the wall clock: from the server's start on, never ahead of now
    stamps = [stamp_s(m) for m in odom + scans]
    assert wall_before_s - 1e-3 <= min(stamps) and max(stamps) <= wall_after_s + 1e-3


def test_subscribe_throttle_rate_drops_messages_inside_the_window(serve, client):
    bot = serve("humble")
    c = client(bot)
    c.send(op="advertise", topic="/chatter", type="std_msgs/String")
    c.send(op="subscribe", topic="/chatter", throttle_rate=500)
    c.barrier()
    c.publish_together("/chatter", [{"data": "a"}, {"data": "b"}, {"data": "c"}])
    assert [m["msg"]["data"] for m in c.barrier()] == ["a"]  # b and c came inside a's window
    time.sleep(0.5)  # a's window has closed: it opened before the barrier's reply was sent
    c.send(op="publish", topic="/chatter", msg={"data": "d"})
    assert [m["msg"]["data"] for m in c.barrier()] == ["d"]  # b and c were dropped, not sent late


def test_throttle_with_queue_length_delivers_the_newest_late(serve, client):
    bot = serve("humble")
    c = client(bot)
    c.send(op="advertise", topic="/chatter", type="std_msgs/String")
    c.send(op="subscribe", topic="/chatter", throttle_rate=500, queue_length=2)
    c.barrier()
    sent_at_s = time.monotonic()
    c.publish_together("/chatter", [{"data": x} for x in "abcd"])
    assert [m["msg"]["data"] for m in c.barrier()] == ["a"]  # the others wait for a's window to close
    # the newest two, oldest first, one per window: c and d pushed b out of the queue of two
    late = [m["msg"]["data"] for m in c.take("/chatter", 2)]
    assert late == ["c", "d"]
    assert time.monotonic() - sent_at_s >= 2 * 0.5  # d waited for two windows to close


def test_a_late_flush_never_lets_a_newer_message_overtake_a_queued_one(serve, client):
    bot = serve("humble")
    c = client(bot)
    c.send(op="subscribe", topic="/odom", throttle_rate=300, queue_length=1)
    c.next_on("/odom")
    time.sleep(0.12)  # a newer /odom waits in the queue for the window to open...
    stall(bot, 0.6)  # ...the flush comes late, and the server's jump publishes a newer one first
    stamps = [stamp_s(m) for m in c.take("/odom", 3)]
    assert np.all(np.diff(stamps) > 0), stamps  # in order: each message newer than the one before


def test_after_a_time_jump_each_revolution_is_scanned_once(serve, client, caplog):
    bot = serve("humble")
    c = client(bot)
    c.send(op="subscribe", topic="/scan")
    before = stamp_s(c.next_on("/scan"))
    stall(bot, 0.8)  # beyond what the server replays: simulated time jumps
    after = [stamp_s(m) for m in c.take("/scan", 3)]
    jumps = time_jumps(caplog)
    assert jumps >= 1
    # a scan is stamped at the end of its revolution: whole revolutions apart, none sent twice,
    # and one revolution apart except across a jump
    revolutions = np.diff([before, *after]) / 0.2
    assert np.allclose(revolutions, np.round(revolutions), atol=1e-4) and np.all(revolutions > 0.5), revolutions
    assert np.count_nonzero(np.round(revolutions) != 1) <= jumps, revolutions


def test_unsubscribe_stops_delivery(serve, client):
    bot = serve("humble")
    c = client(bot)
    c.send(op="subscribe", topic="/odom")
    c.next_on("/odom")
    c.send(op="unsubscribe", topic="/odom")
    c.barrier()  # whatever was queued before the unsubscribe has arrived now
    assert [m for m in c.collect(0.3) if m.get("topic") == "/odom"] == []


def test_unsubscribe_by_id_keeps_the_other_subscription(serve, client, caplog):
    bot = serve("humble")
    c = client(bot)
    c.send(op="subscribe", topic="/odom", id="fast")
    c.send(op="subscribe", topic="/odom", id="slow", throttle_rate=300)
    # the fastest subscription sets the rate: every /odom message, 0.05 s apart
    assert_on_grid([stamp_s(m) for m in c.take("/odom", 6)], 0.05, time_jumps(caplog))
    unsubscribed_at_s = time.monotonic()
    c.send(op="unsubscribe", topic="/odom", id="fast")
    c.barrier()
    slow = [c.next_on("/odom")]  # the 300 ms one is still there...
    slow += [m for m in c.collect(0.4) if m.get("topic") == "/odom"]
    window_s = time.monotonic() - unsubscribed_at_s
    # ...alone: everything after the barrier was sent after the unsubscribe, at least 0.3 s apart
    assert len(slow) <= math.floor(window_s / 0.3) + 1, (len(slow), window_s)


# ----- publish -----------------------------------------------------------------------------------------
def test_publish_cmd_vel_drives_the_robot(serve, client):
    bot = serve("humble", noise=False)
    c = client(bot)
    c.send(op="publish", topic="/cmd_vel", msg={"linear": {"x": 0.1, "y": 0.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": 0.0}})
    c.barrier()
    assert bot.command() == (0.1, 0.0)
    t1_s, pose1 = sim_pose(bot)
    wait_sim(bot, 0.3)
    t2_s, pose2 = sim_pose(bot)
    # a perfect robot: straight ahead at exactly 0.1 m/s of simulated time
    ahead = np.array([math.cos(pose1[2]), math.sin(pose1[2]), 0.0])
    assert pose2 == pytest.approx(pose1 + 0.1 * (t2_s - t1_s) * ahead, abs=1e-9)
    assert t2_s - t1_s >= 0.3


def test_publish_fills_missing_fields_and_casts_ints_to_float(serve, client):
    bot = serve("humble")
    c = client(bot)
    c.send(op="subscribe", topic="/cmd_vel")
    c.send(op="publish", topic="/cmd_vel", msg={"angular": {"z": 1}})  # no linear at all, an int for a float
    echo = c.next_on("/cmd_vel")["msg"]
    assert echo == {"linear": {"x": 0.0, "y": 0.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": 1.0}}
    assert isinstance(echo["angular"]["z"], float)
    assert bot.command() == (0.0, 1.0)


@pytest.mark.parametrize(
    "msg, logged",
    [
        ({"linear": {"x": 0.1}, "speed": 1.0}, "does not have a field speed"),
        ({"linear": {"x": "fast"}}, "requires a float64 for field linear.x, but got a str"),
        ({"linear": {"x": None}}, "requires a float64 for field linear.x, but got a NoneType"),  # NaN arrives as null
        ({"linear": [0.1, 0, 0]}, "requires a geometry_msgs/Vector3 for field linear, but got a list"),
        ("0.1", "Expected a JSON object for type geometry_msgs/Twist but received a str"),
    ],
)
def test_publish_of_a_bad_message_is_logged_and_dropped(serve, client, caplog, msg, logged):
    bot = serve("humble")
    c = client(bot)
    c.send(op="publish", topic="/cmd_vel", msg=msg)
    assert c.call("/rosapi/topics")["result"] is True  # the connection lives on
    assert bot.command() == (0.0, 0.0)
    assert any(logged in e for e in errors(caplog)), errors(caplog)


def test_publish_on_an_unknown_topic_cannot_infer_its_type(serve, client, caplog):
    bot = serve("humble")
    c = client(bot)
    c.send(op="publish", topic="/nobody", msg={"data": "x"})
    c.barrier()
    assert any("Cannot infer topic type for topic /nobody" in e for e in errors(caplog))


def test_jazzy_wants_twiststamped_on_cmd_vel(serve, client, caplog):
    bot = serve("jazzy")
    c = client(bot)
    assert c.call("/rosapi/topic_type", {"topic": "/cmd_vel"})["values"] == {"type": "geometry_msgs/msg/TwistStamped"}
    c.send(op="publish", topic="/cmd_vel", msg={"linear": {"x": 0.1}})  # a Twist: refused
    c.barrier()
    assert bot.command() == (0.0, 0.0)
    assert any("TwistStamped does not have a field linear" in e for e in errors(caplog))
    c.send(op="publish", topic="/cmd_vel", msg={"header": {"frame_id": ""}, "twist": {"linear": {"x": 0.1}}})
    c.barrier()
    assert bot.command() == (0.1, 0.0)


# ----- advertise / unadvertise ---------------------------------------------------------------------------
def test_advertise_creates_a_topic_other_clients_can_use(serve, client):
    bot = serve("humble")
    talker, listener = client(bot), client(bot)
    talker.send(op="advertise", topic="/chatter", type="std_msgs/String")
    talker.barrier()
    topics = talker.call("/rosapi/topics")["values"]
    assert dict(zip(topics["topics"], topics["types"]))["/chatter"] == "std_msgs/msg/String"
    listener.send(op="subscribe", topic="/chatter")
    listener.barrier()
    talker.send(op="publish", topic="/chatter", msg={"data": "hello"})
    assert listener.next_on("/chatter")["msg"] == {"data": "hello"}

    listener.send(op="unsubscribe", topic="/chatter")
    talker.send(op="unadvertise", topic="/chatter")
    listener.barrier()
    talker.barrier()
    assert "/chatter" not in talker.call("/rosapi/topics")["values"]["topics"]


def test_advertise_with_a_conflicting_type_is_refused(serve, client, caplog):
    bot = serve("humble")
    c = client(bot)
    c.send(op="advertise", topic="/cmd_vel", type="sensor_msgs/LaserScan")
    c.send(op="advertise", topic="/odd", type="not a type")
    c.send(op="advertise", topic="/odd2", type="geometry_msgs/msg/Twist/extra")
    c.barrier()
    assert c.call("/rosapi/topic_type", {"topic": "/cmd_vel"})["values"]["type"] == "geometry_msgs/msg/Twist"
    text = "\n".join(errors(caplog))
    assert "Tried to register topic /cmd_vel with type sensor_msgs/LaserScan but it is already established with type geometry_msgs/msg/Twist" in text
    assert "not a type is not a valid type string" in text
    assert "/odd" not in c.call("/rosapi/topics")["values"]["topics"]


def test_noetic_speaks_two_part_type_names_only(serve, client, caplog):
    bot = serve("noetic")
    c = client(bot)
    topics = c.call("/rosapi/topics")["values"]
    assert dict(zip(topics["topics"], topics["types"]))["/scan"] == "sensor_msgs/LaserScan"
    c.send(op="subscribe", topic="/scan", type="sensor_msgs/msg/LaserScan")
    c.barrier()
    assert any("sensor_msgs/msg/LaserScan is not a valid type string" in e for e in errors(caplog))


# ----- call_service --------------------------------------------------------------------------------------
def test_call_service_success_shape(serve, client):
    bot = serve("humble")
    c = client(bot)
    c.send(op="call_service", service="/rosapi/topic_type", args={"topic": "/scan"}, id="q1")
    reply = c.recv()
    assert reply == {"op": "service_response", "service": "/rosapi/topic_type", "values": {"type": "sensor_msgs/msg/LaserScan"}, "result": True, "id": "q1"}
    # the spec's list form of args, and no id: no id in the reply
    c.send(op="call_service", service="/rosapi/topic_type", args=["/odom"])
    assert c.recv() == {"op": "service_response", "service": "/rosapi/topic_type", "values": {"type": "nav_msgs/msg/Odometry"}, "result": True}
    assert c.call("/rosapi/topic_type", {"topic": "/nothing"})["values"] == {"type": ""}
    services = c.call("/rosapi/services")["values"]["services"]
    assert {"/rosapi/topics", "/rosapi/topic_type", "/sim/reset"} <= set(services)


def test_call_service_failure_shape(serve, client, caplog):
    bot = serve("humble")
    c = client(bot)
    c.send(op="call_service", service="/no_such_service", id="q2")
    assert c.recv() == {"op": "service_response", "service": "/no_such_service", "values": "Service /no_such_service does not exist", "result": False, "id": "q2"}
    reply = c.call("/rosapi/topic_type", {"topik": "/scan"})
    assert reply["result"] is False and isinstance(reply["values"], str) and "topik" in reply["values"]
    reply = c.call("/rosapi/topic_type", {"topic": 3})
    assert reply["result"] is False and "topic" in reply["values"]
    assert len([e for e in errors(caplog) if "call_service" in e]) == 3


def test_sim_reset_service_puts_the_robot_back(serve, client):
    bot = serve("humble", world="square", noise=False)
    c = client(bot)
    start = bot.true_pose()
    c.send(op="publish", topic="/cmd_vel", msg={"linear": {"x": 0.15}})
    wait_for(lambda: bot.true_pose()[0] > start[0] + 0.03, "the robot to drive 3 cm")
    assert c.call("/sim/reset") == {"op": "service_response", "service": "/sim/reset", "values": {}, "result": True, "id": "call:1"}
    assert bot.true_pose() == pytest.approx(start) and bot.command() == (0.0, 0.0)


def test_client_advertised_service_is_called_through_the_server(serve, client):
    bot = serve("humble")
    provider, caller = client(bot), client(bot)
    provider.send(op="advertise_service", service="/add", type="std_srvs/SetBool")
    provider.barrier()
    caller.send(op="call_service", service="/add", args={"data": True}, id="mine")
    request = provider.recv()
    assert request["op"] == "call_service" and request["service"] == "/add" and request["args"] == {"data": True}
    provider.send(op="service_response", service="/add", id=request["id"], values={"success": True, "message": "ok"}, result=True)
    assert caller.recv() == {"op": "service_response", "service": "/add", "values": {"success": True, "message": "ok"}, "result": True, "id": "mine"}
    provider.send(op="unadvertise_service", service="/add")
    provider.barrier()
    assert caller.call("/add")["values"] == "Service /add does not exist"


# ----- encoding, malformed input, fragments ---------------------------------------------------------------------
def test_nan_and_inf_travel_as_null(serve, client, tmp_path):
    void = tmp_path / "void.toml"
    void.write_text('name = "void"\n')  # nothing for the LiDAR to see
    bot = serve("humble", world=str(void), invalid_range_m=math.nan, real_time_factor=5.0)  # the battery reports at 1 Hz
    c = client(bot)
    c.send(op="subscribe", topic="/scan")
    c.send(op="subscribe", topic="/battery_state")
    scan = c.next_on("/scan")["msg"]  # parsed with NaN/Infinity tokens forbidden
    assert len(scan["ranges"]) == 360 and all(r is None for r in scan["ranges"])  # nothing in reach
    battery = c.next_on("/battery_state")["msg"]
    assert battery["temperature"] is None  # not measured: NaN in the message


def test_inf_for_gazebo_like_scans_is_null_too(serve, client, tmp_path):
    wall = tmp_path / "wall.toml"
    wall.write_text('name = "wall"\n[[wall]]\nfrom = [1.0, -10.0]\nto = [1.0, 10.0]\n')  # 1 m ahead, nothing behind
    bot = serve("humble", world=str(wall), invalid_range_m=math.inf, noise=False)
    c = client(bot)
    c.send(op="subscribe", topic="/scan")
    ranges = c.next_on("/scan")["msg"]["ranges"]
    # the LiDAR sits 32 mm behind the axle: beam 0 reads 1.032 m; the beams facing backwards see nothing
    assert ranges[0] == pytest.approx(1.032, abs=1e-6)
    assert ranges[180] is None and all(isinstance(r, float) for r in ranges[:60])


@pytest.mark.parametrize(
    "frame, logged",
    [
        ("not json at all", None),  # kept in the buffer; dropped when the next message arrives
        ("[1, 2, 3]", "without an op"),
        ('{"topic": "/odom"}', "without an op"),
        ('{"op": "status", "level": "error", "msg": "x"}', "Unknown operation: status"),
        ('{"op": "set_level", "level": "info"}', "Unknown operation: set_level"),
        ('{"op": "subscribe"}', "subscribe: Expected a topic field but none was found."),
        ('{"op": "subscribe", "topic": 5}', "subscribe: Expected field topic to be one of (str)"),
        ('{"op": "subscribe", "topic": "/odom", "throttle_rate": "fast"}', "Expected field throttle_rate to be one of (int)"),
        ('{"op": "subscribe", "topic": "/odom", "compression": "png"}', "compression 'png' is not supported"),
        (b"\xff\xfe\x00", "binary frame"),
    ],
)
def test_malformed_input_is_logged_and_the_connection_survives(serve, client, caplog, frame, logged):
    bot = serve("humble")
    c = client(bot)
    c.send_raw(frame)
    replies = c.barrier()  # nothing comes back for bad input, and the next call is answered
    assert replies == []
    if logged is not None:
        assert any(logged in e for e in errors(caplog)), errors(caplog)
    assert bot.running and bot.client_count == 1


def test_garbage_before_a_message_is_dropped_and_the_message_processed(serve, client, caplog):
    bot = serve("humble")
    c = client(bot)
    c.send_raw("{garbage")
    c.send_raw('{"op": "call_service", "service": "/rosapi/topic_type", "args": {"topic": "/imu"}, "id": "after"}')
    assert c.recv()["values"] == {"type": "sensor_msgs/msg/Imu"}
    assert any("dropped input that is not JSON" in e for e in errors(caplog))


def test_several_messages_in_one_frame_and_one_message_over_two_frames(serve, client):
    bot = serve("humble")
    c = client(bot)
    one = json.dumps({"op": "call_service", "service": "/rosapi/topic_type", "args": {"topic": "/odom"}, "id": "a"})
    two = json.dumps({"op": "call_service", "service": "/rosapi/topic_type", "args": {"topic": "/scan"}, "id": "b"})
    c.send_raw(one + two)
    assert [c.recv()["id"], c.recv()["id"]] == ["a", "b"]
    c.send_raw(one[:20])
    c.send_raw(one[20:])
    assert c.recv()["id"] == "a"


def test_fragments_are_reassembled(serve, client):
    bot = serve("humble")
    c = client(bot)
    text = json.dumps({"op": "call_service", "service": "/rosapi/topic_type", "args": {"topic": "/joint_states"}, "id": "frag"})
    parts = [text[i : i + 25] for i in range(0, len(text), 25)]
    for num in reversed(range(len(parts))):  # in any order
        c.send(op="fragment", id="big", data=parts[num], num=num, total=len(parts))
    assert c.recv() == {"op": "service_response", "service": "/rosapi/topic_type", "values": {"type": "sensor_msgs/msg/JointState"}, "result": True, "id": "frag"}


# ----- several clients, disconnects, the firmware's behaviour ---------------------------------------------------
def test_several_clients_at_once_and_one_dropping_out(serve, client, caplog):
    bot = serve("humble")
    clients = [client(bot) for _ in range(3)]
    for c in clients:
        c.send(op="subscribe", topic="/odom")
    for c in clients:
        assert c.next_on("/odom")["msg"]["child_frame_id"] == "base_footprint"
    clients[0].ws.close()
    wait_for(lambda: bot.client_count == 2, "the server to notice the closed connection")
    for c in clients[1:]:  # the others are still served, message after message
        assert_on_grid([stamp_s(m) for m in c.take("/odom", 4)], 0.05, time_jumps(caplog))


def test_ros2_robot_keeps_driving_when_its_client_disappears(serve):
    bot = serve("humble", noise=False)
    c = Client(bot.url)
    c.send(op="publish", topic="/cmd_vel", msg={"linear": {"x": 0.1}})
    c.barrier()
    c.ws.close()  # the laptop is gone; nobody stops the robot
    wait_for(lambda: bot.client_count == 0, "the server to notice the closed connection")
    wait_sim(bot, 0.6)  # longer than the ROS 1 firmware's 0.5 s timeout
    assert bot.command() == (0.1, 0.0)
    t1_s, pose1 = sim_pose(bot)
    wait_sim(bot, 0.1)
    t2_s, pose2 = sim_pose(bot)
    assert pose2[0] - pose1[0] == pytest.approx(0.1 * (t2_s - t1_s), abs=1e-9) and t2_s > t1_s


@pytest.mark.parametrize("stall_s", [0.0, 0.8], ids=["on time", "after a time jump"])
def test_noetic_robot_stops_half_a_second_after_the_last_command(serve, client, stall_s):
    bot = serve("noetic", noise=False)
    c = client(bot)
    start = bot.true_pose()
    c.send(op="publish", topic="/cmd_vel", msg={"linear": {"x": 0.1}})
    c.barrier()
    stall(bot, stall_s)  # 0.8 s: simulated time jumps across the whole timeout in one step
    wait_for(lambda: bot.command() == (0.0, 0.0), "the firmware's timeout")
    # exactly 0.5 s at 0.1 m/s of simulated time: from the step after the command to the timeout
    assert bot.true_pose() - start == pytest.approx([0.1 * 0.5, 0.0, 0.0], abs=1e-9)
    _, pose = sim_pose(bot)
    wait_sim(bot, 0.1)
    assert np.array_equal(sim_pose(bot)[1], pose)  # and it stays stopped


@pytest.mark.parametrize(
    "profile, sent, executed",
    [
        # ROS 2 node: 0.01 resolution truncated toward zero
        ("humble", (0.129, -0.015), (0.12, -0.01)),
        ("humble", (0.29, 0.0), (0.2108, 0.0)),  # body clamp 0.033 * 2 pi * 61 / 60 = 0.2108 m/s
        # each wheel alone to 0.267 m/s: (0.2 - 0.16, 0.2 + 0.16) -> (0.04, 0.267): curvature lost
        ("humble", (0.2, 2.0), ((0.04 + 0.267) / 2, (0.267 - 0.04) / 0.16)),
        ("noetic", (0.129, -0.015), (0.129, -0.015)),  # ROS 1 firmware: exact up to the spec limits
        ("noetic", (0.5, -5.0), (0.22, -2.84)),
    ],
)
def test_commands_pass_through_the_firmware_model(serve, client, profile, sent, executed):
    bot = serve(profile, real_time_factor=0.1)  # the noetic timeout of 0.5 s simulated is 5 s of wall time
    c = client(bot)
    c.send(op="publish", topic="/cmd_vel", msg={"linear": {"x": sent[0]}, "angular": {"z": sent[1]}})
    c.barrier()
    assert bot.command() == pytest.approx(executed, abs=2e-4)


# ----- the server object ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "options, message",
    [
        ({"profile": "humbel"}, "Did you mean 'humble'"),
        ({"port": -1}, "port must be an integer in 0..65535"),
        ({"port": "9090"}, "port must be an integer"),
        ({"invalid_range_m": 1.0}, "invalid_range_m must be 0.0 (LDS-01), nan (LDS-02) or inf (Gazebo)"),
        ({"real_time_factor": 0}, "real_time_factor must be a finite number > 0"),
    ],
)
def test_bad_options_are_config_errors(options, message):
    with pytest.raises(ConfigError, match=None) as info:
        VirtualTurtleBot("empty", **options)
    assert message in str(info.value)


def test_a_busy_port_is_a_clear_error(serve):
    bot = serve("humble")
    with pytest.raises(ConfigError, match=f"cannot serve on 127.0.0.1:{bot.port}"):
        VirtualTurtleBot("empty", port=bot.port).start()


def test_context_manager_stops_and_frees_the_port():
    with VirtualTurtleBot("empty", port=0) as bot:
        port = bot.port
        Client(bot.url).close()
    assert not bot.running
    with VirtualTurtleBot("empty", port=port) as again:  # the port is free again
        assert again.port == port
