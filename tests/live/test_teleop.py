"""The teleop panel on the simulator, its page played by the test: the messages its keys send.

Each test sends what ``teleop.js`` sends: ``{"kind": "drive", "v_mps", "w_radps", "t_ms"}``
every 0.1 s while keys are held, ``{"kind": "stop", "why"}`` when they are released.
"""

from __future__ import annotations

import math
import signal
import textwrap
import time

import pytest

from turtlelab import LAB_LIMITS
from turtlelab.errors import ConfigError
from turtlelab.live import TeleopPanel
from turtlelab.live.teleop import MAX_CATCH_UP_S, hook_interrupt
from turtlelab.sim import SimRobot


def beat(panel, v, w, *, late_ms=0.0):
    panel._on_front_end_message(panel, {"kind": "drive", "v_mps": v, "w_radps": w, "t_ms": time.time() * 1000.0 - late_ms}, [])


def release(panel, why="released"):
    panel._on_front_end_message(panel, {"kind": "stop", "why": why}, [])


@pytest.fixture
def robot():
    robot = SimRobot("empty", seed=0, noise=False, start=(2.0, 2.0, 0.0))
    yield robot
    robot.close()


@pytest.fixture
def panel(robot):
    panel = TeleopPanel(robot, view=False)
    yield panel
    panel.close()


def test_a_command_from_the_page_is_clamped_like_any_lab_command(robot, panel):
    beat(panel, 1.0, 0.0)  # the page asks for 1 m/s
    assert robot.last_command == (LAB_LIMITS.max_linear_mps, 0.0) == tuple(panel.sent)
    beat(panel, 0.16, 2.5)  # both at their limits: the wheel limit scales them together, keeping the arc
    v, w = LAB_LIMITS.clamp(0.16, 2.5)
    assert robot.last_command == pytest.approx((v, w)) and v < 0.16 and w < 2.5
    assert math.isclose(v / w, 0.16 / 2.5)
    assert panel.status == "driving"


def test_held_keys_drive_the_simulator_in_real_time_and_releasing_stops_it(robot, panel):
    start = robot.true_pose()
    t0 = time.perf_counter()
    for _ in range(6):
        beat(panel, 0.1, 0.0)
        time.sleep(0.1)
    release(panel)
    wall_s = time.perf_counter() - t0
    assert robot.last_command == (0.0, 0.0) and panel.status == "stopped (released)"
    # the simulation ran for the wall time the keys were held (each beat catches up at most MAX_CATCH_UP_S)
    assert robot.time() == pytest.approx(wall_s, abs=0.05)
    travelled_m = robot.true_pose()[0] - start[0]
    assert travelled_m == pytest.approx(0.1 * robot.time(), abs=0.006)
    # standing: no more simulated time passes without keys
    t_stopped = robot.time()
    time.sleep(0.2)
    beat(panel, 0.0, 0.0)
    assert robot.time() == t_stopped


def test_a_simulator_catches_up_at_most_a_quarter_second_per_beat(robot, panel):
    beat(panel, 0.1, 0.0)
    time.sleep(0.6)  # the page was slow (but within the deadman the watchdog is not yet due)
    panel._beat_at = time.perf_counter()
    beat(panel, 0.1, 0.0)
    assert robot.time() == pytest.approx(MAX_CATCH_UP_S, abs=1e-9)


def test_no_heartbeat_for_the_deadman_time_stops_the_robot(robot, panel):
    beat(panel, 0.1, 0.5)
    assert robot.last_command == (0.1, 0.5)
    deadline = time.perf_counter() + 2.0
    while robot.last_command != (0.0, 0.0) and time.perf_counter() < deadline:
        time.sleep(0.01)
    stopped_after_s = time.perf_counter() - panel._beat_at
    assert robot.last_command == (0.0, 0.0)
    assert panel.deadman_s <= stopped_after_s < panel.deadman_s + 0.3
    assert panel.status == "stopped (no key signal for 0.5 s)"


def test_a_heartbeat_that_arrives_late_is_not_obeyed(robot, panel):
    beat(panel, 0.1, 0.0)
    beat(panel, 0.1, 0.0, late_ms=2000.0)  # queued two seconds while the kernel ran a cell
    assert robot.last_command == (0.0, 0.0)
    assert panel.status == "stopped (a key signal arrived late)"
    beat(panel, 0.1, 0.0)  # a fresh one drives again
    assert robot.last_command == (0.1, 0.0)


def test_closing_the_panel_stops_the_robot_and_later_messages_do_nothing(robot, panel):
    beat(panel, 0.1, 0.0)
    panel.close()
    assert robot.last_command == (0.0, 0.0)
    beat(panel, 0.1, 0.0)
    assert robot.last_command == (0.0, 0.0)


@pytest.mark.parametrize("v, w", [(math.nan, 0.0), ("0.1", 0.0), (0.1, None), (0.0, math.inf)])
def test_a_bad_number_from_the_page_stops_the_robot_and_says_why(robot, panel, v, w):
    beat(panel, 0.1, 0.0)
    beat(panel, v, w)
    assert robot.last_command == (0.0, 0.0)
    assert panel.status.startswith("stopped: ") and ("v_mps" in panel.status or "w_radps" in panel.status)


def test_an_interrupt_while_the_kernel_is_idle_stops_the_robot(robot, panel):
    class Kernel:  # what ipykernel keeps: the SIGINT handler it puts back after each message
        saved_sigint_handler = signal.SIG_IGN

    kernel = Kernel()
    unhook = hook_interrupt(lambda: panel.stop("kernel interrupted"), kernel)
    beat(panel, 0.1, 0.0)
    kernel.saved_sigint_handler(signal.SIGINT, None)  # what ipykernel's idle loop would run
    assert robot.last_command == (0.0, 0.0) and panel.status == "stopped (kernel interrupted)"
    unhook()
    assert kernel.saved_sigint_handler is signal.SIG_IGN


def test_robot_events_that_stop_it_show_in_the_panel(robot, panel):
    beat(panel, 0.1, 0.0)
    robot._record_event("deadman", reason="no new command for 0.5 s (deadman)")
    assert panel.status == "stopped by the robot: deadman" and panel.sent == [0.0, 0.0]


def test_bad_options_name_the_argument(robot):
    with pytest.raises(ConfigError, match="deadman_s"):
        TeleopPanel(robot, deadman_s=0.0)
    with pytest.raises(ConfigError, match="robot must be a turtlelab robot"):
        TeleopPanel(None)


def test_in_a_real_kernel_an_idle_interrupt_stops_the_robot():
    """ipykernel ignores SIGINT between cells; the panel's hook still stops the robot then."""
    jupyter_client = pytest.importorskip("jupyter_client")
    manager, client = jupyter_client.manager.start_new_kernel(kernel_name="python3")
    try:
        setup = textwrap.dedent(
            """
            import time
            from turtlelab.sim import SimRobot
            from turtlelab.live import TeleopPanel
            robot = SimRobot("empty", seed=0, noise=False)
            panel = TeleopPanel(robot, view=False, deadman_s=60.0)
            panel.drive(0.1, 0.0)
            print(robot.last_command)
            """
        )
        assert "(0.1, 0.0)" in run_cell(client, setup)
        manager.interrupt_kernel()  # the kernel is idle now
        time.sleep(0.5)
        assert run_cell(client, "print(robot.last_command, panel.status)").strip() == "(0.0, 0.0) stopped (kernel interrupted)"
    finally:
        client.stop_channels()
        manager.shutdown_kernel(now=True)


def run_cell(client, code: str) -> str:
    reply = client.execute_interactive(code, timeout=60, output_hook=(out := _Output()))
    assert reply["content"]["status"] == "ok", out.text
    return out.text


class _Output:
    def __init__(self):
        self.text = ""

    def __call__(self, msg):
        if msg["msg_type"] == "stream":
            self.text += msg["content"]["text"]
        elif msg["msg_type"] == "error":
            self.text += "\n".join(msg["content"]["traceback"])


