import math

import numpy as np
import pytest

from turtlelab import Limits, Trace, move_to, run
from turtlelab.errors import ConfigError
from turtlelab.sim import SimRobot


def goal_controller(goal):
    def controller(obs):
        step = move_to(goal, obs.pose)
        if step.arrived:
            obs.keep_scan("goal")
            obs.note("arrived", goal=goal)
            return None
        return step.v_mps, step.w_radps

    return controller


def test_trace_records_every_step():
    robot = SimRobot("empty", seed=0, noise=False)
    trace = run(robot, goal_controller((2.5, 2.5)), dt_s=0.1)
    assert [e.kind for e in trace.events] == ["arrived", "done"]
    n = len(trace)
    assert trace.t_s.shape == (n,) and trace.odometry.shape == (n, 3) and trace.truth.shape == (n, 3)
    np.testing.assert_allclose(np.diff(trace.t_s), 0.1)
    assert np.isnan(trace.estimate).all()
    # wheel speeds are v -+ L w of what was sent
    np.testing.assert_allclose(trace.wheels_mps[:, 0], trace.sent[:, 0] - 0.08 * trace.sent[:, 1])
    np.testing.assert_allclose(trace.truth[-1, :2], (2.5, 2.5), atol=0.02)
    assert len(trace.scans) == 1 and trace.scans[0].label == "goal"
    assert robot.last_command == (0.0, 0.0)  # stopped at the end


def test_timeout_is_an_event_and_stops_the_robot():
    robot = SimRobot("empty", seed=0, noise=False)
    trace = run(robot, lambda obs: (0.0, 0.5), dt_s=0.1, max_time_s=1.0)
    assert trace.events[-1].kind == "timeout"
    assert trace.duration_s == pytest.approx(1.0)
    assert robot.last_command == (0.0, 0.0)


def test_controller_error_stops_the_robot():
    robot = SimRobot("empty", seed=0, noise=False)

    def broken(obs):
        if obs.t_s > 0.45:
            raise RuntimeError("controller bug")
        return 0.1, 0.0

    with pytest.raises(RuntimeError, match="controller bug"):
        run(robot, broken)
    assert robot.last_command == (0.0, 0.0)


def test_estimator_is_recorded():
    robot = SimRobot("empty", seed=0, noise=False)
    trace = run(robot, lambda obs: (0.1, 0.0), max_time_s=0.5, estimator=lambda obs, sent: obs.pose + 1.0)
    np.testing.assert_allclose(trace.estimate[:-1], trace.odometry[:-1] + 1.0)


def test_save_and_load_round_trip(tmp_path):
    robot = SimRobot("parking", seed=2)
    trace = run(robot, lambda obs: (0.16, 0.0), max_time_s=12.0)  # along the wall into the arena's end
    assert trace.collided
    trace.save(tmp_path / "run.npz")
    back = Trace.load(tmp_path / "run.npz")
    np.testing.assert_array_equal(back.truth, trace.truth)
    np.testing.assert_array_equal(back.sent, trace.sent)
    assert [(e.stamp_s, e.kind, e.detail) for e in back.events] == [(e.stamp_s, e.kind, e.detail) for e in trace.events]
    assert back.world_name == "parking"
    assert back.limits == trace.limits == robot.limits and back.goal_W is None
    np.testing.assert_array_equal(back.start_W, trace.start_W)
    from turtlelab.plotting import plot_trace

    ax = plot_trace(back, world=robot.world)  # a saved collision is drawn like a live one
    assert "collision" in [line.get_label() for line in ax.lines]


def test_a_run_records_its_limits_start_and_goal(tmp_path):
    robot = SimRobot("square", seed=0, limits=Limits(0.1, 1.0))
    start_W = robot.true_pose()
    trace = run(robot, lambda obs: (0.1, 0.0), max_time_s=0.3, goal_W=(1.75, 0.75))
    assert trace.limits == Limits(0.1, 1.0)
    np.testing.assert_array_equal(trace.start_W, start_W)
    trace.save(tmp_path / "run.npz")
    back = Trace.load(tmp_path / "run.npz")
    assert back.limits == Limits(0.1, 1.0)
    np.testing.assert_array_equal(back.goal_W, [1.75, 0.75])
    np.testing.assert_array_equal(back.start_W, start_W)


def test_a_run_does_not_report_collisions_from_before_it():
    robot = SimRobot("empty", seed=0, noise=False, start=(3.5, 2.0, 0.0))
    robot.drive(0.16, 0.0)
    robot.sleep(4.0)  # into the wall
    robot.place((2.0, 2.0, 0.0))
    trace = run(robot, lambda obs: (0.1, 0.0), max_time_s=2.0, stop_on_collision=True)
    assert not trace.collided and trace.events[-1].kind == "timeout"


@pytest.mark.parametrize("kwargs", [{"dt_s": 0.0}, {"max_time_s": -1.0}, {"dt_s": math.nan}])
def test_bad_run_arguments(kwargs):
    with pytest.raises(ConfigError):
        run(SimRobot("empty"), lambda obs: None, **kwargs)


def test_plots_draw_what_the_trace_holds():
    from turtlelab.plotting import plot_scan, plot_trace

    trace = run(SimRobot("square", seed=1), goal_controller((1.75, 0.75)))
    ax = plot_trace(trace)
    labels = [line.get_label() for line in ax.lines]
    assert "ground truth" in labels and "odometry" in labels
    truth_line = ax.lines[labels.index("ground truth")]
    np.testing.assert_array_equal(truth_line.get_xydata(), trace.truth[:, :2])
    kept = trace.scans[0]
    plot_scan(kept.scan, kept.true_pose, ax)
    assert ax.lines[-1].get_xydata().shape == (kept.scan.valid.sum(), 2)


def test_stop_on_collision_ends_the_run_at_the_first_touch():
    robot = SimRobot("empty", seed=0, noise=False, start=(3.5, 2.0, 0.0))
    trace = run(robot, lambda obs: (0.16, 0.0), max_time_s=20.0, stop_on_collision=True)
    assert trace.events[-1].kind == "collision"
    assert trace.duration_s < 4.0  # 0.45 m at 0.16 m/s, then it stops instead of pressing on
    assert robot.last_command == (0.0, 0.0)
