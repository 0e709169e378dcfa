"""The LDS-02 (LD08) model: beams per revolution, range window, invalid NaN, an unsteady rate; on the simulator and the virtual robot.

Oracles: the geometry of a rectangular room (the distance from the LiDAR to its walls along
each beam), the full turn (n beams times the increment is 2 pi), the datasheet's numbers, and
the same seed giving the same revolutions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import turtlelab
from turtlelab.errors import ConfigError
from turtlelab.ros.definitions import float32
from turtlelab.ros.messages import scan_from_message
from turtlelab.ros.profiles import profile_named
from turtlelab.sim import SimRobot
from turtlelab.sim.node import TurtleBotNode
from turtlelab.spec import BURGER, LDS01, LDS02, LidarSpec, lidar_named

ROOM_M = (9.0, 3.0)  # longer than the LDS-02's 8 m one way, shorter than the LDS-01's 3.5 m the other


@pytest.fixture
def long_room(tmp_path):
    path = tmp_path / "long.toml"
    path.write_text(f'name = "long"\narena = [{ROOM_M[0]}, {ROOM_M[1]}]\nstart = {{ x = 0.5, y = 1.5, heading_deg = 0 }}\n')
    return str(path)


def room_distances_m(origin_W, angles_W) -> np.ndarray:
    """The distance from origin_W along each direction to the walls of the room (0, 0)..ROOM_M."""
    x, y = origin_W
    c, s = np.cos(angles_W), np.sin(angles_W)
    with np.errstate(divide="ignore"):
        t_x = np.where(c > 0, (ROOM_M[0] - x) / c, np.where(c < 0, -x / c, np.inf))
        t_y = np.where(s > 0, (ROOM_M[1] - y) / s, np.where(s < 0, -y / s, np.inf))
    return np.minimum(t_x, t_y)


def lidar_origin_W(pose):
    x, y, theta = pose
    ox, oy = BURGER.lidar_offset_R
    return (x + math.cos(theta) * ox - math.sin(theta) * oy, y + math.sin(theta) * ox + math.cos(theta) * oy)


def revolutions(robot: SimRobot, n: int, dt_s: float = 0.05) -> list:
    """The next ``n`` distinct scans of ``robot`` standing still."""
    scans, last = [], robot.scan().stamp_s
    while len(scans) < n:
        robot.sleep(dt_s)
        scan = robot.scan()
        if scan.stamp_s != last:
            scans.append(scan)
            last = scan.stamp_s
    return scans


# ----- names -------------------------------------------------------------------------------------------
def test_lidars_by_name():
    assert lidar_named("lds02") is LDS02 and lidar_named("LDS-02") is LDS02 and lidar_named("lds01") is LDS01
    custom = LidarSpec(name="mine", n_beams=720, angle_increment_rad=math.pi / 360)
    assert lidar_named(custom) is custom
    assert SimRobot("empty", seed=0).lidar is LDS01  # the default stays the LDS-01
    assert SimRobot("empty", seed=0, lidar="lds02").lidar is LDS02


@pytest.mark.parametrize(
    "value, message",
    [
        ("lds-2", r"unknown lidar 'lds-2'; allowed: 'lds01', 'lds02'. Did you mean 'lds02'\?"),
        (2, r"unknown lidar 2; allowed: 'lds01', 'lds02'"),
        (["lds02"], r"unknown lidar \['lds02'\]; allowed: 'lds01', 'lds02'"),
    ],
)
def test_an_unknown_lidar_names_the_argument_the_value_and_the_allowed(value, message):
    with pytest.raises(ConfigError, match=message):
        SimRobot("empty", lidar=value)


def test_the_lds02_numbers_are_the_datasheets():
    assert (LDS02.range_min_m, LDS02.range_max_m) == (0.16, 8.0)
    assert math.isnan(LDS02.invalid_value)
    assert LDS02.beams_per_revolution == (240, 260) and LDS02.rate_range_hz == (5.0, 6.0)
    assert LDS02.header_range_m == (0.0, 100.0)  # what the LD08's driver writes
    assert LDS02.longest_period_s == 0.2 and LDS01.longest_period_s == LDS01.period_s == 0.2  # the slowest LDS-02 turns at 5 Hz
    # +-10 mm up to 0.3 m, +-3 % beyond, read as +-2 sigma
    assert LDS02.range_sigma_m(np.array([0.2, 2.0])) == pytest.approx([0.005, 0.03])


# ----- the revolutions ---------------------------------------------------------------------------------
def test_each_revolution_spans_the_full_turn_with_its_own_beam_count():
    scans = revolutions(SimRobot("square", seed=4, lidar="lds02"), 60)
    counts = np.array([len(s) for s in scans])
    assert counts.min() >= 240 and counts.max() <= 260
    assert len(set(counts.tolist())) >= 10, f"the beam count should vary from scan to scan, got {sorted(set(counts.tolist()))}"
    for scan in scans:
        n, increment = len(scan), scan.angle_increment_rad
        assert n * increment == pytest.approx(2.0 * math.pi, abs=1e-12)  # the beams cover the turn once
        assert 0.0 <= scan.angle_min_rad < increment  # the first beam where the turn's first return fell
        # beam i at angle_min + i increment, evenly: every step one increment, the last one a step short of a turn
        assert np.diff(scan.angles_rad) == pytest.approx(np.full(n - 1, increment), abs=1e-12)
        assert scan.angles_rad[-1] == pytest.approx(scan.angle_min_rad + 2.0 * math.pi - increment, abs=1e-12)
    assert len({s.angle_min_rad for s in scans}) == len(scans)


def test_the_rate_is_the_units_own_and_not_quite_steady():
    robots = [SimRobot("square", seed=seed, lidar="lds02") for seed in (1, 2, 3)]
    periods = [np.diff([s.stamp_s for s in revolutions(robot, 40)]) for robot in robots]
    for p in periods:
        assert np.all((p >= 1 / 6 - 1e-9) & (p <= 1 / 5 + 1e-9)), f"every revolution should take 1/6 to 1/5 s, got {p.min():.4f}..{p.max():.4f}"
        assert p.std() > 1e-4  # not steady
        assert p.max() - p.min() < 0.1 * p.mean()  # but close to the unit's own rate
    means = [p.mean() for p in periods]
    assert len({round(m, 4) for m in means}) == 3, f"three units should turn at three rates, got {means}"


def test_the_same_seed_gives_the_same_revolutions_another_seed_others():
    def fingerprint(seed):
        return [(len(s), s.angle_min_rad, s.stamp_s, s.ranges_m.tobytes()) for s in revolutions(SimRobot("square", seed=seed, lidar="lds02"), 20)]

    assert fingerprint(7) == fingerprint(7)
    assert [f[:3] for f in fingerprint(7)] != [f[:3] for f in fingerprint(8)]


def test_looking_at_the_scan_does_not_change_the_revolutions():
    watched, unwatched = SimRobot("square", seed=5, lidar="lds02"), SimRobot("square", seed=5, lidar="lds02")
    seen = []
    for _ in range(30):
        watched.peek_scan()
        watched.drive(0.1, 0.3)
        unwatched.drive(0.1, 0.3)
        watched.sleep(0.1)
        unwatched.sleep(0.1)
        seen.append((watched.scan(), unwatched.scan()))
    for a, b in seen:
        assert (len(a), a.angle_min_rad, a.stamp_s) == (len(b), b.angle_min_rad, b.stamp_s)
        np.testing.assert_array_equal(a.ranges_m, b.ranges_m)


def test_the_lds01_stays_360_beams_at_one_degree_every_fifth_of_a_second():
    scans = revolutions(SimRobot("square", seed=4), 10)
    assert {len(s) for s in scans} == {360} and {s.angle_increment_rad for s in scans} == {2.0 * math.pi / 360}
    assert [s.stamp_s for s in scans] == [k * 0.2 for k in range(1, 11)]


# ----- the ray cast against the geometry ---------------------------------------------------------------
@pytest.mark.parametrize("heading_rad", [0.0, 0.7, -2.5])
def test_ranges_are_the_distances_to_the_walls_inside_the_window(long_room, heading_rad):
    start = (0.5, 1.5, heading_rad)
    lds02 = SimRobot(long_room, start=start, seed=0, noise=False, lidar="lds02")
    lds01 = SimRobot(long_room, start=start, seed=0, noise=False)
    for scan, lidar in ((revolutions(lds02, 1)[0], LDS02), (revolutions(lds01, 1)[0], LDS01)):
        expected = room_distances_m(lidar_origin_W(start), heading_rad + scan.angles_rad)
        inside = (expected >= lidar.range_min_m) & (expected <= lidar.range_max_m)
        np.testing.assert_allclose(scan.ranges_m[inside], expected[inside], rtol=0, atol=1e-9)
        np.testing.assert_array_equal(scan.valid, inside)
        outside = scan.ranges_m[~inside]
        assert np.all(np.isnan(outside)) if lidar is LDS02 else np.all(outside == 0.0)
    # the far end of the room, 8.2 m down the room, lies beyond even the LDS-02; the LDS-02 sees 3.5-8 m, the LDS-01 does not
    far = revolutions(SimRobot(long_room, start=start, seed=0, noise=False, lidar="lds02"), 1)[0]
    far_m = far.ranges_m[far.valid]
    assert np.any(far_m > 3.5) and far_m.max() <= 8.0


def test_a_wall_nearer_than_the_lds02s_minimum_reads_nan(long_room):
    # the LiDAR 32 mm behind the axle, 0.19 m from the back wall: the wall is 0.158 m behind it
    start = (0.19, 1.5, 0.0)
    backwards = {}
    for name in ("lds01", "lds02"):
        scan = revolutions(SimRobot(long_room, start=start, seed=0, noise=False, lidar=name), 1)[0]
        beam = int(np.argmin(np.abs(np.angle(np.exp(1j * (scan.angles_rad - math.pi))))))  # the beam nearest straight back
        backwards[name] = scan.ranges_m[beam]
    assert backwards["lds01"] == pytest.approx(0.158, abs=1e-3)  # inside the LDS-01's 0.12 m
    assert math.isnan(backwards["lds02"])  # inside the LDS-02's dead zone


def test_datasheet_noise_on_the_lds02(long_room):
    start = (0.5, 1.5, 0.0)
    scans = revolutions(SimRobot(long_room, start=start, seed=3, lidar="lds02"), 40)
    errors, sigmas = [], []
    for scan in scans:
        expected = room_distances_m(lidar_origin_W(start), scan.angles_rad)
        ok = scan.valid & (expected > 0.3)
        errors.append(scan.ranges_m[ok] - expected[ok])
        sigmas.append(LDS02.range_sigma_m(expected[ok]))
    z = np.concatenate(errors) / np.concatenate(sigmas)
    assert abs(z.mean()) < 0.05 and z.std() == pytest.approx(1.0, abs=0.05)  # 1.5 % of the range, unbiased


# ----- choosing it -------------------------------------------------------------------------------------
def test_connect_takes_the_lidar_from_the_option_else_the_environment(monkeypatch):
    monkeypatch.delenv("TURTLELAB_BACKEND", raising=False)
    monkeypatch.delenv("TURTLELAB_LIDAR", raising=False)
    assert turtlelab.connect(world="square", seed=0).lidar is LDS01
    assert turtlelab.connect(world="square", seed=0, lidar="lds02").lidar is LDS02
    monkeypatch.setenv("TURTLELAB_LIDAR", "lds02")
    assert turtlelab.connect(world="square", seed=0).lidar is LDS02
    assert turtlelab.connect(world="square", seed=0, lidar="lds01").lidar is LDS01  # the argument wins
    monkeypatch.setenv("TURTLELAB_LIDAR", "lds2")
    with pytest.raises(ConfigError, match=r"unknown lidar 'lds2'; allowed: 'lds01', 'lds02'.*\(from the TURTLELAB_LIDAR environment variable\)"):
        turtlelab.connect(world="square")


# ----- the virtual robot's LaserScan -------------------------------------------------------------------
def scan_messages(lidar: str, profile: str, n: int) -> tuple[list[dict], TurtleBotNode]:
    """The first ``n`` /scan messages of a virtual robot's node, stepped at its own tick."""
    node = TurtleBotNode(profile_named(profile), dict(world="square", seed=6, lidar=lidar), publish_clock=False)
    messages = []
    while len(messages) < n:
        messages += [m for topic, m in node.step(node.profile.tick_s, lambda topic: topic == "/scan") if topic == "/scan"]
    return messages, node


@pytest.mark.parametrize("profile", ["humble", "noetic"])
def test_the_virtual_robot_publishes_each_revolutions_geometry_and_timing(profile):
    messages, node = scan_messages("lds02", profile, 25)
    stamps = [m["header"]["stamp"] for m in messages]
    stamp_s = np.array([s.get("sec", s.get("secs")) + 1e-9 * s.get("nanosec", s.get("nsecs")) for s in stamps])
    for k, m in enumerate(messages):
        n = len(m["ranges"])
        assert 240 <= n <= 260
        assert m["angle_increment"] == float32(2.0 * math.pi / n)
        assert 0.0 <= m["angle_min"] < m["angle_increment"]
        assert m["angle_max"] == float32(m["angle_min"] + (n - 1) * (2.0 * math.pi / n))  # the last beam, as the LD08's driver writes it
        assert (m["range_min"], m["range_max"]) == (0.0, 100.0)  # the driver's header, not the sensor's window
        assert 1 / 6 - 1e-6 <= m["scan_time"] <= 1 / 5 + 1e-6
        assert m["time_increment"] == pytest.approx(m["scan_time"] / n, rel=1e-6)  # float32 both
        invalid = [r for r in m["ranges"] if not (isinstance(r, float) and 0.16 <= r <= 8.0)]
        assert all(math.isnan(r) for r in invalid)  # dropouts: NaN, never 0.0
        if k:  # a revolution's scan comes when it ends: one scan_time after the one before
            assert stamp_s[k] - stamp_s[k - 1] == pytest.approx(m["scan_time"], abs=2e-6)
    assert len({len(m["ranges"]) for m in messages}) > 5
    assert sum(math.isnan(r) for m in messages for r in m["ranges"]) > 0


def test_the_client_reads_the_lds02_scan_back_with_the_simulators_beams():
    messages, node = scan_messages("lds02", "humble", 1)
    message, sim_scan = messages[-1], node.robot.scan()
    scan = scan_from_message(message, 0.0)
    assert len(scan) == len(sim_scan)
    np.testing.assert_allclose(scan.angles_rad, sim_scan.angles_rad, atol=2e-6)  # float32 on the wire
    np.testing.assert_array_equal(scan.valid, sim_scan.valid)
    np.testing.assert_allclose(scan.ranges_m[scan.valid], sim_scan.ranges_m[sim_scan.valid], rtol=1e-6)


def test_the_virtual_lds01_keeps_its_drivers_header():
    messages, _ = scan_messages("lds01", "humble", 10)
    for m in messages:
        assert len(m["ranges"]) == 360 and m["angle_max"] == float32(2.0 * math.pi)
        assert (m["range_min"], m["range_max"]) == (float32(0.12), float32(3.5)) and m["scan_time"] == float32(0.2)
        assert not any(math.isnan(r) for r in m["ranges"])
    assert sum(m["ranges"].count(0.0) for m in messages) > 0  # its dropouts read 0.0


def test_serve_takes_the_lidar_by_name(capsys):
    from turtlelab.cli import main

    with pytest.raises(SystemExit) as exit_info:
        main(["serve", "--lidar", "lds03"])
    assert exit_info.value.code == 2
    assert "argument --lidar: invalid choice: 'lds03' (choose from" in capsys.readouterr().err
