import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import turtlelab
from turtlelab import check_robot, move_to, run
from turtlelab.errors import ConfigError
from turtlelab.sim import SimNoise, SimRobot
from turtlelab.footprint import footprint_collides
from turtlelab.shapes import Wall
from turtlelab.world import World


def perfect(world="empty", **kwargs):
    return SimRobot(world, noise=False, seed=0, **kwargs)


def test_conformance_noiseless_and_noisy():
    check_robot(perfect())
    check_robot(SimRobot("parking", seed=3))


def test_one_second_at_a_tenth_moves_a_tenth():
    robot = perfect()
    robot.drive(0.1, 0.0)
    robot.sleep(1.0)
    np.testing.assert_allclose(robot.true_pose(), (2.1, 2.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(robot.odometry().pose, (2.1, 2.0, 0.0), atol=1e-12)
    assert robot.time() == pytest.approx(1.0)


def test_ten_control_steps_equal_one_long_sleep():
    a, b = perfect(), perfect()
    for robot in (a, b):
        robot.drive(0.12, 0.7)
    for _ in range(10):
        a.sleep(0.1)
    b.sleep(1.0)
    np.testing.assert_allclose(a.true_pose(), b.true_pose(), atol=1e-12)


def test_full_turn_in_place_returns_to_the_start_heading():
    robot = perfect()
    robot.drive(0.0, 2.0)
    robot.sleep(math.pi)  # 2 pi rad
    np.testing.assert_allclose(robot.true_pose(), (2.0, 2.0, 0.0), atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(-5, 5), st.floats(-20, 20)), min_size=1, max_size=20))
def test_no_recorded_command_exceeds_the_limits(commands):
    robot = SimRobot("empty", seed=1)
    steps = iter(commands)
    trace = run(robot, lambda obs: next(steps, None), dt_s=0.05)
    assert len(trace) == len(commands) + 1
    for v, w in trace.sent:
        assert robot.limits.allows(v, w)
    np.testing.assert_allclose(trace.command[:-1], commands)


def test_driving_into_a_wall_stops_at_contact():
    robot = perfect(start=(3.5, 2.0, 0.0))  # the wall is at x = 4; the footprint's nose at x + 0.041
    trace = run(robot, lambda obs: (0.16, 0.0), dt_s=0.1, max_time_s=6.0)
    nose_x = robot.true_pose()[0] + 0.041
    assert nose_x <= 4.0
    assert nose_x == pytest.approx(4.0, abs=1e-4)
    assert len(trace.events_of("collision")) == 1  # one contact, not one per step pressed on the wall
    # every recorded pose is collision-free: never through the wall
    assert not any(footprint_collides(robot.world, pose, robot.spec) for pose in trace.truth)
    # odometry believes the robot went on: its wheels kept turning
    assert robot.odometry().pose[0] > robot.true_pose()[0] + 0.3


def test_turning_into_a_wall_never_passes_it_and_backing_off_works():
    robot = perfect(start=(3.75, 2.0, math.pi / 4))
    run(robot, lambda obs: (0.16, -1.0), dt_s=0.1, max_time_s=4.0)
    assert not footprint_collides(robot.world, robot.true_pose(), robot.spec)
    stuck = robot.true_pose()
    robot.drive(-0.1, 0.0)
    robot.sleep(1.0)
    assert np.linalg.norm(robot.true_pose()[:2] - stuck[:2]) == pytest.approx(0.1, abs=1e-6)


def drive_square(robot):
    goals = [robot.world.goals[k].position_W for k in "ABCD"]
    index = [0]

    def controller(obs):
        while index[0] < len(goals):
            step = move_to(goals[index[0]], obs.pose)
            if not step.arrived:
                return step.v_mps, step.w_radps
            obs.keep_scan(f"corner {index[0]}")
            index[0] += 1
        return None

    return run(robot, controller, max_time_s=90.0)


def test_noise_makes_odometry_drift_over_a_square():
    noisy = drive_square(SimRobot("square", seed=11))
    clean = drive_square(SimRobot("square", noise=False, seed=11))
    assert noisy.events[-1].kind == clean.events[-1].kind == "done"
    assert np.max(clean.drift_m()) < 1e-9
    assert noisy.drift_m()[-1] > 0.005  # millimetres of drift at least
    assert noisy.drift_m()[-1] < 0.3  # but a plausible amount, not a broken model


def test_a_seed_repeats_the_run_bit_for_bit():
    a, b = drive_square(SimRobot("square", seed=5)), drive_square(SimRobot("square", seed=5))
    np.testing.assert_array_equal(a.truth, b.truth)
    np.testing.assert_array_equal(a.odometry, b.odometry)
    for sa, sb in zip(a.scans, b.scans, strict=True):
        np.testing.assert_array_equal(sa.scan.ranges_m, sb.scan.ranges_m)
    c = drive_square(SimRobot("square", seed=6))
    assert not np.array_equal(a.odometry, c.odometry)


def test_two_robots_in_one_kernel_share_no_state():
    alone = SimRobot("square", seed=9)
    alone.drive(0.1, 0.3)
    for _ in range(20):
        alone.sleep(0.1)
    a, b = SimRobot("square", seed=9), SimRobot("square", seed=4)
    for robot in (a, b):
        robot.drive(0.1, 0.3)
    for _ in range(20):  # interleaved
        a.sleep(0.1)
        b.scan()
        b.sleep(0.1)
    np.testing.assert_array_equal(a.odometry().pose, alone.odometry().pose)


def test_reset_repeats_the_run():
    robot = SimRobot("square", seed=2)
    first = drive_square(robot)
    robot.reset()
    second = drive_square(robot)
    np.testing.assert_array_equal(first.odometry, second.odometry)


@pytest.mark.parametrize("read", ["scan", "imu"])
def test_reading_a_sensor_does_not_change_the_motion(read):
    reader, ignorer = SimRobot("square", seed=8), SimRobot("square", seed=8)
    for robot in (reader, ignorer):
        robot.drive(0.1, 0.2)
    for _ in range(20):
        getattr(reader, read)()
        reader.sleep(0.1)
        ignorer.sleep(0.1)
    np.testing.assert_array_equal(reader.true_pose(), ignorer.true_pose())
    np.testing.assert_array_equal(reader.odometry().pose, ignorer.odometry().pose)
    assert reader.imu() == ignorer.imu()


def test_scan_is_the_latest_revolution_at_five_hertz():
    robot = perfect()
    assert robot.scan().stamp_s == 0.0
    robot.sleep(0.3)
    assert robot.scan().stamp_s == pytest.approx(0.2)
    robot.sleep(0.1)
    assert robot.scan().stamp_s == pytest.approx(0.4)
    assert robot.scan() is robot.scan()  # one revolution, one scan


def test_noiseless_scan_sees_the_walls_from_behind_the_axle():
    robot = perfect()  # at (2, 2) facing +x in a 4 m arena; the LiDAR is at x = 1.968
    scan = robot.scan()
    assert len(scan) == 360 and scan.valid.all()
    by_degree = dict(zip(np.round(np.degrees(scan.angles_rad)).astype(int), scan.ranges_m))
    assert by_degree[0] == pytest.approx(2.032, abs=1e-9)
    assert by_degree[180] == pytest.approx(1.968, abs=1e-9)
    assert by_degree[90] == pytest.approx(2.0, abs=1e-9)
    # the points land on the walls in the world frame
    points = scan.points_world(robot.true_pose())
    on_wall = np.min(np.abs(np.column_stack([points, 4.0 - points])), axis=1)
    assert np.max(on_wall) < 1e-9


def test_nothing_in_range_is_reported_as_the_lds01_does():
    world = World("far", walls=(Wall((4.0, -10.0), (4.0, 10.0)),))  # 4 m ahead, nothing elsewhere
    robot = SimRobot(world, noise=False)
    scan = robot.scan()
    assert not scan.valid.any()
    assert np.all(scan.ranges_m == 0.0)


def test_noisy_scan_statistics_follow_the_datasheet():
    robot = SimRobot("empty", seed=0, noise=SimNoise(lidar_dropout=0.0))
    errors = []
    for _ in range(40):
        robot.sleep(0.2)
        scan = robot.scan()
        errors.append(scan.ranges_m[0] - 2.032)
    # sigma at 2 m: half of 5 % = 5.08 cm
    assert np.std(errors) == pytest.approx(0.0508, rel=0.35)


def test_odometry_heading_comes_from_the_imu():
    robot = SimRobot("empty", seed=1, noise=SimNoise(gyro_bias_radps=0.0, gyro_noise_density_radps_rthz=0.0))
    robot.drive(0.0, 1.0)
    robot.sleep(2.0)
    # wheel slip and calibration errors do not reach a heading taken from an ideal gyro
    assert robot.odometry().theta == pytest.approx(robot.true_pose()[2], abs=1e-12)
    assert robot.imu().yaw_rad == pytest.approx(robot.true_pose()[2], abs=1e-12)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"start": (1.0, float("nan"), 0.0)}, r"start must be a pose \[x, y, theta\] of 3 finite numbers, got \(1.0, nan, 0.0\)"),
        ({"start": (1.0, 2.0)}, r"start must be a pose"),
        ({"start": (0.0, 0.0, 0.0)}, r"puts the robot's footprint inside an obstacle"),
        ({"start": "nowhere"}, r"start 'nowhere' is no goal or bay of world 'empty'"),
        ({"noise": "lots"}, r"noise must be True, False or a turtlelab.sim.SimNoise, got 'lots'"),
        ({"limits": (0.2, 2.0)}, r"limits must be a turtlelab.Limits"),
    ],
)
def test_bad_arguments(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        SimRobot("empty", **kwargs)


@pytest.mark.parametrize("dt", [0.0, -0.1, float("nan"), float("inf")])
def test_bad_sleep(dt):
    with pytest.raises(ConfigError, match="dt_s must be"):
        perfect().sleep(dt)


def test_nan_command_stops_the_robot():
    robot = perfect()
    robot.drive(0.1, 0.0)
    with pytest.raises(ConfigError, match=r"v_mps must be a finite number, got nan"):
        robot.drive(float("nan"), 0.0)
    before = robot.true_pose()
    robot.sleep(1.0)
    np.testing.assert_array_equal(robot.true_pose(), before)


def test_leaving_with_by_interrupt_stops_the_simulated_robot():
    robot = perfect()
    with pytest.raises(KeyboardInterrupt):
        with robot:
            robot.drive(0.1, 0.0)
            raise KeyboardInterrupt
    before = robot.true_pose()
    robot.sleep(1.0)
    np.testing.assert_array_equal(robot.true_pose(), before)


def test_closed_robot_refuses_commands():
    robot = perfect()
    robot.close()
    with pytest.raises(turtlelab.RobotClosedError):
        robot.drive(0.1, 0.0)


def test_noise_settings_are_validated():
    with pytest.raises(ConfigError, match="wheel_slip must be >= 0, got -0.1"):
        SimNoise(wheel_slip=-0.1)


def test_a_collision_after_place_is_a_new_event():
    robot = perfect(start=(3.5, 2.0, 0.0))
    run(robot, lambda obs: (0.16, 0.0), max_time_s=5.0)
    robot.place((3.5, 2.0, 0.0))
    trace = run(robot, lambda obs: (0.16, 0.0), max_time_s=5.0)
    assert len(trace.events_of("collision")) == 1


def test_gyro_reads_rate_plus_bias_plus_noise():
    from dataclasses import replace

    noise = replace(SimNoise.off(), gyro_noise_density_radps_rthz=0.002, gyro_bias_radps=0.01)
    robot = SimRobot("empty", seed=3, noise=noise)
    robot.drive(0.0, 1.0)
    rates = []
    for _ in range(300):
        robot.sleep(0.1)
        rates.append(robot.imu().yaw_rate_radps)
    bias = robot._gyro_bias_radps  # drawn once per robot from N(0, 0.01)
    assert np.mean(rates) == pytest.approx(1.0 + bias, abs=0.005)
    # white noise of 0.002 rad/s/sqrt(Hz) sampled at the 10 ms step: sigma = 0.002 / sqrt(0.01) = 0.02 rad/s
    assert np.std(rates) == pytest.approx(0.02, rel=0.2)


@pytest.mark.parametrize("heading_deg, wrapped", [(270.0, -90.0), (180.0, 180.0), (-180.0, 180.0), (450.0, 90.0)])
def test_world_headings_are_wrapped(tmp_path, heading_deg, wrapped):
    path = tmp_path / "w.toml"
    path.write_text(f"arena = [4.0, 4.0]\nstart = {{ x = 2.0, y = 2.0, heading_deg = {heading_deg} }}\n")
    robot = SimRobot(path, seed=0)
    assert robot.odometry().theta == pytest.approx(math.radians(wrapped))
    check_robot(robot)
