"""The rosbridge v2 protocol, server side: a small ROS graph and one session per client.

Messages are JSON objects in WebSocket text frames; ``op`` says what each one is. This
module follows the reference server (rosbridge_suite) where a client can tell:

* a frame that is not valid JSON is kept until it completes, and dropped if a complete
  message arrives first (:mod:`turtlelab.sim.framing`: incremental and bounded; a client
  that keeps sending an unfinished value is disconnected); several objects in one frame
  are all processed; a message nested too deeply is dropped, the connection kept;
* a message without ``op``, an unknown ``op`` (``status``, ``set_level`` and ``auth``
  included), a missing or mistyped argument, an unknown field or a wrongly typed value in
  a ``msg``: logged on the server and dropped. Nothing is sent back (the reference sends
  no ``status`` messages), and the connection stays open;
* a failed ``call_service`` is the one error the client hears of: a ``service_response``
  with ``result: false`` and the error text as ``values``;
* ``subscribe`` with ``throttle_rate`` (ms) drops the messages that arrive within that
  time of the last one sent, unless ``queue_length`` > 0 keeps the newest for later;
  several subscriptions of one client to one topic share the smallest throttle and queue;
* ``publish`` without ``advertise`` publishes on an existing topic; a topic nobody has
  advertised is an error ("Cannot infer topic type"); a type that conflicts with the
  topic's is an error; a given ``header`` without ``stamp`` is stamped now;
* NaN and +-inf in outgoing messages are JSON ``null``;
* relative names resolve in the root namespace (roslib asks for ``rosapi/topic_type``);
* every bad message costs one log line saying what was wrong, with the client's own text
  escaped (a newline in a topic name cannot forge a second line), and never a traceback.

Not implemented (logged as unsupported): ``compression`` other than "none" and
``fragment_size`` on outgoing messages. Incoming ``fragment`` messages are reassembled,
within limits per client and in total, and forgotten after a timeout
(:mod:`turtlelab.sim.fragments`).
Only the message types in :mod:`turtlelab.ros.definitions` are known, as a ROS machine knows
only the packages it has installed.
"""

from __future__ import annotations

import collections
import itertools
import json
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..errors import MessageError
from ..ros.definitions import MESSAGES, jsonable, populate, populate_service_args
from ..ros.messages import stamp_message
from ..ros.profiles import Profile
from .fragments import Budget, Reassembler
from .framing import Framer, InputTooLong, Problem, excerpt

__all__ = ["Graph", "Session", "resolve_name", "encode", "one_line", "InputTooLong"]

_MAX_LOG_LINE_CHARS = 1000
_MAX_INT = 2**63  # integer arguments (throttle_rate, queue_length, ...) must fit 64 bits

# the client's text goes into log lines escaped: no control character or line separator survives
_ESCAPES = {i: f"\\x{i:02x}" for i in (*range(32), 0x7F, 0x85)}
_ESCAPES.update({ord("\n"): "\\n", ord("\r"): "\\r", ord("\t"): "\\t", 0x2028: "\\u2028", 0x2029: "\\u2029"})


def one_line(text: str) -> str:
    """``text`` with newlines and other control characters escaped: one log line, whatever a client sent."""
    return text.translate(_ESCAPES)


def resolve_name(name: str) -> str:
    """A graph name resolved in the root namespace, as ROS does: "rosapi/topics" is "/rosapi/topics"."""
    return name if name.startswith("/") else "/" + name


def encode(message: dict[str, Any]) -> str:
    """One protocol message as JSON text, NaN and inf as null."""
    return json.dumps(jsonable(message), allow_nan=False, separators=(",", ":"))


# ----- the graph: topics and services every session sees -------------------------------------------
@dataclass
class _Topic:
    name: str
    type: str  # canonical pkg/Type
    permanent: bool = False  # one of the robot's own topics
    on_message: Callable[[dict[str, Any]], None] | None = None  # the robot listens to it
    publishers: set = field(default_factory=set)  # sessions that advertised it
    subscribers: dict = field(default_factory=dict)  # session -> _Subscription


@dataclass
class _Service:
    name: str
    type: str | None  # canonical pkg/Type; None for a client's service of a type we do not know
    handler: Callable[[dict[str, Any]], dict[str, Any]] | None = None  # served here
    provider: Session | None = None  # served by a client (advertise_service)


class Graph:
    """The topics and services of the virtual robot and of every connected client.

    ``clock()`` gives the ROS time [s] used to stamp headers; ``call_later(delay_s, fn)``
    schedules ``fn`` on the server's event loop (for queued, throttled messages).
    """

    def __init__(self, profile: Profile, clock: Callable[[], float], call_later: Callable[[float, Callable[[], None]], Any], logger: logging.Logger):
        self.profile = profile
        self.clock = clock
        self.call_later = call_later
        self.logger = logger
        self.topics: dict[str, _Topic] = {}
        self.services: dict[str, _Service] = {}
        self.sessions: set[Session] = set()
        self._call_ids = itertools.count(1)
        self.pending_calls: dict[str, tuple[Session, Any, str]] = {}
        self.fragment_budget = Budget()  # shared by every session's unfinished fragmented messages
        self.add_service("/rosapi/topics", "rosapi/Topics", self._rosapi_topics)
        self.add_service("/rosapi/topic_type", "rosapi/TopicType", self._rosapi_topic_type)
        self.add_service("/rosapi/services", "rosapi/Services", self._rosapi_services)
        self.add_service("/rosapi/service_type", "rosapi/ServiceType", self._rosapi_service_type)

    # the robot's side
    def add_topic(self, name: str, type_name: str, on_message: Callable[[dict[str, Any]], None] | None = None) -> None:
        """A topic of the robot's own: it publishes it, or listens to it when ``on_message`` is given."""
        self.topics[name] = _Topic(name, type_name, permanent=True, on_message=on_message)

    def add_service(self, name: str, type_name: str, handler: Callable[[dict[str, Any]], dict[str, Any]]) -> None:
        """A service served by the robot: ``handler(request) -> response``; an exception fails the call."""
        self.services[name] = _Service(name, type_name, handler=handler)

    def has_subscribers(self, topic: str) -> bool:
        t = self.topics.get(topic)
        return bool(t and t.subscribers)

    def publish(self, topic: str, message: dict[str, Any]) -> None:
        """Deliver ``message`` on ``topic`` to the robot (if it listens) and every subscribed client."""
        t = self.topics[topic]
        if t.on_message is not None:
            t.on_message(message)
        if t.subscribers:
            text = encode({"op": "publish", "topic": topic, "msg": message})
            for subscription in list(t.subscribers.values()):
                subscription.offer(text)

    # rosapi
    def _rosapi_topics(self, request):
        names = sorted(self.topics)
        return {"topics": names, "types": [self.profile.type_name(self.topics[n].type) for n in names]}

    def _rosapi_topic_type(self, request):
        t = self.topics.get(resolve_name(request["topic"])) if request["topic"] else None
        return {"type": self.profile.type_name(t.type) if t else ""}

    def _rosapi_services(self, request):
        return {"services": sorted(self.services)}

    def _rosapi_service_type(self, request):
        s = self.services.get(resolve_name(request["service"])) if request["service"] else None
        return {"type": self.profile.type_name(s.type, "srv") if s and s.type else ""}

    def forget(self, topic: _Topic) -> None:
        if not topic.permanent and not topic.publishers and not topic.subscribers:
            self.topics.pop(topic.name, None)


# ----- one client -----------------------------------------------------------------------------------
class _Subscription:
    """One client's subscriptions to one topic: throttling and queueing as rosbridge does."""

    def __init__(self, session: Session):
        self.session = session
        self.requests: dict[Any, tuple[int, int]] = {}  # subscription id -> (throttle_rate ms, queue_length)
        self.throttle_s = 0.0
        self.queue_length = 0
        self.queue: collections.deque[str] = collections.deque()
        self.last_sent = -float("inf")
        self.flush_scheduled = False

    def update(self) -> None:
        self.throttle_s = min(r[0] for r in self.requests.values()) / 1000.0
        self.queue_length = max(min(r[1] for r in self.requests.values()), 0)
        # the newest queue_length messages wait for the window to open; none without a queue
        self.queue = collections.deque(self.queue, maxlen=self.queue_length) if self.queue_length else collections.deque()

    def offer(self, text: str) -> None:
        if self.queue_length == 0:
            # no queue: a message inside the throttle window is dropped
            now = time.monotonic()
            if now - self.last_sent >= self.throttle_s:
                self.last_sent = now
                self.session.send(text)
            return
        # a queue: the newest queue_length messages wait their turn, oldest first, one per window;
        # a message never overtakes an older one still waiting (a late timer under load must not reorder)
        self.queue.append(text)
        self._drain()

    def flush(self) -> None:
        self.flush_scheduled = False
        if not self.session.closed:
            self._drain()

    def _drain(self) -> None:
        """Send the oldest waiting message if the window is open; wake up again when it next opens."""
        now = time.monotonic()
        if self.queue and now - self.last_sent >= self.throttle_s:
            self.last_sent = now
            self.session.send(self.queue.popleft())
        if self.queue and not self.flush_scheduled:
            self.flush_scheduled = True
            self.session.graph.call_later(self.last_sent + self.throttle_s - now, self.flush)


def _check_fields(msg: dict, required: tuple[tuple[str, type | tuple], ...], optional: tuple[tuple[str, type | tuple], ...] = ()) -> None:
    """rosbridge's basic_type_check: required fields present, every given one of its type."""
    for name, _ in required:
        if name not in msg:
            raise MessageError(f"Expected a {name} field but none was found.")
    for name, types in required + optional:
        if name in msg:
            value = msg[name]
            kinds = types if isinstance(types, tuple) else (types,)
            if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
                names = ", ".join(k.__name__ for k in kinds)
                raise MessageError(f"Expected field {name} to be one of ({names}). Invalid value: {excerpt(repr(value))}")
            if isinstance(value, int) and not isinstance(value, bool) and not -_MAX_INT <= value < _MAX_INT:
                raise MessageError(f"Expected field {name} to be an integer of at most 64 bits, got one of {value.bit_length()} bits")


class Session:
    """The protocol state of one connected client. ``send(text)`` queues a frame to it."""

    def __init__(self, graph: Graph, client_id: str, send: Callable[[str], None]):
        self.graph = graph
        self.client_id = client_id
        self._send = send
        self.closed = False
        self._framer = Framer()
        self._fragments = Reassembler(graph.fragment_budget, graph.call_later, lambda text: self.log(logging.ERROR, text))
        self.ops: dict[str, Callable[[dict], None]] = {
            "advertise": self.advertise,
            "unadvertise": self.unadvertise,
            "publish": self.publish,
            "subscribe": self.subscribe,
            "unsubscribe": self.unsubscribe,
            "call_service": self.call_service,
            "advertise_service": self.advertise_service,
            "unadvertise_service": self.unadvertise_service,
            "service_response": self.service_response,
            "fragment": self.fragment,
        }
        graph.sessions.add(self)

    # ----- plumbing -----
    def send(self, text: str) -> None:
        if not self.closed:
            self._send(text)

    def log(self, level: int, message: str, mid: Any = None) -> None:
        """One line in the server's log about this client; whatever the client wrote in it stays on that line."""
        prefix = f"[Client {self.client_id}]" + (f" [id: {str(mid)[:80]}]" if mid is not None else "")
        line = one_line(f"{prefix} {message}")
        if len(line) > _MAX_LOG_LINE_CHARS:  # a client's 5,000-character topic name does not fill the log
            line = f"{line[:_MAX_LOG_LINE_CHARS]}... (+{len(line) - _MAX_LOG_LINE_CHARS} characters)"
        self.graph.logger.log(level, "%s", line)

    def incoming(self, text: str) -> None:
        """Process one frame from the client: zero, one or several protocol messages.

        Raises :class:`InputTooLong` when the client keeps an unfinished value beyond the
        framer's limit: the server then closes the connection.
        """
        for item in self._framer.feed(text):
            if isinstance(item, Problem):
                self.log(logging.ERROR, item.text)
            else:
                self.dispatch(item)

    def dispatch(self, message: Any) -> None:
        if not isinstance(message, dict) or "op" not in message:
            mid = message.get("id") if isinstance(message, dict) else None
            mid = mid if _is_id(mid) else None
            self.log(logging.ERROR, f"Received a message without an op. All messages require 'op' field with value one of: {list(self.ops)}. Original message was: {excerpt(json.dumps(message), 200)}", mid)
            return
        op, mid = message["op"], message.get("id")
        if not _is_id(mid):
            self.log(logging.ERROR, f"{str(op)[:40]}: Expected field id to be one of (str, int, float). Invalid value: {excerpt(json.dumps(mid))}")
            return
        handler = self.ops.get(op) if isinstance(op, str) else None
        if handler is None:
            self.log(logging.ERROR, f"Unknown operation: {str(op)[:80]}.  Allowed operations: {list(self.ops)}", mid)
            return
        try:
            handler(message)
        except MessageError as error:
            self.log(logging.ERROR, f"{op}: {error}", mid)
        except Exception as error:  # a bug of ours: one line, and the traceback only for debugging
            self.graph.logger.debug("[Client %s] %s failed", self.client_id, op, exc_info=True)
            self.log(logging.ERROR, f"{op}: dropped, {type(error).__name__}: {excerpt(str(error), 200)}", mid)

    def close(self) -> None:
        """The client is gone: drop its subscriptions, publishers and services."""
        if self.closed:
            return
        self.closed = True
        graph = self.graph
        self._fragments.clear()
        for topic in list(graph.topics.values()):
            topic.subscribers.pop(self, None)
            topic.publishers.discard(self)
            graph.forget(topic)
        for service in list(graph.services.values()):
            if service.provider is self:
                del graph.services[service.name]
        for call_id, (caller, caller_id, service_name) in list(graph.pending_calls.items()):
            if caller is self:
                del graph.pending_calls[call_id]
            elif graph.services.get(service_name) is None:
                del graph.pending_calls[call_id]
                caller._service_failure(service_name, caller_id, f"Service {service_name} was unadvertised while the call was pending")
        graph.sessions.discard(self)

    # ----- topics -----
    def _resolve_type(self, type_name: str) -> str:
        canonical = self.graph.profile.canonical_type(type_name)
        if canonical is None:
            raise MessageError(f"{type_name} is not a valid type string")
        if canonical not in MESSAGES:
            raise MessageError(f"Unable to load the message type {type_name}: the virtual TurtleBot3 knows {sorted(MESSAGES)}")
        return canonical

    def _topic_for(self, name: str, type_name: str | None) -> _Topic:
        graph = self.graph
        name = resolve_name(name)
        existing = graph.topics.get(name)
        if type_name is None:
            if existing is None:
                raise MessageError(f"Cannot infer topic type for topic {name} as it is not yet advertised")
            return existing
        canonical = self._resolve_type(type_name)
        if existing is None:
            existing = graph.topics[name] = _Topic(name, canonical)
        elif existing.type != canonical:
            raise MessageError(
                f"Tried to register topic {name} with type {type_name} but it is already established with type "
                f"{graph.profile.type_name(existing.type)}"
            )
        return existing

    def advertise(self, msg: dict) -> None:
        _check_fields(msg, (("topic", str), ("type", str)), (("latch", bool), ("queue_size", int)))
        self._topic_for(msg["topic"], msg["type"]).publishers.add(self)

    def unadvertise(self, msg: dict) -> None:
        _check_fields(msg, (("topic", str),))
        topic = self.graph.topics.get(resolve_name(msg["topic"]))
        if topic is not None and self in topic.publishers:
            topic.publishers.discard(self)
            self.graph.forget(topic)

    def publish(self, msg: dict) -> None:
        _check_fields(msg, (("topic", str),), (("latch", bool), ("queue_size", int)))
        topic = self._topic_for(msg["topic"], None)
        body = msg.get("msg", {})
        full = populate(body, topic.type, self.graph.profile)
        if isinstance(body, dict) and isinstance(body.get("header"), dict) and "stamp" not in body["header"]:
            full["header"]["stamp"] = stamp_message(self.graph.clock(), self.graph.profile)
        topic.publishers.add(self)  # rosbridge registers a publisher on first publish
        self.graph.publish(topic.name, full)

    def subscribe(self, msg: dict) -> None:
        _check_fields(
            msg,
            (("topic", str),),
            (("type", str), ("throttle_rate", int), ("queue_length", int), ("fragment_size", int), ("compression", str)),
        )
        compression = msg.get("compression", "none")
        if compression != "none":
            raise MessageError(f"compression {compression!r} is not supported by the virtual TurtleBot3; use 'none'")
        topic = self._topic_for(msg["topic"], msg.get("type"))
        subscription = topic.subscribers.get(self)
        if subscription is None:
            subscription = topic.subscribers[self] = _Subscription(self)
        subscription.requests[msg.get("id")] = (max(msg.get("throttle_rate", 0), 0), msg.get("queue_length", 0))
        subscription.update()

    def unsubscribe(self, msg: dict) -> None:
        _check_fields(msg, (("topic", str),))
        topic = self.graph.topics.get(resolve_name(msg["topic"]))
        subscription = topic.subscribers.get(self) if topic else None
        if subscription is None:
            return
        sid = msg.get("id")
        if sid is None:
            subscription.requests.clear()
        else:
            subscription.requests.pop(sid, None)
        if subscription.requests:
            subscription.update()
        else:
            del topic.subscribers[self]
            self.graph.forget(topic)

    # ----- services -----
    def _service_failure(self, service: str, cid: Any, text: str) -> None:
        self.log(logging.ERROR, f"call_service {service}: {text}", cid)
        reply = {"op": "service_response", "service": service, "values": text, "result": False}
        if cid is not None:
            reply["id"] = cid
        self.send(encode(reply))

    def call_service(self, msg: dict) -> None:
        _check_fields(msg, (("service", str),), (("fragment_size", (int, type(None))), ("compression", str)))
        name, cid = msg["service"], msg.get("id")
        if cid is None and "#" in name:  # the deprecated "/service#id" form
            name, cid = name.split("#", 1)
        name = resolve_name(name.split("#", 1)[0])
        service = self.graph.services.get(name)
        if service is None:
            self._service_failure(msg["service"], cid, f"Service {name} does not exist")
            return
        if service.provider is not None:
            call_id = f"service_request:{name}:{next(self.graph._call_ids)}"
            self.graph.pending_calls[call_id] = (self, cid, name)
            service.provider.send(encode({"op": "call_service", "id": call_id, "service": name, "args": msg.get("args", {})}))
            return
        try:
            request = populate_service_args(msg.get("args", []), service.type, self.graph.profile)
            values = service.handler(request)
        except Exception as error:
            self._service_failure(msg["service"], cid, str(error))
            return
        reply = {"op": "service_response", "service": msg["service"], "values": values, "result": True}
        if cid is not None:
            reply["id"] = cid
        self.send(encode(reply))

    def advertise_service(self, msg: dict) -> None:
        _check_fields(msg, (("service", str), ("type", str)))
        name = resolve_name(msg["service"])
        existing = self.graph.services.get(name)
        if existing is not None and existing.provider is None:
            raise MessageError(f"service {name} is served by the robot and cannot be advertised by a client")
        if existing is not None:
            self.log(logging.WARNING, f"Duplicate service advertised. Overwriting {name}.")
        canonical = self.graph.profile.canonical_type(msg["type"], "srv")
        if canonical is None:
            raise MessageError(f"{msg['type']} is not a valid type string")
        self.graph.services[name] = _Service(name, canonical, provider=self)

    def unadvertise_service(self, msg: dict) -> None:
        _check_fields(msg, (("service", str),))
        name = resolve_name(msg["service"])
        service = self.graph.services.get(name)
        if service is not None and service.provider is self:
            del self.graph.services[name]

    def service_response(self, msg: dict) -> None:
        _check_fields(msg, (("service", str),), (("result", bool),))
        pending = self.graph.pending_calls.pop(msg.get("id"), None)
        if pending is None:
            raise MessageError(f"no pending call with id {msg.get('id')!r} for service {msg['service']}")
        caller, caller_id, name = pending
        reply = {"op": "service_response", "service": name, "values": msg.get("values", {}), "result": msg.get("result", True)}
        if caller_id is not None:
            reply["id"] = caller_id
        caller.send(encode(reply))

    def fragment(self, msg: dict) -> None:
        """One part of a large message; the whole is processed when its last part arrives (bounded: see fragments)."""
        _check_fields(msg, (("id", (str, int)), ("data", str), ("num", int), ("total", int)))
        text = self._fragments.add(msg["id"], msg["num"], msg["total"], msg["data"])
        if text is None:
            return
        message = self._framer.parse_one(text)
        if isinstance(message, Problem):
            raise MessageError(f"the {msg['total']} fragments of {excerpt(str(msg['id']), 40)} do not join into a message: {message.text}")
        self.dispatch(message)


def _is_id(value: Any) -> bool:
    """A message id the server can echo and key on: a JSON string or number (or none)."""
    return value is None or isinstance(value, (str, int, float))
