"""Recorded runs as ROS bags: rosbag2 (MCAP storage) for the ROS 2 profiles, rosbag1 for Noetic.

Record in the lab, analyse at home: a run on the simulator or on a robot is kept in the
format every ROS tool (``ros2 bag``, ``rosbag``, Foxglove, the ``mcap`` command) opens::

    with Recorder(turtlelab.connect()) as robot:        # any robot: every reading at every step
        trace = turtlelab.run(robot, follower)
    robot.save_bag("lap")                               # a rosbag2 folder: metadata.yaml + lap.mcap (humble; profile="jazzy")
    save_bag(trace, "lap.mcap")                         # .mcap: the MCAP file alone; .bag: rosbag1 (noetic)

    trace = load_bag("lap")                             # a Trace, as run() returns it (a folder, an .mcap or a .bag)
    trace = load_bag("lap", estimator=ekf)              # ... replayed through an estimator, offline

A rosbag2 folder is what ``ros2 bag record -s mcap -o lap`` writes and what ``ros2 bag
play lap`` and ``ros2 bag info lap`` open as they are; an MCAP file alone opens in Foxglove
and the ``mcap`` tool, and in ``ros2 bag`` given its storage (``ros2 bag play -s mcap lap.mcap``).

==================  =================================  ==========================================
topic               type                               holds
==================  =================================  ==========================================
/odom               nav_msgs/Odometry                  odometry pose and velocities, each step
/tf                 tf2_msgs/TFMessage                 odom -> base_footprint, with each /odom
/cmd_vel            Twist (TwistStamped on jazzy)      the command sent, after clamping
/scan               sensor_msgs/LaserScan              each new revolution (a Trace: its kept scans)
/imu                sensor_msgs/Imu                    yaw and yaw rate, each step (Recorder only)
/sim/ground_truth   nav_msgs/Odometry                  simulator only: the true pose, frame world
/sim/events         std_msgs/String                    simulator only: events as JSON (collisions...)
/turtlelab/run      std_msgs/String                    the run's world, limits, start, goal, scan labels
==================  =================================  ==========================================

Stamps are the robot's clock (``robot.time()``); a message's bag time is its stamp. The
writing and reading are rosbags' (``pip install "turtlelab[bags]"``); the messages are
those of :mod:`turtlelab.ros.messages`, so a bag from the virtual robot or from any
TurtleBot3 with these topics reads the same. What a bag cannot hold comes back as the
trace's ``command`` equal to ``sent`` (the controller's wish before clamping is not on the wire).
"""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .contract import Event, Robot
from .errors import ConfigError, MessageError, MissingExtraError, TurtlelabError
from .kinematics import unicycle_to_wheels
from .readings import Imu, Odometry, Scan
from .ros.messages import (
    cmd_vel_from_message,
    cmd_vel_message,
    header_message,
    imu_from_message,
    imu_message,
    odometry_from_message,
    odometry_message,
    scan_from_message,
    scan_message,
    stamp_seconds,
    yaw_quaternion,
)
from .ros.profiles import Profile, profile_named
from .ros.topics import CMD_VEL_TYPES, TOPIC_TYPES
from .run import KeptScan, Observation, Trace
from .spec import Limits

__all__ = ["BagError", "Recording", "Recorder", "save_bag", "read_bag", "load_bag", "TOPICS", "REQUIRED_TOPICS"]

# topic -> the canonical types it may carry (the robot's own table, turtlelab.ros.topics)
TOPICS: dict[str, tuple[str, ...]] = {
    "/cmd_vel": CMD_VEL_TYPES,
    **{topic: (TOPIC_TYPES[topic],) for topic in ("/odom", "/tf", "/scan", "/imu", "/sim/ground_truth", "/sim/events", "/turtlelab/run")},
}
REQUIRED_TOPICS = ("/odom", "/cmd_vel")  # a trace needs the pose and the command at each step
_SUFFIXES = {
    "": "a rosbag2 folder, metadata.yaml and MCAP storage, for a ROS 2 profile",
    ".mcap": "the MCAP storage file alone, for a ROS 2 profile",
    ".bag": "rosbag1 for noetic",
}
# the rosbag2 metadata version each ROS 2 distribution's ros2 bag writes and reads: 8 (offered QoS as a
# YAML string, Humble's form) or 9 (Jazzy's); rosbags writes these two
_ROSBAG2_VERSION = {"humble": 8, "jazzy": 9}


class BagError(TurtlelabError, ValueError):
    """A bag that cannot be read as a run: a topic missing, out of order, or of a type not expected."""


def _ns(t_s: float) -> int:
    return int(round(t_s * 1e9))


# ----- what a run recorded, as readings --------------------------------------------------------------
@dataclass
class Recording:
    """A run's readings, topic by topic, in the robot's time [s]; what a bag holds.

    ``commands`` (n, 3) rows (t, v, w) of the command sent; ``truth`` rows (t, x, y, theta)
    (simulator only); ``meta``: the world's name, limits, start and goal, kept scans' labels.
    """

    odometry: list[Odometry] = field(default_factory=list)
    scans: list[Scan] = field(default_factory=list)
    imu: list[Imu] = field(default_factory=list)
    commands: list[tuple[float, float, float]] = field(default_factory=list)
    truth: list[tuple[float, float, float, float]] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    meta: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_trace(cls, trace: Trace) -> Recording:
        """A trace's rows as messages: odometry (velocities: the command sent), commands, truth, kept scans, events."""
        recording = cls(events=list(trace.events))
        for t, sent, pose, truth in zip(trace.t_s, trace.sent, trace.odometry, trace.truth):
            recording.odometry.append(Odometry(float(t), pose.copy(), float(sent[0]), float(sent[1])))
            recording.commands.append((float(t), float(sent[0]), float(sent[1])))
            if np.all(np.isfinite(truth)):
                recording.truth.append((float(t), *map(float, truth)))
        recording.scans = [kept.scan for kept in trace.scans]
        recording.meta = {
            "world": trace.world_name,
            "limits": None if trace.limits is None else dataclasses.asdict(trace.limits),
            "start_W": None if trace.start_W is None else trace.start_W.tolist(),
            "goal_W": None if trace.goal_W is None else trace.goal_W.tolist(),
            "kept_scans": [
                {
                    "stamp_ns": _ns(k.scan.stamp_s),
                    "label": k.label,
                    "odometry_pose": np.asarray(k.odometry_pose, dtype=float).tolist(),
                    "true_pose": None if k.true_pose is None else np.asarray(k.true_pose, dtype=float).tolist(),
                }
                for k in trace.scans
            ],
        }
        return recording


class Recorder(Robot):
    """``robot`` with a recorder around it: after every step, what it reads is kept for a bag.

    At the start and after each ``sleep``: the odometry and the IMU (when their stamps are
    new), each new scan, the ground truth where the backend knows it, and the events; every
    command sent. Everything else is the wrapped robot's (limits, safety, stopping);
    ``close()`` closes it too. ``save_bag(path)`` writes what was recorded so far.
    """

    def __init__(self, robot: Robot):
        if not isinstance(robot, Robot):
            raise ConfigError(f"robot must be a turtlelab.Robot (from turtlelab.connect()), got {type(robot).__name__}")
        super().__init__(robot.limits)
        self.robot = robot
        self.recording = Recording(meta={"world": getattr(getattr(robot, "world", None), "name", None), "limits": dataclasses.asdict(robot.limits)})
        self._last = {"odometry": -math.inf, "scan": -math.inf, "imu": -math.inf, "truth": -math.inf}
        self._sample()

    @property
    def world(self):
        """The wrapped robot's world (a simulator's), or None."""
        return getattr(self.robot, "world", None)

    def odometry(self) -> Odometry:
        return self.robot.odometry()

    def scan(self) -> Scan:
        return self.robot.scan()

    def imu(self) -> Imu:
        return self.robot.imu()

    def time(self) -> float:
        return self.robot.time()

    def true_pose(self):
        return self.robot.true_pose()

    def _send_command(self, v_mps: float, w_radps: float) -> None:
        self.robot.drive(v_mps, w_radps)
        v, w = self.robot.last_command
        self.recording.commands.append((self.robot.time(), v, w))

    def _advance(self, dt_s: float) -> None:
        self.robot.sleep(dt_s)
        self._sample()

    def _release(self) -> None:
        self.robot.close()

    def _sample(self) -> None:
        """Keep what is new since the last step."""
        rec, last = self.recording, self._last
        odometry = self.robot.odometry()
        if odometry.stamp_s > last["odometry"]:
            last["odometry"] = odometry.stamp_s
            rec.odometry.append(odometry)
        imu = self.robot.imu()
        if imu.stamp_s > last["imu"]:
            last["imu"] = imu.stamp_s
            rec.imu.append(imu)
        scan = self.robot.scan()
        if scan.stamp_s > last["scan"]:
            last["scan"] = scan.stamp_s
            rec.scans.append(scan)
        truth = self.robot.true_pose()
        t = self.robot.time()
        if truth is not None and t > last["truth"]:
            last["truth"] = t
            rec.truth.append((t, *map(float, truth)))
        events = self.robot.pop_events()
        rec.events.extend(events)
        self._events.extend(events)  # the run still hears of them through pop_events()

    def save_bag(self, path, *, profile: str | Profile | None = None) -> Path:
        """Write what was recorded to ``path`` (.mcap or .bag); see :func:`save_bag`."""
        return save_bag(self.recording, path, profile=profile)


# ----- writing -------------------------------------------------------------------------------------------
def _rosbags(what: str):
    try:
        import rosbags  # noqa: F401
    except ImportError:
        raise MissingExtraError("rosbags", "bags", what) from None


def _profile_for(path: Path, profile) -> Profile:
    suffix = path.suffix.lower()
    if suffix not in _SUFFIXES:
        raise ConfigError(
            f"a bag's path must have no suffix ({_SUFFIXES['']}), or end in .mcap ({_SUFFIXES['.mcap']}) or .bag ({_SUFFIXES['.bag']}), got {str(path)!r}"
        )
    if profile is None:
        return profile_named("noetic" if suffix == ".bag" else "humble")
    chosen = profile_named(profile)
    if (chosen.ros_version == 1) != (suffix == ".bag"):
        what = "a .bag file" if chosen.ros_version == 1 else "a rosbag2 folder (a path without a suffix) or an .mcap file"
        raise ConfigError(f"profile {chosen.name!r} writes {what}, but the path is {str(path)!r}")
    return chosen


def _messages(recording: Recording, profile: Profile) -> list[tuple[str, str, float, dict]]:
    """(topic, canonical type, stamp [s], rosbridge dict) of every message, in time order."""
    out: list[tuple[str, str, float, dict]] = []
    for odom in recording.odometry:
        out.append(("/odom", TOPIC_TYPES["/odom"], odom.stamp_s, odometry_message(odom, profile)))
        transform = {
            "header": header_message(odom.stamp_s, "odom", profile),
            "child_frame_id": "base_footprint",
            "transform": {"translation": {"x": float(odom.pose[0]), "y": float(odom.pose[1]), "z": 0.0}, "rotation": yaw_quaternion(float(odom.pose[2]))},
        }
        out.append(("/tf", TOPIC_TYPES["/tf"], odom.stamp_s, {"transforms": [transform]}))
    for t, v, w in recording.commands:
        out.append(("/cmd_vel", profile.cmd_vel_canonical, t, cmd_vel_message(v, w, profile, stamp_s=t)))
    for scan in recording.scans:
        out.append(("/scan", TOPIC_TYPES["/scan"], scan.stamp_s, scan_message(scan, profile)))
    for imu in recording.imu:
        out.append(("/imu", TOPIC_TYPES["/imu"], imu.stamp_s, imu_message(imu, profile)))
    for t, x, y, theta in recording.truth:
        truth = Odometry(t, np.array([x, y, theta]), 0.0, 0.0)
        out.append(("/sim/ground_truth", TOPIC_TYPES["/sim/ground_truth"], t, odometry_message(truth, profile, frame_id="world")))
    for event in recording.events:
        record = {"stamp_s": event.stamp_s, "kind": event.kind, **event.detail}
        out.append(("/sim/events", TOPIC_TYPES["/sim/events"], event.stamp_s, {"data": json.dumps(record, default=_plain)}))
    first = min((m[2] for m in out), default=0.0)
    out.append(("/turtlelab/run", TOPIC_TYPES["/turtlelab/run"], first, {"data": json.dumps(recording.meta, default=_plain)}))
    out.sort(key=lambda m: m[2])  # stable: at one stamp, the order above
    return out


def _plain(value):
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"{value!r} cannot be written to a bag")


def save_bag(run, path, *, profile: str | Profile | None = None) -> Path:
    """Write ``run`` (a Trace, a Recorder or a Recording) as a ROS bag at ``path``; returns the path.

    No suffix: a rosbag2 folder, ``metadata.yaml`` and ``<name>.mcap``, what ``ros2 bag``
    opens (profile "humble" by default, or "jazzy"); ``.mcap``: the MCAP file alone (the same
    profiles); ``.bag``: rosbag1 (profile "noetic"). An existing bag at ``path`` is replaced
    (a folder only when it is a rosbag2 bag: a folder of anything else is refused).
    """
    _rosbags("writing a ROS bag")
    from .ros.serialization import ros_type_name, serialize, typestore

    path = Path(path)
    chosen = _profile_for(path, profile)
    if isinstance(run, Recorder):
        recording = run.recording
    elif isinstance(run, Trace):
        recording = Recording.from_trace(run)
    elif isinstance(run, Recording):
        recording = run
    else:
        raise ConfigError(f"run must be a Trace, a Recorder or a Recording, got {type(run).__name__}")
    store = typestore(chosen)
    messages = _messages(recording, chosen)
    folder_bag = path.suffix == ""
    if path.is_dir() and not (folder_bag and _is_rosbag2_folder(path)):
        raise ConfigError(f"{str(path)!r} is a folder, not a rosbag2 bag; give a new name (a rosbag2 folder), or a file name ending in .mcap or .bag")
    if path.exists() and not path.is_dir() and folder_bag:
        raise ConfigError(f"{str(path)!r} is a file; a rosbag2 bag is a folder: give a new name")
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.is_dir():
        shutil.rmtree(path)
    path.unlink(missing_ok=True)

    def write_all(writer, add):
        connections = {}
        for topic, type_name, t_s, message in messages:
            if topic not in connections:
                connections[topic] = add(writer, topic, ros_type_name(type_name))
            writer.write(connections[topic], _ns(t_s), serialize(message, type_name, chosen))

    if chosen.ros_version == 1:
        from rosbags.rosbag1 import Writer as Rosbag1Writer

        writer = Rosbag1Writer(path)
        writer.set_compression(Rosbag1Writer.CompressionFormat.LZ4)  # lz4 chunks, as `rosbag record --lz4` writes them
        with writer:
            write_all(writer, lambda w, topic, msgtype: w.add_connection(topic, msgtype, typestore=store))
        return path
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.writer import CompressionFormat, CompressionMode

    def write_folder(folder: Path) -> None:
        # a rosbag2 folder: metadata.yaml and one .mcap, in the metadata version of the profile's ros2 bag
        writer = Writer(folder, version=_ROSBAG2_VERSION.get(chosen.name, Writer.VERSION_LATEST), storage_plugin=StoragePlugin.MCAP)
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)  # zstd chunks, as `ros2 bag record` writes them
        with writer:
            write_all(writer, lambda w, topic, msgtype: w.add_connection(topic, msgtype, typestore=store))

    # written aside and moved into place: a failure leaves no half bag behind
    with tempfile.TemporaryDirectory(dir=path.parent) as scratch:
        folder = Path(scratch) / (path.name if folder_bag else path.stem)
        write_folder(folder)
        if folder_bag:
            shutil.move(str(folder), path)
        else:
            (mcap_file,) = folder.glob("*.mcap")
            shutil.move(str(mcap_file), path)
    return path


def _is_rosbag2_folder(path: Path) -> bool:
    return (path / "metadata.yaml").is_file()


# ----- reading -------------------------------------------------------------------------------------------
def read_bag(path) -> Recording:
    """The readings of a bag written by :func:`save_bag`, by the virtual robot's recorder, or by any TurtleBot3.

    BagError naming the topic for a missing required topic (/odom, /cmd_vel), a topic of
    an unexpected or unknown type, or stamps that go back in time on a topic.
    """
    _rosbags("reading a ROS bag")
    from .ros.serialization import deserialize

    path = Path(path)
    if not path.exists():
        raise ConfigError(f"no bag at {str(path)!r}")
    if path.is_dir() and not _is_rosbag2_folder(path):
        raise ConfigError(f"{str(path)!r} is a folder without a metadata.yaml: not a rosbag2 bag")
    if path.suffix.lower() == ".bag":
        from rosbags.rosbag1 import Reader
    else:
        from rosbags.rosbag2 import Reader
    with Reader(path) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        missing = [t for t in REQUIRED_TOPICS if t not in types]
        if missing:
            raise BagError(f"{path.name}: no {missing[0]} topic ({' or '.join(TOPICS[missing[0]])}); a run needs {', '.join(REQUIRED_TOPICS)}; the bag has {sorted(types) or 'no topics'}")
        canonical = {}
        for topic, msgtype in types.items():
            if topic in TOPICS:
                short = profile_named("humble").canonical_type(msgtype)  # pkg/Type; rosbags spells ROS 1 types pkg/msg/Type too
                if short not in TOPICS[topic]:
                    raise BagError(f"{path.name}: topic {topic} has type {msgtype}; expected {' or '.join(TOPICS[topic])}")
                canonical[topic] = short
        is_ros1 = path.suffix.lower() == ".bag"
        profile = profile_named("noetic" if is_ros1 else "jazzy" if canonical["/cmd_vel"].endswith("TwistStamped") else "humble")
        recording = Recording()
        last_stamp: dict[str, float] = {}
        connections = [c for c in reader.connections if c.topic in canonical and c.topic != "/tf"]  # /tf repeats /odom
        for connection, bag_ns, raw in reader.messages(connections=connections):
            topic = connection.topic
            try:
                message = deserialize(raw, canonical[topic], profile)
                _take(recording, topic, message, bag_ns * 1e-9, profile)
            except (MessageError, ValueError, KeyError, TypeError) as error:
                raise BagError(f"{path.name}: a message on {topic} cannot be read: {error}") from None
            stamp = _stamp_of(topic, message, bag_ns)
            if stamp < last_stamp.get(topic, -math.inf):
                raise BagError(f"{path.name}: stamps on {topic} go back in time: {stamp:.9f} s after {last_stamp[topic]:.9f} s")
            last_stamp[topic] = stamp
    if not recording.odometry:
        raise BagError(f"{path.name}: the /odom topic holds no messages")
    return recording


def _stamp_of(topic: str, message: dict, bag_ns: int) -> float:
    """The header's stamp [s]; a message without a header (Twist, String) has its bag time."""
    header = message.get("header")
    return stamp_seconds(header["stamp"]) if isinstance(header, dict) else bag_ns * 1e-9


def _take(recording: Recording, topic: str, message: dict, bag_s: float, profile: Profile) -> None:
    if topic == "/odom":
        recording.odometry.append(odometry_from_message(message, stamp_seconds(message["header"]["stamp"])))
    elif topic == "/scan":
        recording.scans.append(scan_from_message(message, stamp_seconds(message["header"]["stamp"])))
    elif topic == "/imu":
        recording.imu.append(imu_from_message(message, stamp_seconds(message["header"]["stamp"])))
    elif topic == "/cmd_vel":  # a Twist has no stamp: its bag time
        t = stamp_seconds(message["header"]["stamp"]) if profile.cmd_vel_stamped else bag_s
        recording.commands.append((t, *cmd_vel_from_message(message, profile)))
    elif topic == "/sim/ground_truth":
        truth = odometry_from_message(message, stamp_seconds(message["header"]["stamp"]))
        recording.truth.append((truth.stamp_s, *map(float, truth.pose)))
    elif topic == "/sim/events":
        record = json.loads(message["data"])
        recording.events.append(Event(record.pop("stamp_s"), record.pop("kind"), record))
    elif topic == "/turtlelab/run":
        recording.meta = json.loads(message["data"])


class _Playback:
    """What an estimator's Observation asks of a robot, answered from a recording at one moment."""

    def __init__(self, recording: Recording):
        self.recording = recording
        self._scan_stamps = np.array([s.stamp_s for s in recording.scans])
        self._imu_stamps = np.array([i.stamp_s for i in recording.imu])
        self._truth = {_ns(row[0]): np.array(row[1:]) for row in recording.truth}
        self.t_s = -math.inf

    def scan(self) -> Scan:
        if not self.recording.scans:
            raise BagError("the bag has no /scan messages, and the estimator asked for a scan")
        k = max(int(np.searchsorted(self._scan_stamps, self.t_s + 1e-9)) - 1, 0)
        return self.recording.scans[k]

    def imu(self) -> Imu:
        if not self.recording.imu:
            raise BagError("the bag has no /imu messages, and the estimator asked for the IMU")
        k = max(int(np.searchsorted(self._imu_stamps, self.t_s + 1e-9)) - 1, 0)
        return self.recording.imu[k]

    def true_pose(self):
        pose = self._truth.get(_ns(self.t_s))
        return None if pose is None else pose.copy()


def load_bag(path, *, estimator=None) -> Trace:
    """The run in the bag at ``path`` (or a :class:`Recording` already read) as a :class:`Trace`: one row per /odom message.

    Each row: the odometry pose, the command sent last (zero before the first), the wheel
    speeds of that command, the ground truth at that stamp where the bag has it (NaN
    elsewhere). ``trace.scans`` holds every /scan with the odometry pose at its time (or,
    for a bag saved from a Trace, its kept scans as they were kept); ``trace.events`` the
    events. With ``estimator`` (an ``Ekf``, a ``ScanMatchingSlam``, any ``estimator(obs,
    sent)`` of :func:`turtlelab.run`), the run is replayed through it offline and its
    estimate fills ``trace.estimate``; the rows then start at the first scan.
    """
    recording = path if isinstance(path, Recording) else read_bag(path)
    meta = recording.meta
    limits = meta.get("limits")
    limits = Limits(**limits) if limits else None
    trace = Trace(limits=limits, start_W=meta.get("start_W"), goal_W=meta.get("goal_W"))
    trace.world_name = meta.get("world")
    half_track_m = (limits or Limits()).half_track_m
    commands = np.array(recording.commands, dtype=float).reshape(-1, 3)
    playback = _Playback(recording)
    first_scan_s = recording.scans[0].stamp_s if recording.scans else -math.inf
    rows = [o for o in recording.odometry if estimator is None or o.stamp_s >= first_scan_s - 1e-9]
    nan3 = (math.nan, math.nan, math.nan)
    for odom in rows:
        k = int(np.searchsorted(commands[:, 0], odom.stamp_s + 1e-9)) - 1
        sent = (float(commands[k, 1]), float(commands[k, 2])) if k >= 0 else (0.0, 0.0)
        playback.t_s = odom.stamp_s
        truth = playback.true_pose()
        estimate = nan3
        if estimator is not None:
            estimate = estimator(Observation(playback, trace, odom.stamp_s, odom), sent)
        trace.record(odom.stamp_s, sent, sent, unicycle_to_wheels(*sent, half_track_m), odom.pose, nan3 if truth is None else truth, estimate)
    trace.events = list(recording.events)
    trace.scans = _kept_scans(recording, trace)
    if trace.start_W is None and len(trace):
        trace.start_W = trace.truth[0] if np.all(np.isfinite(trace.truth[0])) else trace.odometry[0]
    return trace


def _kept_scans(recording: Recording, trace: Trace) -> list[KeptScan]:
    kept_meta = {k["stamp_ns"]: k for k in recording.meta.get("kept_scans", [])}
    kept = []
    for scan in recording.scans:
        saved = kept_meta.get(_ns(scan.stamp_s))
        if saved is not None:
            truth = saved["true_pose"]
            kept.append(KeptScan(saved["label"], scan, np.array(saved["odometry_pose"]), None if truth is None else np.array(truth)))
            continue
        if not len(trace):
            continue
        k = max(int(np.searchsorted(trace.t_s, scan.stamp_s + 1e-9)) - 1, 0)
        truth = trace.truth[k]
        kept.append(KeptScan("", scan, trace.odometry[k].copy(), truth.copy() if np.all(np.isfinite(truth)) else None))
    return kept
