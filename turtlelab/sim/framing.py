"""Cutting one client's stream of text frames into JSON messages: incremental, bounded, never stuck.

rosbridge clients send one JSON object per WebSocket frame, but the protocol tolerates more
(the reference server keeps what it cannot parse and retries when more arrives):

* a frame holding one or several complete JSON values is parsed at C speed, in one pass;
* an unfinished value is kept, and each later frame is scanned **only for its own
  characters** (brackets, quotes and escapes counted, not re-parsed), so a client sending
  a megabyte in small pieces costs a megabyte of scanning, not a megabyte per piece;
* if a later frame is a complete message on its own, the unfinished input before it was
  garbage: it is dropped (and said so), and the message is processed;
* input outside any value (``not json``) is dropped at once;
* a value nested deeper than ``max_depth`` is dropped, whole, without recursing into it;
* an unfinished value longer than ``max_pending_chars`` ends the connection
  (:class:`InputTooLong`): no well-behaved client needs that, and it cannot grow for ever.

:meth:`Framer.feed` returns what the frame gave: messages (parsed values) and problems
(one line each, for the server's log).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from typing import Any

__all__ = ["Framer", "InputTooLong", "MAX_PENDING_CHARS", "MAX_DEPTH", "too_deep", "excerpt"]

MAX_PENDING_CHARS = 1 << 18  # 256 Ki characters of one unfinished value, across frames
MAX_DEPTH = 64  # the deepest ROS message here nests 6 levels; 64 leaves room for clients' own services
_DECODER = json.JSONDecoder()
_WHITESPACE = re.compile(r"[ \t\n\r]*")
_VALUE_START = re.compile(r"[\[{]")
_IN_VALUE = re.compile(r'"|\\|[\[{]+|[\]}]+')  # a quote, a backslash, or a run of opening or of closing brackets
_STRING_BODY = re.compile(r'(?:[^"\\]|\\.)*', re.DOTALL)  # a string's characters up to its closing quote (escapes skipped)


class InputTooLong(Exception):
    """A client kept sending an unfinished JSON value beyond the limit."""


@dataclass
class Problem:
    text: str


def excerpt(text: str, limit: int = 80) -> str:
    """A short, escaped excerpt of client input for a log line: ``repr`` keeps it on one line."""
    return repr(text[:limit]) + (f" (+{len(text) - limit} characters)" if len(text) > limit else "")


def too_deep(value: Any, max_depth: int = MAX_DEPTH) -> bool:
    """True if ``value`` nests lists/objects deeper than ``max_depth`` (iterative: no recursion)."""
    stack = [(value, 1)]
    while stack:
        item, depth = stack.pop()
        if depth > max_depth:
            return True
        for child in item.values() if isinstance(item, dict) else item:
            if isinstance(child, (dict, list)):
                stack.append((child, depth + 1))
    return False


class Framer:
    """The JSON values in one client's frames, in order (see the module docstring)."""

    def __init__(self, max_pending_chars: int = MAX_PENDING_CHARS, max_depth: int = MAX_DEPTH):
        self.max_pending_chars = max_pending_chars
        self.max_depth = max_depth
        self._reset()

    def _reset(self) -> None:
        self._parts: list[str] = []  # the unfinished value so far
        self._pending_chars = 0
        self._depth = 0  # brackets open in the unfinished value (0: between values)
        self._deepest = 0
        self._in_string = False
        self._escaped = False

    @property
    def pending_chars(self) -> int:
        """Characters of an unfinished value held now."""
        return self._pending_chars

    def feed(self, text: str) -> list[Any]:
        """The messages (and :class:`Problem` lines) that ``text`` completes, in order."""
        out: list[Any] = []
        if self._depth:
            standalone = self._parse_whole(text)
            if standalone is None or not (isinstance(standalone[0], dict) and "op" in standalone[0]):
                self._scan(text, out)
                self._check_pending()
                return out
            unfinished = "".join(self._parts)
            out.append(Problem(f"dropped input that is not JSON: {excerpt(unfinished)}"))
            self._reset()
            out.extend(self._checked(value) for value in standalone)
            return out
        pos, end = 0, len(text)
        while True:
            pos = _WHITESPACE.match(text, pos).end()
            if pos == end:
                return out
            try:
                value, pos_after = _DECODER.raw_decode(text, pos)
            except (ValueError, RecursionError):  # unfinished, not JSON, or nested too deep to parse
                self._scan(text[pos:] if pos else text, out)
                self._check_pending()
                return out
            out.append(self._checked(value))
            pos = pos_after

    # ----- the slow path: counting brackets, one frame's characters at a time -----
    def _scan(self, text: str, out: list[Any]) -> None:
        pos, end = 0, len(text)
        while pos < end:
            if not self._depth:
                match = _VALUE_START.search(text, pos)
                garbage = text[pos : match.start() if match else end]
                if garbage.strip():
                    out.append(Problem(f"dropped input that is not JSON: {excerpt(garbage.strip())}"))
                if match is None:
                    return
                start = pos = match.start()
                self._parts, self._pending_chars = [], 0
            else:
                start = pos
            pos = self._scan_value(text, pos, end)
            if self._depth:  # the value goes on in the next frame
                self._parts.append(text[start:])
                self._pending_chars += end - start
                return
            whole = "".join(self._parts) + text[start:pos]
            self._parts, self._pending_chars = [], 0
            out.append(self._parse_scanned(whole))

    def _scan_value(self, text: str, pos: int, end: int) -> int:
        """Advance through the open value; the position after its closing bracket, or ``end``."""
        while pos < end:
            if self._escaped:  # the frame before ended inside an escape
                self._escaped = False
                pos += 1
                continue
            if self._in_string:
                pos = _STRING_BODY.match(text, pos).end()
                if pos == end:
                    return end
                if text[pos] == "\\":  # a backslash as the frame's last character
                    self._escaped = True
                else:
                    self._in_string = False
                pos += 1
                continue
            match = _IN_VALUE.search(text, pos)
            if match is None:
                return end
            token, pos = match.group(), match.end()
            if token == '"':
                self._in_string = True
            elif token == "\\":
                pass  # outside a string: not JSON, which the parse at the end reports
            elif token[0] in "{[":
                self._depth += len(token)
                self._deepest = max(self._deepest, self._depth)
            elif len(token) >= self._depth:  # this run of closing brackets ends the value
                pos = match.start() + self._depth
                self._depth = 0
                return pos
            else:
                self._depth -= len(token)
        return end

    def _parse_scanned(self, whole: str) -> Any:
        deepest, self._deepest = self._deepest, 0
        self._in_string = self._escaped = False
        if deepest > self.max_depth:
            return Problem(f"dropped a message nested {deepest} levels deep (at most {self.max_depth}): {excerpt(whole, 40)}")
        try:
            return self._checked(json.loads(whole))
        except (ValueError, RecursionError):
            return Problem(f"dropped input that is not JSON: {excerpt(whole)}")

    def parse_one(self, text: str) -> Any:
        """The one JSON value ``text`` holds (a fragmented message, joined), or a :class:`Problem`."""
        values = self._parse_whole(text)
        if values is None or len(values) != 1:
            return Problem(f"not one JSON value: {excerpt(text)}")
        return self._checked(values[0])

    # ----- helpers -----
    def _checked(self, value: Any) -> Any:
        if isinstance(value, (dict, list)) and too_deep(value, self.max_depth):
            return Problem(f"dropped a message nested deeper than {self.max_depth} levels")
        return value

    def _check_pending(self) -> None:
        if self._pending_chars > self.max_pending_chars:
            chars = self._pending_chars
            self._reset()
            raise InputTooLong(f"{chars} characters of unfinished JSON (at most {self.max_pending_chars})")

    @staticmethod
    def _parse_whole(text: str) -> list[Any] | None:
        """Every value of ``text`` if it is nothing but complete JSON values, else None."""
        values, pos, end = [], 0, len(text)
        try:
            while True:
                pos = _WHITESPACE.match(text, pos).end()
                if pos == end:
                    return values or None
                value, pos = _DECODER.raw_decode(text, pos)
                values.append(value)
        except (ValueError, RecursionError):
            return None
