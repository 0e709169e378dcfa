"""check_robot must catch broken backends, not only pass good ones."""

import pytest

from turtlelab import ContractError, check_robot, check_seed_determinism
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


class SharedRandom(SimRobot):
    """A backend that draws its scan noise from one generator shared by every robot (the global-RNG mistake)."""

    import numpy as _np

    _shared = _np.random.default_rng(0)

    def scan(self):
        scan = super().scan()
        return type(scan)(**{**scan.__dict__, "ranges_m": scan.ranges_m + self._shared.normal(0.0, 1e-3, scan.ranges_m.shape)})


class LeakyEvents(SimRobot):
    def pop_events(self):  # never empties its queue
        return [*self._events]


class BadTruth(SimRobot):
    def true_pose(self):
        return super().true_pose()[:2]


class DrivesWhenClosed(SimRobot):
    def _check_open(self):
        pass


@pytest.mark.parametrize(
    "broken, message",
    [
        (BadTruth, r"true_pose\(\) must be None or a \(3,\) array"),
        (DrivesWhenClosed, r"drive\(\) after close\(\) must raise RobotClosedError"),
    ],
)
def test_check_robot_catches_gymnasium_style_breaches(broken, message):
    with pytest.raises(ContractError, match=message):
        check_robot(broken("empty", seed=0), close_test=True)


def test_check_robot_catches_an_event_queue_that_never_empties():
    robot = LeakyEvents("empty", seed=0, noise=False, start=(3.8, 2.0, 0.0))
    robot.drive(0.16, 0.0)
    robot.sleep(2.0)  # into the wall at x = 4 m: a collision waits in the queue
    with pytest.raises(ContractError, match=r"pop_events\(\) must empty the queue"):
        check_robot(robot)


def test_the_simulator_is_deterministic_under_a_seed():
    check_seed_determinism(lambda seed: SimRobot("square", seed=seed), seed=3)


def test_check_seed_determinism_catches_a_shared_generator():
    with pytest.raises(ContractError, match=r"disagree on the scan after 1 steps"):
        check_seed_determinism(lambda seed: SharedRandom("square", seed=seed))


def test_a_closed_simulator_refuses_commands():
    check_robot(SimRobot("empty", seed=0), close_test=True)
