"""Bag write and read throughput (messages/s) for a 10-minute run, against rosbags' own floor.

    python benchmarks/bench_bag.py [--rounds 3] [--minutes 10]

The run: the shipped lap of lab 04's square course (``data/runs/square_lap.mcap``: /odom,
/cmd_vel, /imu at 10 Hz, /scan at 5 Hz, ground truth), repeated end to end with its stamps
shifted until it lasts ``--minutes``. Cases, each on the same run:

- write .mcap / write .bag: ``save_bag`` (rosbridge dicts built, serialised by the
  typestore, written by rosbags: rosbag2 MCAP with zstd chunks, rosbag1 with lz4 chunks);
- read .mcap / read .bag: ``read_bag`` (every message deserialised into readings);
- the peers, rosbags alone on the same files: writing bytes already serialised, and
  reading every message and deserialising it into the typestore's objects (no readings).
  The ratio to them is what turtlelab's conversion costs on top of the library.
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import shutil
import tempfile
from pathlib import Path

import timing
from turtlelab import data_path
from turtlelab.bag import Recording, _messages, read_bag, save_bag
from turtlelab.contract import Event
from turtlelab.readings import Imu, Odometry
from turtlelab.ros.profiles import profile_named
from turtlelab.ros.serialization import ros_type_name, serialize, typestore


def shifted(recording: Recording, dt_s: float) -> Recording:
    """``recording`` with every stamp moved by ``dt_s``."""
    return Recording(
        odometry=[Odometry(o.stamp_s + dt_s, o.pose, o.v_mps, o.w_radps) for o in recording.odometry],
        scans=[dataclasses.replace(s, stamp_s=s.stamp_s + dt_s) for s in recording.scans],
        imu=[Imu(i.stamp_s + dt_s, i.yaw_rad, i.yaw_rate_radps) for i in recording.imu],
        commands=[(t + dt_s, v, w) for t, v, w in recording.commands],
        truth=[(t + dt_s, *pose) for t, *pose in recording.truth],
        events=[Event(e.stamp_s + dt_s, e.kind, e.detail) for e in recording.events],
    )


def long_run(minutes: float) -> Recording:
    lap = read_bag(data_path("runs", "square_lap.mcap"))
    lap_s = lap.odometry[-1].stamp_s - lap.odometry[0].stamp_s + 0.1
    run = Recording(meta=lap.meta)
    k = 0
    while k * lap_s < 60.0 * minutes:
        part = shifted(lap, k * lap_s)
        for name in ("odometry", "scans", "imu", "commands", "truth", "events"):
            getattr(run, name).extend(getattr(part, name))
        k += 1
    return run


def rosbags_write(messages, path: Path, profile) -> None:
    """The floor: rosbags writing bytes serialised beforehand."""
    store = typestore(profile)
    if profile.ros_version == 1:
        from rosbags.rosbag1 import Writer as Rosbag1Writer

        writer = Rosbag1Writer(path)
        writer.set_compression(Rosbag1Writer.CompressionFormat.LZ4)
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.rosbag2.writer import CompressionFormat, CompressionMode

        writer = Writer(path, version=Writer.VERSION_LATEST, storage_plugin=StoragePlugin.MCAP)
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    with writer:
        connections = {}
        for topic, msgtype, t_ns, data in messages:
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, msgtype, typestore=store)
            writer.write(connections[topic], t_ns, data)


def rosbags_read(path: Path) -> int:
    """The floor: rosbags reading every message into the typestore's objects."""
    from rosbags.highlevel import AnyReader

    n = 0
    with AnyReader([path]) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            n += 1
    return n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--minutes", type=float, default=10.0)
    args = parser.parse_args()
    run = long_run(args.minutes)
    folder = Path(tempfile.mkdtemp())
    paths = {"mcap": folder / "run.mcap", "bag": folder / "run.bag"}
    profiles = {"mcap": profile_named("humble"), "bag": profile_named("noetic")}
    counts, serialised = {}, {}
    for kind, profile in profiles.items():
        messages = _messages(run, profile)
        counts[kind] = len(messages)
        serialised[kind] = [(t, ros_type_name(c), round(s * 1e9), serialize(m, c, profile)) for t, c, s, m in messages]
    writes = {f"write .{k}": (lambda k=k: save_bag(run, paths[k])) for k in paths}
    floor_writes = {}
    for k in paths:
        def floor(k=k):
            fresh = Path(tempfile.mkdtemp(dir=folder))  # rosbags never overwrites
            rosbags_write(serialised[k], fresh / "run.bag" if k == "bag" else fresh / "run", profiles[k])
        floor_writes[f"rosbags writes .{k} (bytes ready)"] = floor
    write_samples = timing.interleaved({**writes, **floor_writes}, rounds=args.rounds, warmup=1)
    reads = {f"read .{k}": (lambda k=k: read_bag(paths[k])) for k in paths}
    floor_reads = {f"rosbags reads .{k} (objects)": (lambda k=k: rosbags_read(paths[k])) for k in paths}
    read_samples = timing.interleaved({**reads, **floor_reads}, rounds=args.rounds, warmup=1)

    recording = read_bag(paths["mcap"])
    assert len(recording.odometry) == len(run.odometry) and len(recording.scans) == len(run.scans)
    assert rosbags_read(paths["bag"]) == counts["bag"]
    duration_s = run.odometry[-1].stamp_s - run.odometry[0].stamp_s
    print(f"{platform.python_version()} on {platform.machine()}: a {duration_s / 60:.1f}-minute run, {counts['mcap']} messages "
          f"({len(run.odometry)} /odom and /tf, {len(run.commands)} /cmd_vel, {len(run.imu)} /imu, {len(run.scans)} /scan, "
          f"{len(run.truth)} ground truth)")
    print(f"bag sizes: .mcap {paths['mcap'].stat().st_size / 1e6:.2f} MB (zstd chunks), .bag {paths['bag'].stat().st_size / 1e6:.2f} MB (lz4 chunks)")
    for samples, peer_of in ((write_samples, "rosbags writes .{} (bytes ready)"), (read_samples, "rosbags reads .{} (objects)")):
        for name, values in samples.items():
            kind = name.rsplit(".", 1)[1].split(" ")[0]
            rate = counts[kind] / timing.median(values)
            line = f"{name:<36} {timing.median(values):7.2f} s  {rate:9.0f} messages/s"
            peer = peer_of.format(kind)
            if name != peer:
                line += f"   {timing.median(values) / timing.median(samples[peer]):4.1f}x the time of rosbags alone"
            print(line)
    shutil.rmtree(folder)


if __name__ == "__main__":
    main()
