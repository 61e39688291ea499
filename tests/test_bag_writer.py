"""The recorder's bag is what rosbag2 Jazzy writes, and every reader opens it.

rosbag2 Jazzy (``ros2 bag record -s mcap``) writes metadata version 9 with
``ros_distro: jazzy``, QoS policies by name, infinite durations as
``RMW_DURATION_INFINITE`` (``{sec: 9223372036, nsec: 854775807}``, not Foxy's
``{sec: 2147483647, nsec: 4294967295}``) and each topic's RIHS01
``type_description_hash``; in the MCAP file, ``topic_type_hash`` next to
``offered_qos_profiles`` in every channel's metadata and a ``rosbag2`` metadata
record with ``ROS_DISTRO``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
from rclpy.duration import Duration
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String, UInt64

from eh_msgs_util import qos
from eh_msgs_util.bag_writer import INFINITE_DURATION, BagWriter, offered_qos, type_description_hash

TOPICS = {
    "/rig/bench/state": ("sensor_msgs/msg/JointState", qos.SIGNAL_QOS),
    "/rig/bench/run_status": ("std_msgs/msg/String", qos.LATCHED_QOS),
    "/rig/bench/recorder_progress": ("std_msgs/msg/UInt64", qos.SIGNAL_QOS),
    "/clock": ("rosgraph_msgs/msg/Clock", qos.CLOCK_QOS),
    "/diagnostics": ("diagnostic_msgs/msg/DiagnosticArray", qos.DIAGNOSTICS_QOS),
}
TICKS = 10000  # more than one 1 MiB chunk


def _write_bag(path: Path) -> Path:
    bag = BagWriter(path)
    for topic, (msgtype, profile) in TOPICS.items():
        bag.add_topic(topic, msgtype, profile)
    for tick in range(TICKS):
        t_ns = 1_000_000 * tick
        state = JointState(name=["tick", "x_m", "p1_pa"], position=[float(tick), 1e-3 * tick, 2.0e6])
        state.header.stamp.sec, state.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
        bag.write("/rig/bench/state", t_ns, serialize_message(state))
        if tick % 10 == 0:
            clock = Clock()
            clock.clock.sec, clock.clock.nanosec = divmod(t_ns, 1_000_000_000)
            bag.write("/clock", t_ns, serialize_message(clock))
        if tick % 50 == 0:
            bag.write("/rig/bench/recorder_progress", t_ns, serialize_message(UInt64(data=tick)))
    bag.write("/diagnostics", 5, serialize_message(DiagnosticArray(status=[DiagnosticStatus(name="plant")])))
    bag.write("/rig/bench/run_status", TICKS * 1_000_000, serialize_message(String(data='{"state": "finished"}')))
    bag.set_custom_data("eh_bench.recorder", json.dumps({"complete": True}))
    bag.close()
    return path


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    return _write_bag(tmp_path_factory.mktemp("bags") / "run")


def _metadata(bag: Path) -> dict:
    return yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]


def test_metadata_is_rosbag2_jazzy_version_9(bag: Path):
    info = _metadata(bag)
    # rosbag2 Jazzy's key order (rosbag2_storage yaml.hpp).
    assert list(info) == ["version", "storage_identifier", "duration", "starting_time", "message_count",
                          "topics_with_message_count", "compression_format", "compression_mode",
                          "relative_file_paths", "files", "custom_data", "ros_distro"]
    assert info["version"] == 9 and info["ros_distro"] == "jazzy" and info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == ["run_0.mcap"] and (bag / "run_0.mcap").is_file()
    assert info["compression_format"] == info["compression_mode"] == ""  # zstd chunks are MCAP's own
    count = TICKS + TICKS // 10 + TICKS // 50 + 2
    assert info["message_count"] == info["files"][0]["message_count"] == count
    assert info["starting_time"] == {"nanoseconds_since_epoch": 0}
    assert info["duration"] == {"nanoseconds": TICKS * 1_000_000}
    assert info["custom_data"] == {"eh_bench.recorder": '{"complete": true}'}
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert set(topics) == set(TOPICS)
    assert topics["/rig/bench/state"]["message_count"] == TICKS
    for name, entry in topics.items():
        metadata = entry["topic_metadata"]
        assert list(metadata) == ["name", "type", "serialization_format", "offered_qos_profiles",
                                  "type_description_hash"]
        assert metadata["type"] == TOPICS[name][0] and metadata["serialization_format"] == "cdr"
        assert metadata["type_description_hash"].startswith("RIHS01_")
        assert len(metadata["type_description_hash"]) == len("RIHS01_") + 64


def test_qos_profiles_as_jazzy_writes_them(bag: Path):
    text = (bag / "metadata.yaml").read_text()
    assert "2147483647" not in text and "4294967295" not in text  # Foxy's Fast DDS infinity
    topics = {t["topic_metadata"]["name"]: t["topic_metadata"] for t in _metadata(bag)["topics_with_message_count"]}
    [state] = topics["/rig/bench/state"]["offered_qos_profiles"]
    assert state == {
        "history": "keep_last", "depth": qos.SIGNAL_HISTORY_DEPTH, "reliability": "reliable",
        "durability": "volatile", "deadline": INFINITE_DURATION, "lifespan": INFINITE_DURATION,
        "liveliness": "automatic", "liveliness_lease_duration": INFINITE_DURATION,
        "avoid_ros_namespace_conventions": False,
    }
    assert INFINITE_DURATION == {"sec": 9223372036, "nsec": 854775807}
    [latched] = topics["/rig/bench/run_status"]["offered_qos_profiles"]
    assert (latched["durability"], latched["depth"]) == ("transient_local", 1)
    finite = QoSProfile(depth=3, reliability=ReliabilityPolicy.BEST_EFFORT, deadline=Duration(seconds=1.25))
    described = offered_qos(finite)
    assert described["deadline"] == {"sec": 1, "nsec": 250_000_000}
    assert described["reliability"] == "best_effort" and described["lifespan"] == INFINITE_DURATION


def test_type_hashes_are_the_installed_packages_own(bag: Path):
    typestore = get_typestore(Stores.ROS2_JAZZY)
    for entry in _metadata(bag)["topics_with_message_count"]:
        metadata = entry["topic_metadata"]
        package, _, name = metadata["type"].split("/")
        description = Path(sys.prefix) / "share" / package / "msg" / f"{name}.json"
        if description.is_file():  # the ROS wheels' type description file
            hashes = json.loads(description.read_text())["type_hashes"]
            assert metadata["type_description_hash"] == hashes[0]["hash_string"]
        assert metadata["type_description_hash"] == type_description_hash(metadata["type"])
        # The same hash rosbags computes from its Jazzy type store.
        assert metadata["type_description_hash"] == typestore.hash_rihs01(metadata["type"])
    with pytest.raises(LookupError, match="no_such_msgs/msg/Nothing"):
        type_description_hash("no_such_msgs/msg/Nothing")


def test_mcap_channels_and_metadata_record(bag: Path):
    with (bag / "run_0.mcap").open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        channels = {c.topic: c for c in summary.channels.values()}
        assert set(channels) == set(TOPICS)
        topics = {t["topic_metadata"]["name"]: t["topic_metadata"] for t in _metadata(bag)["topics_with_message_count"]}
        for topic, channel in channels.items():
            assert set(channel.metadata) == {"offered_qos_profiles", "topic_type_hash"}
            assert channel.metadata["topic_type_hash"] == topics[topic]["type_description_hash"]
            assert yaml.safe_load(channel.metadata["offered_qos_profiles"]) == topics[topic]["offered_qos_profiles"]
            schema = summary.schemas[channel.schema_id]
            assert (schema.name, schema.encoding, channel.message_encoding) == (TOPICS[topic][0], "ros2msg", "cdr")
        assert len(summary.chunk_indexes) > 1
        assert [(m.name, m.metadata) for m in reader.iter_metadata()] == [("rosbag2", {"ROS_DISTRO": "jazzy"})]
        ticks = [int(msg.position[0]) for _, _, _, msg in reader.iter_decoded_messages(topics=["/rig/bench/state"])]
    assert ticks == list(range(TICKS))


def test_rosbags_reads_it(bag: Path):
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        assert reader.ros_distro == "jazzy"
        assert reader.message_count == _metadata(bag)["message_count"]
        connections = {c.topic: c for c in reader.connections}
        assert connections["/rig/bench/state"].digest == type_description_hash("sensor_msgs/msg/JointState")
        [profile] = connections["/rig/bench/state"].ext.offered_qos_profiles
        assert (profile.deadline.sec, profile.deadline.nsec) == (9223372036, 854775807)
        ticks = [deserialize_message(raw, JointState).position[0]
                 for _, _, raw in reader.messages(connections=[connections["/rig/bench/state"]])]
        assert ticks == list(range(TICKS))
        [(_, _, raw)] = list(reader.messages(connections=[connections["/rig/bench/run_status"]]))
        assert typestore.deserialize_cdr(raw, "std_msgs/msg/String").data == '{"state": "finished"}'


def test_an_existing_directory_is_refused(tmp_path: Path):
    (tmp_path / "taken").mkdir()
    with pytest.raises(FileExistsError, match="already exists"):
        BagWriter(tmp_path / "taken")


def test_a_write_the_file_system_refuses_stops_the_bag_and_keeps_what_it_holds(mount):
    """A full disk: the refused write and every later one are dropped and counted, closing raises nothing
    and writes no metadata.yaml (its counts would name messages the file does not hold), and the MCAP
    reads to its last whole chunk, a prefix of what was written."""
    import errno

    import numpy as np

    path = mount("size=3m") / "bag"
    bag = BagWriter(path)
    bag.add_topic("/rig/bench/state", *TOPICS["/rig/bench/state"])
    noise = np.random.default_rng(1).standard_normal((20_000, 60))  # incompressible: chunks as large as written
    tick = 0
    while bag.failure is None:
        assert tick < noise.shape[0], "the file system took every write"
        state = JointState(name=["tick"], position=[float(tick), *noise[tick]])
        bag.write("/rig/bench/state", 1_000_000 * tick, serialize_message(state))
        tick += 1
    assert bag.failure.errno == errno.ENOSPC
    bag.write("/rig/bench/state", 1_000_000 * tick, b"later")
    assert bag.dropped == 2 and bag.counts["/rig/bench/state"] == tick - 1
    bag.close()
    bag.close()  # once is enough
    assert not (path / "metadata.yaml").exists()
    read = []
    with open(path / bag.file_name, "rb") as f:
        try:
            for record in StreamReader(f).records:
                if isinstance(record, Message):
                    read.append(deserialize_message(record.data, JointState).position[0])
        except EndOfFile:  # in the refused chunk
            pass
    assert read and read == [float(k) for k in range(len(read))], read[:3]
    assert len(read) < tick - 1
