"""SIGTERM and SIGHUP stop a ros robot, then do what they would have done without it.

In this process, through a fake link: the handlers go in with the first robot and come out
with the last, chain to the handler found before, and leave an ignored signal ignored. End
to end: a client process in a drive loop against the virtual TurtleBot3 (Humble, which keeps
its last command for ever, and Noetic), sent SIGTERM or SIGHUP, sends zero before it dies by
that signal; the latency from the signal to the robot's stop is measured on the robot's side.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest
from ros_fakes import FakeLink

from turtlelab.robot import RosRobot, exit_stops

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGHUP"), reason="SIGTERM and SIGHUP handlers are POSIX")

STOP_LATENCY_BOUND_S = 0.25  # well inside the 0.5 s deadman and Noetic's own 0.5 s timeout


@pytest.fixture
def restore_signals():
    saved = {s: signal.getsignal(s) for s in exit_stops.STOP_SIGNALS}
    yield
    for s, handler in saved.items():
        signal.signal(s, handler)


def open_robot():
    link = FakeLink()
    return RosRobot(link, connect_timeout_s=2.0), link


def test_handlers_go_in_with_the_first_robot_and_out_with_the_last(restore_signals):
    before = {s: signal.getsignal(s) for s in exit_stops.STOP_SIGNALS}
    first, _ = open_robot()
    second, _ = open_robot()
    assert all(signal.getsignal(s) is exit_stops._on_signal for s in exit_stops.STOP_SIGNALS)
    assert exit_stops.installed() == before  # each chains to what was there
    first.close()
    assert all(signal.getsignal(s) is exit_stops._on_signal for s in exit_stops.STOP_SIGNALS)  # one robot still open
    second.close()
    assert {s: signal.getsignal(s) for s in exit_stops.STOP_SIGNALS} == before
    assert exit_stops.installed() == {}


def test_the_signal_stops_the_robot_then_calls_the_handler_found_before(restore_signals):
    calls = []

    def previous(signum, frame):
        calls.append((signum, link.last_sent, robot.closed))

    signal.signal(signal.SIGHUP, previous)
    robot, link = open_robot()
    try:
        robot.drive(0.1, 0.2)
        assert link.last_sent == (0.1, 0.2)
        os.kill(os.getpid(), signal.SIGHUP)
        time.sleep(0.05)  # the handler runs in this thread, at the next bytecode
        # stopped first, still open (the process lives on), then the previous handler ran
        assert calls == [(signal.SIGHUP, (0.0, 0.0), False)]
        assert robot.last_command == (0.0, 0.0)
        assert robot.drive(0.05, 0.0) == (0.05, 0.0)  # and the robot can be driven again
    finally:
        robot.close()
    assert signal.getsignal(signal.SIGHUP) is previous


def test_an_ignored_signal_stays_ignored(restore_signals):
    signal.signal(signal.SIGHUP, signal.SIG_IGN)  # what nohup does
    robot, _ = open_robot()
    try:
        assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
        assert signal.getsignal(signal.SIGTERM) is exit_stops._on_signal
    finally:
        robot.close()


def test_a_robot_opened_in_another_thread_installs_nothing(restore_signals):
    before = {s: signal.getsignal(s) for s in exit_stops.STOP_SIGNALS}
    made = []
    thread = threading.Thread(target=lambda: made.append(open_robot()))
    thread.start()
    thread.join()
    robot, _ = made[0]
    try:
        assert {s: signal.getsignal(s) for s in exit_stops.STOP_SIGNALS} == before
    finally:
        robot.close()


# ----- end to end -----------------------------------------------------------------------------
pytest.importorskip("roslibpy", reason="the ros backend needs roslibpy (the ros extra)")
pytest.importorskip("websockets", reason="the virtual TurtleBot3 needs websockets (the ros extra)")
from turtlelab.sim.server import VirtualTurtleBot  # noqa: E402

DRIVE_LOOP = textwrap.dedent(
    """
    import sys, turtlelab
    robot = turtlelab.connect("ros", port=int(sys.argv[1]))
    print("CONNECTED", flush=True)
    while True:                    # a lab's loop; it is ended by the signal, never by itself
        robot.drive(0.1, 0.0)
        robot.sleep(0.1)
    """
)


def wait_until(condition, timeout_s):
    """The monotonic time at which ``condition()`` first held, polled every millisecond; None on timeout."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return time.monotonic()
        time.sleep(0.001)
    return None


def signal_to_stop_s(profile: str, signum: int) -> float:
    """Seconds from sending ``signum`` to a client in a drive loop until the virtual robot's command is zero."""
    with VirtualTurtleBot(world="empty", profile=profile, port=0, seed=1) as bot:
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [os.getcwd(), os.environ.get("PYTHONPATH")])))
        with subprocess.Popen([sys.executable, "-c", DRIVE_LOOP, str(bot.port)], stdout=subprocess.PIPE, text=True, env=env) as client:
            try:
                assert client.stdout.readline().strip() == "CONNECTED"
                assert wait_until(lambda: bot.command() == (0.1, 0.0), timeout_s=5.0), "the client never drove"
                time.sleep(0.3)
                assert bot.command() == (0.1, 0.0)  # driving, kept alive by the loop
                t_signal = time.monotonic()
                os.kill(client.pid, signum)
                t_stop = wait_until(lambda: bot.command() == (0.0, 0.0), timeout_s=2.0)
                assert client.wait(timeout=10) == -signum  # it died by the signal, as it would have
            finally:
                if client.poll() is None:
                    client.kill()
        assert t_stop is not None, f"{signal.Signals(signum).name} left the {profile} robot driving"
        return t_stop - t_signal


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
@pytest.mark.parametrize("profile", ["humble", "noetic"])
def test_a_signalled_client_stops_the_virtual_robot_before_it_dies(profile, signum):
    latency_s = signal_to_stop_s(profile, signum)
    assert latency_s < STOP_LATENCY_BOUND_S, f"{signal.Signals(signum).name} -> stop took {latency_s:.3f} s on {profile}"
