"""Stop every open ros robot when the process is told to end: SIGTERM and SIGHUP.

``kill``, systemd, Docker and a Jupyter kernel shutdown send SIGTERM; closing the terminal
sends SIGHUP. Python's default for both is to die at once, without ``finally`` blocks or
atexit handlers, so a ROS 2 TurtleBot3 would keep its last command. While a
:class:`~turtlelab.robot.RosRobot` is open, this module's handler runs first:

1. it stops every open robot: if the process is about to die (the handler found before
   was the default), each robot is closed, which sends zero and completes the WebSocket
   close, so the zero is on the wire before the process ends; otherwise each is only
   stopped, and stays usable;
2. then it does what would have happened without it: it calls the handler that was
   installed before, or, when that was the default, restores the default and sends the
   signal again, so the process terminates by that signal as it would have.

A signal the process ignored (``nohup`` ignores SIGHUP) stays ignored, and so does one
whose handler was not installed from Python. Handlers can only be installed from the main
thread: a robot opened in another thread relies on atexit and the robot-side watchdog. The
handlers are installed when the first robot opens and removed when the last one closes
(unless someone replaced them meanwhile: theirs is left alone).

Signals are process-wide, so this registry is too: the set of open robots (weakly held)
and the handlers found before ours. What cannot be caught: SIGKILL (``kill -9``, the
out-of-memory killer), a crash of the interpreter, the laptop losing power or Wi-Fi. For
those, run the robot-side watchdog of docs/real_robot.md.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import weakref

__all__ = ["STOP_SIGNALS", "watch", "unwatch", "installed"]

LOGGER = logging.getLogger("turtlelab.robot")

STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))

_robots: "weakref.WeakSet" = weakref.WeakSet()
_previous: dict[int, object] = {}  # signal -> the handler found when ours went in
_lock = threading.RLock()  # re-entrant: the handler closes robots, which unwatch, maybe inside watch()


def installed() -> dict[int, object]:
    """The signals our handler is installed for, each with the handler it chains to."""
    return dict(_previous)


def watch(robot) -> None:
    """Stop ``robot`` on SIGTERM and SIGHUP from now on (handlers installed with the first robot)."""
    with _lock:
        _robots.add(robot)
        if threading.current_thread() is not threading.main_thread():
            return
        for signum in STOP_SIGNALS:
            if signum in _previous:
                continue
            previous = signal.getsignal(signum)
            if previous is signal.SIG_IGN or previous is None:  # ignored on purpose, or set outside Python
                continue
            signal.signal(signum, _on_signal)
            _previous[signum] = previous


def unwatch(robot) -> None:
    """``robot`` has closed; with the last one gone, put the handlers found before back."""
    with _lock:
        _robots.discard(robot)
        if len(_robots) or threading.current_thread() is not threading.main_thread():
            return
        for signum, previous in list(_previous.items()):
            if signal.getsignal(signum) is _on_signal:
                signal.signal(signum, previous)
            del _previous[signum]


def _on_signal(signum: int, frame) -> None:
    previous = _previous.get(signum, signal.SIG_DFL)
    terminating = previous is signal.SIG_DFL
    for robot in list(_robots):
        try:
            robot.close() if terminating else robot.stop()
        except Exception:  # one robot's failure must not keep the others driving
            LOGGER.exception("could not stop %r on %s", robot, signal.Signals(signum).name)
    if callable(previous):
        previous(signum, frame)
    elif terminating:
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)  # the default: the process ends by this signal
