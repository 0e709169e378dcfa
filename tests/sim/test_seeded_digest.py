"""Seeded runs repeat the bits the simulator gave before its speed work.

``seeded_runs.json`` holds SHA-256 digests of seeded runs recorded with the package at commit
76db6a1 (before the simulator was made faster), made by this very file:

    python tests/sim/test_seeded_digest.py --write PACKAGE_DIR

where PACKAGE_DIR holds that commit's package under the name ``turtlelab_baseline``
(``git archive 76db6a1 turtlelab``, renamed). Every scenario drives the robot through what
the simulator does: closed-loop driving that reads the LiDAR (the 10 ms arcs, wheel slip,
gyro, odometry and the cast and noisy scans), crashes into a box and a wall (the swept contact
test and its bisection), steps that are not a multiple of 10 ms, standing still, a perfect
robot, another world. The digest covers every pose, odometry reading, IMU reading, time,
scan range and event of the run, as raw float64 bits, so one differing bit fails the test.
``benchmarks/bench_speed.py`` checks the same on its minute against the baseline itself.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import sys
from pathlib import Path

import numpy as np
import pytest

FIXTURE = Path(__file__).with_name("data") / "seeded_runs.json"


def loop_with_scans(robot, package):
    """bench_minute's loop around the parking world's box and circle, the LiDAR read at 5 Hz."""
    move_to = importlib.import_module(f"{package}.control").move_to
    for goal in [(0.7, 0.45), (1.5, 0.45), (1.75, 1.2), (0.6, 1.2), (0.35, 0.5)]:
        for k in range(150):
            step = move_to(goal, robot.odometry().pose)
            if step.arrived:
                break
            robot.drive(step.v_mps, step.w_radps)
            robot.sleep(0.1)
            yield k % 2 == 0


def crashes(robot, package):
    """Into the box, on into the wall, turning against it, away; placed, reset and odd steps on the way."""
    robot.place((0.5, 0.22, 0.0))
    for v, w, n in [(0.16, 0.0, 60), (0.16, 1.5, 20), (-0.16, 0.0, 10), (0.0, 2.5, 10), (0.16, -0.3, 80)]:
        for _ in range(n):
            robot.drive(v, w)
            robot.sleep(0.1)
            yield True
    robot.reset(seed=5)
    robot.drive(0.16, 0.2)
    for dt in [0.05, 0.037, 0.2, 0.013, 0.004, 0.1] * 6:
        robot.sleep(dt)
        yield True


def standing_and_spinning(robot, package):
    """Still (the same pose scanned again), then turning on the spot and creeping, with random commands."""
    rng = np.random.default_rng(11)
    for _ in range(15):
        robot.sleep(0.1)
        yield True
    for _ in range(120):
        robot.drive(float(rng.uniform(-0.16, 0.16)), float(rng.uniform(-2.5, 2.5)))
        robot.sleep(float(rng.choice([0.1, 0.05, 0.2])))
        yield True


SCENARIOS = {
    "parking loop": ("parking", 2, True, loop_with_scans),
    "parking loop, seed 9": ("parking", 9, True, loop_with_scans),
    "parking crashes": ("parking", 2, True, crashes),
    "parking crashes, no noise": ("parking", 3, False, crashes),
    "square, random commands": ("square", 4, True, standing_and_spinning),
    "parking, random commands": ("parking", 6, True, standing_and_spinning),
}


def record(package: str, name: str) -> dict:
    """The digest of scenario ``name`` run on ``package``'s SimRobot, with its sizes."""
    world, seed, noise, scenario = SCENARIOS[name]
    robot = importlib.import_module(f"{package}.sim").SimRobot(world, seed=seed, noise=noise)
    digest = hashlib.sha256()
    steps = scans = events = 0
    for read_scan in scenario(robot, package):
        odometry, imu = robot.odometry(), robot.imu()
        row = np.concatenate([robot.true_pose(), odometry.pose, [odometry.v_mps, odometry.w_radps, imu.yaw_rad, imu.yaw_rate_radps, robot.time()]])
        digest.update(row.astype(np.float64).tobytes())
        if read_scan:
            scan = robot.scan()
            digest.update(np.asarray(scan.ranges_m, dtype=np.float64).tobytes() + np.float64(scan.stamp_s).tobytes())
            scans += 1
        for event in robot.pop_events():
            digest.update(repr((event.stamp_s, event.kind, event.detail)).encode())
            events += 1
        steps += 1
    return {"sha256": digest.hexdigest(), "steps": steps, "scans": scans, "events": events}


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_a_seeded_run_gives_the_bits_recorded_before_the_speed_work(name):
    expected = json.loads(FIXTURE.read_text())["runs"][name]
    got = record("turtlelab", name)
    assert got == expected


def test_the_fixture_covers_contacts_scans_and_every_scenario():
    runs = json.loads(FIXTURE.read_text())["runs"]
    assert set(runs) == set(SCENARIOS)
    assert runs["parking crashes"]["events"] >= 1 and runs["parking crashes, no noise"]["events"] >= 1  # a collision each
    assert all(run["scans"] > 50 for run in runs.values())


if __name__ == "__main__":  # python tests/sim/test_seeded_digest.py --write PACKAGE_DIR
    if sys.argv[1:2] != ["--write"] or len(sys.argv) != 3:
        raise SystemExit(__doc__)
    sys.path.insert(0, sys.argv[2])
    runs = {name: record("turtlelab_baseline", name) for name in SCENARIOS}
    FIXTURE.parent.mkdir(exist_ok=True)
    FIXTURE.write_text(json.dumps({"made_by": "turtlelab at commit 76db6a1", "numpy": np.__version__, "runs": runs}, indent=1) + "\n")
    print(json.dumps(runs, indent=1))
