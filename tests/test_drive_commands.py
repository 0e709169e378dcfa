"""Any command either drives within the limits or stops the robot and raises ConfigError.

Hypothesis throws every kind of value at ``drive()``: floats of any size, NaN and inf, huge
integers and fractions, numpy scalars and 0-d arrays, text, bytes, booleans, complex
numbers, None, lists and objects whose ``float()`` fails. The oracle: a real number is
sent clamped (``Limits.clamp`` of its float); anything else raises ConfigError, and the
robot is stopped, on the contract layer itself (a recording backend) and on the simulator
(where it must not move afterwards).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from turtlelab import ConfigError, Imu, Odometry, Robot, Scan
from turtlelab.sim import SimRobot
from turtlelab.spec import LAB_LIMITS


class FloatFails(float):
    """A real number whose float() raises."""

    def __float__(self):
        raise ArithmeticError("this number cannot be read")


class FakeNumber:
    """Not a number, though it converts to one."""

    def __float__(self):
        return 0.1


reals = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False),
    st.integers(min_value=-(10**6), max_value=10**6),
    st.floats(-1.0, 1.0).map(np.float32),
    st.floats(-1.0, 1.0).map(np.float64),
    st.integers(-5, 5).map(np.int16),
    st.floats(-1.0, 1.0).map(np.array),  # 0-d arrays
    st.fractions(max_denominator=1000).filter(lambda f: abs(f) < 10**6),
)
not_commands = st.one_of(
    st.sampled_from([math.nan, -math.nan, math.inf, -math.inf, np.float64("nan"), np.array(math.inf)]),
    st.integers(min_value=10**309, max_value=10**420) | st.integers(min_value=10**309, max_value=10**420).map(lambda n: -n),
    st.integers(min_value=10**309, max_value=10**420).map(Fraction),
    st.floats(-1.0, 1.0).map(str),
    st.floats(-1.0, 1.0).map(lambda x: str(x).encode()),
    st.floats(-1.0, 1.0).map(lambda x: bytearray(str(x).encode())),
    st.booleans(),
    st.booleans().map(np.bool_),
    st.complex_numbers(allow_nan=False, max_magnitude=10),
    st.floats(-1.0, 1.0).map(lambda x: [x]),
    st.floats(-1.0, 1.0).map(lambda x: np.array([x])),
    st.floats(-1.0, 1.0).map(FloatFails),
    st.just(FakeNumber()),
    st.none(),
)
any_value = reals | not_commands


def is_real_command(value) -> bool:
    """The oracle: a real number whose float is finite (numbers.Real but never a bool)."""
    if isinstance(value, np.ndarray):
        if value.ndim != 0:
            return False
        value = value[()]
    if isinstance(value, (bool, np.bool_, FloatFails)) or not isinstance(value, (int, float, Fraction, np.integer, np.floating)):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


class RecordingRobot(Robot):
    """The contract layer over a backend that only records what reaches it."""

    def __init__(self, refuse: bool = False):
        super().__init__()
        self.sent: list[tuple[float, float]] = []
        self.refuse = refuse  # a backend that fails to send a moving command

    def odometry(self):
        return Odometry(0.0, np.zeros(3), 0.0, 0.0)

    def scan(self):
        return Scan(np.ones(360), 0.0, math.radians(1), 0.12, 3.5, 0.0)

    def imu(self):
        return Imu(0.0, 0.0, 0.0)

    def time(self):
        return 0.0

    def _send_command(self, v_mps, w_radps):
        if self.refuse and (v_mps, w_radps) != (0.0, 0.0):
            raise ConnectionError("the link refused the command")
        self.sent.append((v_mps, w_radps))

    def _advance(self, dt_s):
        pass


@settings(max_examples=400, deadline=None)
@given(v=any_value, w=any_value)
def test_the_contract_layer_drives_within_limits_or_stops_and_raises(v, w):
    robot = RecordingRobot()
    robot.drive(0.1, 0.5)
    if is_real_command(v) and is_real_command(w):
        sent = robot.drive(v, w)
        assert sent == LAB_LIMITS.clamp(float(v), float(w))
        assert all(type(x) is float for x in sent)
        assert LAB_LIMITS.allows(*sent)
        assert robot.sent[-1] == sent == robot.last_command
    else:
        with pytest.raises(ConfigError, match=r"(v_mps|w_radps) must be a finite number, got "):
            robot.drive(v, w)
        assert robot.sent[-1] == (0.0, 0.0) and robot.last_command == (0.0, 0.0)


def test_a_backend_that_fails_to_send_is_stopped_and_its_error_kept():
    robot = RecordingRobot(refuse=False)
    robot.drive(0.1, 0.0)
    robot.refuse = True
    with pytest.raises(ConnectionError, match="refused"):
        robot.drive(0.12, 0.0)
    assert robot.sent[-1] == (0.0, 0.0) and robot.last_command == (0.0, 0.0)


@pytest.fixture(scope="module")
def sim():
    return SimRobot("empty", noise=False, seed=0, start=(2.0, 2.0, 0.0))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(v=any_value, w=any_value)
def test_the_simulator_drives_within_limits_or_stops_and_raises(sim, v, w):
    sim.reset(start=(2.0, 2.0, 0.0))
    sim.drive(0.1, 0.5)
    sim.sleep(0.1)
    before = sim.true_pose()
    if is_real_command(v) and is_real_command(w):
        sent = sim.drive(v, w)
        assert sim.limits.allows(*sent) and sent == sim.last_command
        sim.sleep(0.1)
        moved_m = float(np.hypot(*(sim.true_pose()[:2] - before[:2])))
        assert moved_m <= abs(sent[0]) * 0.1 + 1e-9  # no faster than the command sent
    else:
        with pytest.raises(ConfigError):
            sim.drive(v, w)
        assert sim.last_command == (0.0, 0.0)
        sim.sleep(0.5)
        np.testing.assert_array_equal(sim.true_pose(), before)  # no motion after a failed command


@pytest.mark.parametrize("bad", [10**400, Fraction(10**400), "0.1", b"0.1", bytearray(b"0.1"), True, FloatFails(0.1)])
def test_the_issue_reproductions_stop_the_simulated_robot(bad):
    robot = SimRobot("empty", noise=False, seed=0, start=(2.0, 2.0, 0.0))
    robot.drive(0.1, 0.0)
    with pytest.raises(ConfigError, match="v_mps must be a finite number"):
        robot.drive(bad, 0.0)
    assert robot.last_command == (0.0, 0.0)
    before = robot.true_pose()
    robot.sleep(1.0)
    np.testing.assert_array_equal(robot.true_pose(), before)
