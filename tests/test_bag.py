"""Recorded runs as ROS bags: round trips, the bags as other readers see them, replay, and bad bags."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

rosbags = pytest.importorskip("rosbags", reason="bags need rosbags (the bags and test extras)")
mcap_reader = pytest.importorskip("mcap.reader", reason="the MCAP oracle needs the mcap package (the test extra)")

from rosbags.typesys import Stores, get_typestore  # noqa: E402

import turtlelab  # noqa: E402
from turtlelab import BagError, ConfigError, MissingExtraError, Recorder, load_bag, save_bag  # noqa: E402
from turtlelab.bag import Recording, read_bag  # noqa: E402
from turtlelab.cli import main  # noqa: E402
from turtlelab.localisation import Ekf, LandmarkMap  # noqa: E402
from turtlelab.readings import Odometry  # noqa: E402
from turtlelab.scenarios import simulate_square  # noqa: E402
from turtlelab.trajectory import WaypointFollower  # noqa: E402

FORMATS = [("humble", "run"), ("jazzy", "run"), ("humble", "run.mcap"), ("jazzy", "run.mcap"), ("noetic", "run.bag")]  # no suffix: a rosbag2 folder
STORES = {"noetic": Stores.ROS1_NOETIC, "humble": Stores.ROS2_HUMBLE, "jazzy": Stores.ROS2_JAZZY}


@pytest.fixture(scope="module")
def square():
    trace, _ = simulate_square(seed=2)
    return trace


@pytest.fixture(scope="module")
def recorded():
    """A short run on the square course, recorded step by step, with the EKF riding along live."""
    room = turtlelab.load_world("square")
    robot = Recorder(turtlelab.connect(world="square", seed=3))
    ekf = Ekf(room.start_pose, LandmarkMap.from_world(room))
    follower = WaypointFollower([room.goals["A"].position_W, room.goals["B"].position_W], labels="AB")
    with robot:
        trace = turtlelab.run(robot, follower, estimator=ekf, max_time_s=follower.max_time_s)
    return room, robot, trace, ekf


@pytest.mark.parametrize("profile, name", FORMATS)
def test_a_trace_survives_the_bag_within_the_messages_precision(square, tmp_path, profile, name):
    path = save_bag(square, tmp_path / name, profile=profile)
    back = load_bag(path)
    assert len(back) == len(square)
    assert np.allclose(back.t_s, square.t_s, rtol=0, atol=1e-9)  # stamps: whole nanoseconds
    assert np.array_equal(back.sent, square.sent) and np.array_equal(back.command, back.sent)  # float64 on the wire
    assert np.allclose(back.wheels_mps, square.wheels_mps, rtol=0, atol=1e-15)
    assert np.allclose(back.odometry, square.odometry, rtol=0, atol=1e-12)  # the yaw through a quaternion
    assert np.allclose(back.truth, square.truth, rtol=0, atol=1e-12)
    assert np.all(np.isnan(back.estimate))
    assert back.events == square.events
    assert (back.world_name, back.limits) == (square.world_name, square.limits)
    assert np.array_equal(back.start_W, square.start_W) and back.goal_W is None
    assert [k.label for k in back.scans] == [k.label for k in square.scans] == list("ABCD")
    for kept, original in zip(back.scans, square.scans):
        assert np.array_equal(kept.scan.valid, original.scan.valid)
        # LaserScan ranges are float32: each range within half a float32 step
        assert np.array_equal(kept.scan.ranges_m[kept.scan.valid], original.scan.ranges_m[original.scan.valid].astype(np.float32))
        assert np.array_equal(kept.odometry_pose, original.odometry_pose)


def test_the_mcap_file_opens_with_the_mcap_reader(square, tmp_path):
    path = save_bag(square, tmp_path / "run.mcap")
    with open(path, "rb") as stream:
        reader = mcap_reader.make_reader(stream)
        summary = reader.get_summary()
        channels = {c.topic: c for c in summary.channels.values()}
        counts = {}
        for schema, channel, message in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            assert message.data[:2] == b"\x00\x01"  # CDR, little-endian
    assert summary.schemas[channels["/odom"].schema_id].name == "nav_msgs/msg/Odometry"
    assert counts["/odom"] == counts["/tf"] == counts["/cmd_vel"] == len(square)
    assert counts["/scan"] == 4 and counts["/turtlelab/run"] == 1
    assert counts["/sim/events"] == len(square.events)


@pytest.mark.parametrize("profile, name", FORMATS)
def test_every_message_has_the_typestores_type_and_fields(square, tmp_path, profile, name):
    """rosbags' own reader, and the distribution's typestore as the oracle of every type and field."""
    from rosbags.highlevel import AnyReader

    path = save_bag(square, tmp_path / name, profile=profile)
    store = get_typestore(STORES[profile])
    expected = {"/odom": "nav_msgs/msg/Odometry", "/scan": "sensor_msgs/msg/LaserScan", "/sim/events": "std_msgs/msg/String",
                "/cmd_vel": "geometry_msgs/msg/TwistStamped" if profile == "jazzy" else "geometry_msgs/msg/Twist"}
    with AnyReader([path], default_typestore=store) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert {topic: types[topic] for topic in expected} == expected
        for connection in reader.connections:
            if profile == "noetic" and connection.msgtype in store.fielddefs:  # ROS 1 checks its definitions by md5
                assert connection.digest == store.generate_msgdef(connection.msgtype)[1], connection.topic
        n = 0
        for connection, _, raw in reader.messages():
            message = reader.deserialize(raw, connection.msgtype)
            official = [name for name, _ in reader.typestore.fielddefs[connection.msgtype][1]]
            assert [f for f in message.__dataclass_fields__ if f != "__msgtype__"] == official
            if connection.msgtype in store.fielddefs:
                assert official == [name for name, _ in store.fielddefs[connection.msgtype][1]], connection.topic
            n += 1
    assert n == 3 * len(square) + 4 + len(square.events) + 1 + int(np.isfinite(square.truth).all(axis=1).sum())


@pytest.mark.parametrize("profile, version", [("humble", 8), ("jazzy", 9)])
def test_a_rosbag2_folder_holds_the_metadata_ros2_bag_reads(square, tmp_path, profile, version):
    """metadata.yaml against the MCAP file beside it, read by the mcap package: files, counts, types, times."""
    import yaml

    folder = save_bag(square, tmp_path / "lap", profile=profile)
    info = yaml.safe_load((folder / "metadata.yaml").read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
    assert info["version"] == version and info["storage_identifier"] == "mcap"
    (mcap_file,) = folder.glob("*.mcap")
    assert info["relative_file_paths"] == [mcap_file.name] and sorted(p.name for p in folder.iterdir()) == sorted([mcap_file.name, "metadata.yaml"])
    with open(mcap_file, "rb") as stream:
        reader = mcap_reader.make_reader(stream)
        counts, types, stamps = {}, {}, []
        for schema, channel, message in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            types[channel.topic] = schema.name
            stamps.append(message.log_time)
    listed = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert {name: t["message_count"] for name, t in listed.items()} == counts
    assert {name: t["topic_metadata"]["type"] for name, t in listed.items()} == types
    assert all(t["topic_metadata"]["serialization_format"] == "cdr" for t in listed.values())
    assert info["message_count"] == sum(counts.values())
    assert info["starting_time"]["nanoseconds_since_epoch"] == min(stamps)
    assert info["duration"]["nanoseconds"] == max(stamps) - min(stamps)
    # saved again over itself: the bag is replaced, and reads the same as the MCAP file alone
    assert save_bag(square, folder, profile=profile) == folder
    alone = load_bag(save_bag(square, tmp_path / "lap.mcap", profile=profile))
    again = load_bag(folder)
    assert np.array_equal(again.odometry, alone.odometry) and np.array_equal(again.t_s, alone.t_s)


def test_the_bags_topic_types_are_messages_of_every_distribution():
    from turtlelab.bag import TOPICS
    from turtlelab.ros.profiles import profile_named
    from turtlelab.ros.serialization import ros_type_name, typestore

    for name, store in STORES.items():
        official = get_typestore(store).fielddefs  # rosbags names ROS 1 types pkg/msg/Type too
        written = typestore(profile_named(name)).fielddefs  # what bags are written with: the official ones, plus tf2_msgs on Noetic
        for topic, allowed in TOPICS.items():
            names = [ros_type_name(t) for t in allowed]
            assert names and all(n in written for n in names), (name, topic)
            assert all(written[n] == official[n] for n in names if n in official), (name, topic)


def test_a_recorded_run_replays_through_the_ekf_offline(recorded, tmp_path):
    room, robot, trace, ekf = recorded
    path = robot.save_bag(tmp_path / "lap.mcap", profile="jazzy")
    replay = load_bag(path, estimator=Ekf(room.start_pose, LandmarkMap.from_world(room)))
    live = ekf.history.x
    assert len(replay) == len(live) + 1  # the run's last row: the stop, after the filter's last step
    # the same filter over the same readings: the scans went through float32, nothing else changed
    assert np.max(np.abs(replay.estimate[:-1] - live)) < 1e-6
    assert np.allclose(replay.odometry, trace.odometry, rtol=0, atol=1e-12)
    assert np.allclose(replay.truth, trace.truth, rtol=0, atol=1e-12)
    recording = read_bag(path)
    assert len(recording.scans) >= 5 * trace.duration_s - 1  # every revolution, 5 Hz
    assert len(recording.imu) == len(recording.odometry) == len(trace)


def test_a_recorder_is_a_robot_that_passes_the_contract():
    turtlelab.check_robot(Recorder(turtlelab.connect(world="square", seed=1)), close_test=True)


def _bag_with(tmp_path, topics: dict, name="bad.mcap", profile="humble"):
    """A bag written with rosbags directly: topic -> (ros type, [(bag time ns, rosbridge dict)])."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    from turtlelab.ros.profiles import profile_named
    from turtlelab.ros.serialization import serialize, typestore

    chosen = profile_named(profile)
    folder = tmp_path / "folder"
    with Writer(folder, version=Writer.VERSION_LATEST, storage_plugin=StoragePlugin.MCAP) as writer:
        for topic, (msgtype, messages) in topics.items():
            connection = writer.add_connection(topic, msgtype, typestore=typestore(chosen))
            for t_ns, message in messages:
                writer.write(connection, t_ns, serialize(message, msgtype, chosen))
    return next(folder.glob("*.mcap"))


def _odometry(stamps_s, profile="humble"):
    from turtlelab.ros.messages import odometry_message
    from turtlelab.ros.profiles import profile_named

    return [(int(t * 1e9), odometry_message(Odometry(t, np.zeros(3), 0.0, 0.0), profile_named(profile))) for t in stamps_s]


TWIST = {"linear": {"x": 0.1, "y": 0.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": 0.0}}


def test_a_bag_without_a_needed_topic_names_it(tmp_path):
    path = _bag_with(tmp_path, {"/odom": ("nav_msgs/msg/Odometry", _odometry([1.0, 2.0]))})
    with pytest.raises(BagError, match=r"no /cmd_vel topic \(geometry_msgs/Twist or geometry_msgs/TwistStamped\).*has \['/odom'\]"):
        load_bag(path)


def test_stamps_that_go_back_in_time_are_named_with_their_topic(tmp_path):
    odom = _odometry([1.0, 3.0])
    late = _odometry([2.0])[0][1]
    topics = {"/odom": ("nav_msgs/msg/Odometry", [odom[0], (int(2.5e9), odom[1][1]), (int(3e9), late)]), "/cmd_vel": ("geometry_msgs/msg/Twist", [(int(1e9), TWIST)])}
    with pytest.raises(BagError, match=r"stamps on /odom go back in time: 2\.000000000 s after 3\.000000000 s"):
        load_bag(_bag_with(tmp_path, topics))


def test_a_topic_of_an_unexpected_type_is_named(tmp_path):
    topics = {"/odom": ("std_msgs/msg/String", [(1, {"data": "x"})]), "/cmd_vel": ("geometry_msgs/msg/Twist", [(1, TWIST)])}
    with pytest.raises(BagError, match=r"topic /odom has type std_msgs/msg/String; expected nav_msgs/Odometry"):
        load_bag(_bag_with(tmp_path, topics))


def test_a_type_no_typestore_knows_is_named_with_its_topic(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_types_from_msg

    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg("float32 reading", "lab_msgs/msg/Weird"))
    folder = tmp_path / "weird"
    with Writer(folder, version=Writer.VERSION_LATEST, storage_plugin=StoragePlugin.MCAP) as writer:
        writer.add_connection("/scan", "lab_msgs/msg/Weird", typestore=store)
        writer.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=store)
        writer.add_connection("/cmd_vel", "geometry_msgs/msg/Twist", typestore=store)
    with pytest.raises(BagError, match=r"topic /scan has type lab_msgs/msg/Weird; expected sensor_msgs/LaserScan"):
        load_bag(next(folder.glob("*.mcap")))


def test_bad_paths_and_profiles_are_refused(square, tmp_path):
    with pytest.raises(ConfigError, match=r"must have no suffix \(a rosbag2 folder.*\), or end in \.mcap .* or \.bag"):
        save_bag(square, tmp_path / "run.db3")
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "keep.txt").write_text("mine")
    with pytest.raises(ConfigError, match=r"is a folder, not a rosbag2 bag; give a new name"):
        save_bag(square, tmp_path / "notes")
    assert (tmp_path / "notes" / "keep.txt").read_text() == "mine"  # a folder of anything else is never replaced
    with pytest.raises(ConfigError, match=r"is a folder without a metadata\.yaml: not a rosbag2 bag"):
        load_bag(tmp_path / "notes")
    with pytest.raises(ConfigError, match=r"profile 'noetic' writes a \.bag file, but the path is .*run'"):
        save_bag(square, tmp_path / "run", profile="noetic")
    with pytest.raises(ConfigError, match=r"profile 'noetic' writes a \.bag file"):
        save_bag(square, tmp_path / "run.mcap", profile="noetic")
    with pytest.raises(ConfigError, match="Trace, a Recorder or a Recording"):
        save_bag([1, 2], tmp_path / "run.mcap")
    with pytest.raises(ConfigError, match="no bag at"):
        load_bag(tmp_path / "absent.mcap")
    with pytest.raises(BagError, match=r"no /odom topic \(nav_msgs/Odometry\)"):
        load_bag(save_bag(Recording(commands=[(0.0, 0.0, 0.0)]), tmp_path / "empty.mcap"))


def test_without_rosbags_the_error_names_the_extra(square, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "rosbags", None)
    with pytest.raises(MissingExtraError, match=r'pip install "turtlelab\[bags\]"'):
        save_bag(square, tmp_path / "run.mcap")


def test_demo_square_writes_a_bag(tmp_path, capsys):
    bag = tmp_path / "square.mcap"
    assert main(["demo", "square", "--out", str(tmp_path / "square.png"), "--bag", str(bag)]) == 0
    assert f"wrote {bag}" in capsys.readouterr().out
    trace = load_bag(bag)
    assert [k.label for k in trace.scans] == list("ABCD") and trace.world_name == "square"
    assert math.isclose(trace.duration_s, simulate_square(seed=0)[0].duration_s, abs_tol=1e-9)


def test_the_shipped_bag_is_what_its_scenario_records(tmp_path):
    """data/runs/square_lap.mcap is record_square_lap() with its defaults: the shipped data follows the code."""
    from turtlelab import data_path
    from turtlelab.scenarios import SQUARE_LAP_BAG, record_square_lap

    shipped_path = data_path(*SQUARE_LAP_BAG)
    assert shipped_path.stat().st_size < 1_000_000
    shipped, fresh = read_bag(shipped_path), read_bag(record_square_lap(tmp_path / "lap.mcap"))
    assert [o.stamp_s for o in shipped.odometry] == [o.stamp_s for o in fresh.odometry]
    assert np.array_equal([o.pose for o in shipped.odometry], [o.pose for o in fresh.odometry])
    assert np.array_equal([s.ranges_m for s in shipped.scans], [s.ranges_m for s in fresh.scans], equal_nan=True)
    assert shipped.commands == fresh.commands and shipped.truth == fresh.truth and shipped.meta == fresh.meta


@pytest.mark.parametrize("profile, name", [("noetic", "ros.bag"), ("jazzy", "ros.mcap")])
def test_a_run_on_the_ros_backend_records_and_reads_back(tmp_path, profile, name):
    """The Recorder around the ros backend (the virtual TurtleBot3 over rosbridge): a robot's bag, without ground truth."""
    pytest.importorskip("roslibpy")
    pytest.importorskip("websockets")
    from turtlelab.sim.server import VirtualTurtleBot

    with VirtualTurtleBot("square", profile=profile, seed=1, port=0) as bot:
        robot = Recorder(turtlelab.connect("ros", port=bot.port))
        try:
            with robot:
                for _ in range(8):
                    robot.drive(0.1, 0.2)
                    robot.sleep(0.1)
        finally:
            robot.close()
    path = robot.save_bag(tmp_path / name, profile=profile)
    recording, trace = read_bag(path), load_bag(path)
    assert recording.truth == [] and np.all(np.isnan(trace.truth))  # a robot's bag has no ground truth
    assert len(recording.scans) >= 2 and len(recording.imu) >= 5 and len(trace) == len(recording.odometry) >= 5
    assert recording.commands[0][1:] == pytest.approx((0.1, 0.2)) and recording.commands[-1][1:] == (0.0, 0.0)
    stamps = [o.stamp_s for o in robot.recording.odometry]
    assert np.allclose(trace.t_s, stamps, rtol=0, atol=1e-9) and np.all(np.diff(trace.t_s) > 0)  # ROS time, as the robot stamped it
    assert np.allclose(trace.odometry, [o.pose for o in robot.recording.odometry], rtol=0, atol=1e-12)
