"""Reassembling a client's fragmented messages (rosbridge's ``fragment`` op), within bounds.

A large message may arrive as parts ``{"op": "fragment", "id", "data", "num", "total"}``,
in any order; when the last part is in, the joined ``data`` is the message. A client that
sends parts of messages it never finishes must not fill the server's memory, so:

* one client holds at most ``FRAGMENT_CHARS_PER_CLIENT`` characters of unfinished messages,
  all clients together ``FRAGMENT_CHARS_TOTAL`` (a part that would pass either limit drops
  its whole message; each part also counts ``PART_OVERHEAD``, so a million empty parts count);
* an unfinished message is forgotten ``FRAGMENT_TIMEOUT_S`` after its last part arrived.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from ..errors import MessageError
from .framing import excerpt

__all__ = ["Budget", "Reassembler", "FRAGMENT_CHARS_PER_CLIENT", "FRAGMENT_CHARS_TOTAL", "FRAGMENT_TIMEOUT_S"]

FRAGMENT_CHARS_PER_CLIENT = 8 << 20  # characters of unfinished fragmented messages one client may hold
FRAGMENT_CHARS_TOTAL = 32 << 20  # ... and all clients together
FRAGMENT_TIMEOUT_S = 10.0  # an unfinished fragmented message is forgotten this long after its last part
PART_OVERHEAD = 64  # what one part costs beyond its characters


class Budget:
    """The characters of unfinished fragments all clients of one server hold together."""

    def __init__(self):
        self.held = 0


class _Message:
    """The parts of one fragmented message received so far."""

    def __init__(self, total: int):
        self.total = total
        self.parts: dict[int, str] = {}
        self.last_s = time.monotonic()

    def cost(self, num: int | None = None) -> int:
        """What part ``num`` costs (0 if absent), or all parts together."""
        parts = self.parts.values() if num is None else [self.parts[num]] if num in self.parts else []
        return sum(len(part) + PART_OVERHEAD for part in parts)


class Reassembler:
    """One client's unfinished fragmented messages.

    ``call_later(delay_s, fn)`` schedules the expiry sweep on the server's loop;
    ``on_expired(text)`` is told (one line) of each message forgotten.
    """

    def __init__(self, budget: Budget, call_later: Callable[[float, Callable[[], None]], Any], on_expired: Callable[[str], None]):
        self.budget = budget
        self.call_later = call_later
        self.on_expired = on_expired
        self.held = 0
        self._messages: dict[Any, _Message] = {}
        self._sweep_scheduled = False
        self._closed = False

    def add(self, fid: Any, num: int, total: int, data: str) -> str | None:
        """Keep part ``num`` of ``total`` of message ``fid``: the joined text once complete, else None.

        MessageError (the message dropped) for a part that contradicts the earlier ones or
        would pass a limit.
        """
        if not 0 <= num < total:
            raise MessageError(f"fragment num {num} is outside 0..{total - 1}")
        name = excerpt(str(fid), 40)
        message = self._messages.get(fid)
        if message is not None and message.total != total:
            self._drop(fid)
            raise MessageError(f"fragment {num} of {name} says total {total}, its earlier parts {message.total}; the message is dropped")
        if message is None:
            message = self._messages[fid] = _Message(total)
        cost = len(data) + PART_OVERHEAD - message.cost(num)
        for held, limit, whose in ((self.held, FRAGMENT_CHARS_PER_CLIENT, "this client"), (self.budget.held, FRAGMENT_CHARS_TOTAL, "all clients")):
            if held + cost > limit:
                self._drop(fid)
                raise MessageError(f"fragment {num} of {name} would hold more than {limit} characters of unfinished fragments for {whose}; the message is dropped")
        message.parts[num] = data
        message.last_s = time.monotonic()
        self.held += cost
        self.budget.held += cost
        if len(message.parts) < total:
            self._schedule_sweep()
            return None
        self._drop(fid)
        return "".join(message.parts[i] for i in range(total))

    def clear(self) -> None:
        """The client is gone: give back everything it held."""
        self._closed = True
        for fid in list(self._messages):
            self._drop(fid)

    def _drop(self, fid: Any) -> None:
        message = self._messages.pop(fid, None)
        if message is not None:
            cost = message.cost()
            self.held -= cost
            self.budget.held -= cost

    def _schedule_sweep(self) -> None:
        if not self._sweep_scheduled:
            self._sweep_scheduled = True
            self.call_later(FRAGMENT_TIMEOUT_S, self._sweep)

    def _sweep(self) -> None:
        self._sweep_scheduled = False
        if self._closed:
            return
        now = time.monotonic()
        for fid, message in list(self._messages.items()):
            if now - message.last_s >= FRAGMENT_TIMEOUT_S:
                self.on_expired(f"fragment: dropped {excerpt(str(fid), 40)}, {len(message.parts)} of {message.total} parts, no part for {FRAGMENT_TIMEOUT_S:g} s")
                self._drop(fid)
        if self._messages:
            self._schedule_sweep()
