"""The rosbridge connection under the ros backend: roslibpy, with publishing made safe.

roslibpy queues every publish made while the connection is down and sends the whole queue
when it comes back: for /cmd_vel that would be a burst of stale velocity commands. A
:class:`RosbridgeLink` never hands roslibpy a message it may queue. Each publish carries
the *generation* of the connection it was meant for (a counter bumped on every
(re)connect) and the moment it was made; when roslibpy finally runs the send, the message
goes out only if it is still the same connection and younger than ``max_age_s``.

The backend talks to this small interface (``open``, ``subscribe``, ``advertise``,
``publish``, ``topic_type``, ``close``, ``connected``, ``generation`` and the
``on_connection`` callback), so its safety logic is tested with a fake link.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

from ..errors import MissingExtraError, TurtlelabError

__all__ = ["RosbridgeLink", "RobotConnectionError", "import_roslibpy"]

LOGGER = logging.getLogger("turtlelab.robot")


class RobotConnectionError(TurtlelabError, ConnectionError):
    """rosbridge could not be reached, or the connection to it was lost."""


def import_roslibpy():
    """The roslibpy module; MissingExtraError naming the extra when it is not installed."""
    try:
        import roslibpy
    except ImportError:
        raise MissingExtraError("roslibpy", "ros", "The real-robot backend (turtlelab.connect('ros'))") from None
    return roslibpy


class RosbridgeLink:
    """One rosbridge v2 connection through roslibpy.

    ``on_connection(connected: bool)`` is called on roslibpy's loop thread after every
    (re)connect (True) and every loss (False); keep it short.
    """

    def __init__(self, host: str, port: int, *, transport: str = "asyncio", max_age_s: float = 0.2):
        self.host, self.port = host, port
        self.url = f"ws://{host}:{port}"
        self.transport = transport
        self.max_age_s = max_age_s
        self.on_connection: Callable[[bool], None] = lambda connected: None
        self._lock = threading.Lock()
        self._generation = 0
        self._connected = False
        self._advertised: dict[str, str] = {}
        self._topics = []  # roslibpy Topics we subscribed through (kept for unsubscribe)
        self._ros = None

    # ----- state ---------------------------------------------------------------------------
    @property
    def connected(self) -> bool:
        return self._connected

    @property
    def generation(self) -> int:
        """Bumped on every (re)connect: a message made for one connection never goes out on the next."""
        return self._generation

    # ----- lifecycle -------------------------------------------------------------------------
    def open(self, timeout_s: float) -> None:
        """Connect; RobotConnectionError naming the URL if that fails within ``timeout_s``."""
        roslibpy = import_roslibpy()

        link = self

        class PreparedRos(roslibpy.Ros):
            """roslibpy.Ros connects inside its constructor: prepare the factory just before it does."""

            def connect(self):
                if not getattr(self, "_prepared", False):
                    self._prepared = True
                    # WebSocket pings notice a dead Wi-Fi link within ~3 s, not after TCP's minutes
                    self.factory.setProtocolOptions(autoPingInterval=1.0, autoPingTimeout=2.0)
                    self.on("ready", link._on_ready)
                    self.on("close", link._on_close)
                super().connect()

        try:
            self._ros = PreparedRos(self.host, self.port, transport=self.transport)
        except RuntimeError as error:  # the other Autobahn framework is already bound in this process
            raise RobotConnectionError(f"cannot start roslibpy's {self.transport!r} transport: {error}") from None
        try:
            self._ros.run(timeout=timeout_s)
        except Exception as error:  # roslibpy's RosTimeoutError, or a loop that would not start
            self._give_up()
            raise RobotConnectionError(
                f"cannot reach rosbridge at {self.url} within {timeout_s:g} s ({type(error).__name__}). "
                "Is rosbridge_server running on the robot, and is the host reachable from here? "
                "Set host=/port= or TURTLELAB_ROS_HOST/TURTLELAB_ROS_PORT."
            ) from None

    def _give_up(self) -> None:
        """Stop roslibpy retrying a connection that never came up, and close it if it comes late."""
        factory = self._ros.factory
        if hasattr(factory, "stopTrying"):  # twisted's ReconnectingClientFactory
            factory.stopTrying()
        else:  # the asyncio factory's own back-off honours this flag
            factory._stop = True
        factory.on_ready(lambda proto: proto.send_close())

    def close(self, timeout_s: float = 2.0) -> None:
        """Close the connection and wait (up to ``timeout_s``) until the close handshake is done."""
        ros = self._ros
        if ros is None:
            return
        for topic in self._topics:
            try:
                topic.unsubscribe()
            except Exception:  # pragma: no cover - best effort while closing
                LOGGER.debug("unsubscribe failed while closing", exc_info=True)
        closed = threading.Event()
        ros.on("close", lambda proto: closed.set())
        if ros.is_connected:
            try:
                ros.close(timeout=timeout_s)
            except Exception:  # roslibpy's timeout: nothing more we can do
                LOGGER.debug("rosbridge close timed out", exc_info=True)
            closed.wait(timeout_s)
        self._give_up()
        self._connected = False

    # ----- topics ----------------------------------------------------------------------------
    def subscribe(
        self, topic: str, type_name: str, callback: Callable[[dict], None], *, queue_length: int = 1, throttle_rate_ms: int = 0
    ) -> None:
        """Call ``callback(msg)`` on the loop thread for every message on ``topic`` (kept across reconnects).

        ``throttle_rate_ms`` > 0 asks rosbridge for at most one message per that many milliseconds
        (the newest kept for later with ``queue_length``): a fast topic costs less over Wi-Fi.
        """
        roslibpy = import_roslibpy()
        subscription = roslibpy.Topic(self._ros, topic, type_name, queue_length=queue_length, throttle_rate=throttle_rate_ms)
        subscription.subscribe(callback)
        self._topics.append(subscription)

    def advertise(self, topic: str, type_name: str) -> None:
        """Announce that we publish ``topic``; repeated after every reconnect."""
        self._advertised[topic] = type_name
        self._send({"op": "advertise", "id": f"advertise:{topic}", "topic": topic, "type": type_name}, self._generation)

    def publish(self, topic: str, msg: dict, generation: int) -> bool:
        """Send ``msg`` on ``topic`` now, if connected and still on connection ``generation``.

        Returns False (and sends nothing, now or later) otherwise.
        """
        if not self._connected or generation != self._generation:
            return False
        return self._send({"op": "publish", "topic": topic, "msg": msg}, generation)

    def _send(self, payload: dict, generation: int) -> bool:
        roslibpy = import_roslibpy()
        message = roslibpy.Message(payload)
        made_at = time.monotonic()

        def send_if_fresh(proto):
            # runs now when connected, or at the next connect if the link dropped meanwhile
            if generation == self._generation and time.monotonic() - made_at <= self.max_age_s:
                proto.send_ros_message(message)
            return proto

        self._ros.factory.on_ready(send_if_fresh)
        return True

    def topic_type(self, topic: str, timeout_s: float) -> str:
        """The type rosapi reports for ``topic`` ('' when the graph does not know it)."""
        roslibpy = import_roslibpy()
        service = roslibpy.Service(self._ros, "/rosapi/topic_type", "rosapi/TopicType")
        try:
            result = service.call(roslibpy.ServiceRequest({"topic": topic}), timeout=timeout_s)
        except Exception as error:
            raise RobotConnectionError(
                f"rosapi at {self.url} did not answer /rosapi/topic_type for {topic} within {timeout_s:g} s "
                f"({type(error).__name__}: {error}); pass profile= explicitly"
            ) from None
        return str(result.get("type", "") or "")

    # ----- roslibpy events (loop thread) -----------------------------------------------------
    def _on_ready(self, proto) -> None:
        with self._lock:
            self._generation += 1
            self._connected = True
            generation = self._generation
        for topic, type_name in self._advertised.items():
            self._send({"op": "advertise", "id": f"advertise:{topic}", "topic": topic, "type": type_name}, generation)
        self._notify(True)

    def _on_close(self, proto) -> None:
        with self._lock:
            self._connected = False
        self._notify(False)

    def _notify(self, connected: bool) -> None:
        try:
            self.on_connection(connected)
        except Exception:  # never let a callback error kill roslibpy's loop
            LOGGER.exception("connection callback failed")
