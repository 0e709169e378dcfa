"""Helpers for the live view's tests (a recorder that stands in for the page, small oracles) and for waiting on a robot."""

from __future__ import annotations

import math
import threading
import time

import numpy as np

from turtlelab.live import LiveView


class Recorder:
    """Stands in for the page: keeps every message the view sends."""

    def __init__(self, view: LiveView):
        self.messages: list[tuple[dict, list[bytes]]] = []
        self._lock = threading.Lock()
        view.send = self.receive

    def receive(self, content, buffers=None):
        with self._lock:
            self.messages.append((content, [bytes(b) for b in buffers]))

    def path(self) -> np.ndarray:
        """Every path row sent so far, (n, 7)."""
        rows = [np.frombuffer(b[2], dtype=np.float32).reshape(-1, 7) for _, b in self.messages]
        return np.concatenate(rows) if rows else np.zeros((0, 7))

    def events(self) -> list[str]:
        return [e["text"] for c, _ in self.messages for e in c["events"]]


def wait_until(condition, timeout_s=3.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.01)
    return condition()


def rotate(theta):
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])
