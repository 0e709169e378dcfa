"""check_robot must catch broken backends, not only pass good ones."""

import pytest

from turtlelab import ContractError, check_robot
from turtlelab.sim import SimRobot


class IgnoresStop(SimRobot):
    def stop(self):  # a backend that forgets to stop
        pass


class FrozenClock(SimRobot):
    def _advance(self, dt_s):
        pass


class Unwrapped(SimRobot):
    def odometry(self):
        odom = super().odometry()
        return type(odom)(odom.stamp_s, odom.pose + (0.0, 0.0, 7.0), odom.v_mps, odom.w_radps)


class NoClamp(SimRobot):
    def drive(self, v_mps, w_radps):
        self._send_command(v_mps, w_radps)
        self._last_command = (v_mps, w_radps)
        return v_mps, w_radps


@pytest.mark.parametrize(
    "broken, message",
    [
        (IgnoresStop, r"stop\(\) must leave last_command \(0, 0\)"),
        (FrozenClock, r"sleep\(0.1\) must advance time\(\)"),
        (Unwrapped, r"heading must be wrapped"),
        (NoClamp, r"drive\(10, -10\) sent \(10.0, -10.0\), outside the limits"),
    ],
)
def test_check_robot_catches_broken_backends(broken, message):
    with pytest.raises(ContractError, match=message):
        check_robot(broken("empty", seed=0))


def test_check_robot_rejects_non_robots():
    with pytest.raises(ContractError, match="must subclass turtlelab.Robot"):
        check_robot(object())
