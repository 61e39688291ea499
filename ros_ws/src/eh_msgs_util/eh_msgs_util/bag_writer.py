# Copyright 2026 eh-bench maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""A rosbag2 bag (MCAP storage, zstd-compressed chunks) written as rosbag2 Jazzy writes it.

The bag is a directory holding ``<name>_0.mcap`` and, once closed, rosbag2's
``metadata.yaml`` (version 9); ``ros2 bag``, ``rosbags`` and any MCAP reader
read it, and the ``.mcap`` alone is readable to its last complete 1 MiB chunk
even if the writer was killed.

What rosbag2 Jazzy (``ros2 bag record -s mcap``) writes, and so this writer:

* MCAP profile ``ros2``; one schema per message type (encoding ``ros2msg``, the
  message definition with its dependencies); one channel per topic (encoding
  ``cdr``) whose metadata holds ``offered_qos_profiles`` (YAML) and
  ``topic_type_hash`` (the type's RIHS01 hash: ``ros2 bag reindex`` takes it
  from there when ``metadata.yaml`` is missing);
* a ``rosbag2`` metadata record with ``ROS_DISTRO: jazzy``;
* the CRC-32 of every chunk's records and of the data section, as
  rosbag2's MCAP storage writes them;
* ``metadata.yaml``: ``ros_distro: jazzy``, each topic's
  ``type_description_hash``, QoS policies by name, and infinite durations as
  ``RMW_DURATION_INFINITE``, ``{sec: 9223372036, nsec: 854775807}``.

The hashes are the installed message packages' own, from the type description
files (``share/<package>/msg/<Type>.json``) the ROS 2 message packages install.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

import yaml
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.typesys import Stores, get_typestore

ROS_DISTRO = "jazzy"
METADATA_VERSION = 9
#: RMW_DURATION_INFINITE of rmw (Jazzy), as rosbag2 writes the durations of a default QoS.
INFINITE_DURATION = {"sec": 9223372036, "nsec": 854775807}
CHUNK_SIZE = 1 << 20


def _policy(value) -> str:
    """A QoS policy by name, as rmw's ``rmw_qos_*_policy_to_str`` spells it (``keep_last``, ``reliable``)."""
    return value.name.lower()


def _duration(value) -> dict[str, int]:
    """An rclpy Duration (or None) as rosbag2 writes it; the default (0) means infinite there."""
    nanoseconds = int(getattr(value, "nanoseconds", 0) or 0)
    if nanoseconds <= 0 or nanoseconds >= 9223372036854775807:
        return dict(INFINITE_DURATION)
    return {"sec": nanoseconds // 1_000_000_000, "nsec": nanoseconds % 1_000_000_000}


def offered_qos(profile) -> dict[str, Any]:
    """rosbag2's (metadata version 9) description of an rclpy QoS profile, kept so playback offers it again."""
    return {
        "history": _policy(profile.history),
        "depth": int(profile.depth),
        "reliability": _policy(profile.reliability),
        "durability": _policy(profile.durability),
        "deadline": _duration(profile.deadline),
        "lifespan": _duration(profile.lifespan),
        # What the middleware reports for the system default, and so rosbag2 records.
        "liveliness": "automatic" if profile.liveliness.value == 0 else _policy(profile.liveliness),
        "liveliness_lease_duration": _duration(profile.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": bool(profile.avoid_ros_namespace_conventions),
    }


def _share_directories(package: str) -> list[Path]:
    out = []
    try:
        from ament_index_python.packages import get_package_share_directory

        out.append(Path(get_package_share_directory(package)))
    except Exception:  # no AMENT_PREFIX_PATH (a venv of the ROS wheels), or not in the index
        pass
    out.append(Path(sys.prefix) / "share" / package)
    return out


def type_description_hash(msgtype: str) -> str:
    """The RIHS01 hash of ``pkg/msg/Type`` from the installed package's type description file.

    rosidl writes ``share/<pkg>/msg/<Type>.json`` next to the ``.msg`` file; its
    first ``type_hashes`` entry is the type's own hash, the one the type support
    reports to the middleware and ``ros2 topic info -v`` shows.
    """
    package, kind, name = msgtype.split("/")
    for share in _share_directories(package):
        path = share / kind / f"{name}.json"
        if path.is_file():
            hashes = json.loads(path.read_text(encoding="utf-8"))["type_hashes"]
            [own] = [h["hash_string"] for h in hashes if h["type_name"] == msgtype]
            return own
    searched = ", ".join(str(share) for share in _share_directories(package))
    raise LookupError(f"no type description of {msgtype} installed (looked in {searched})")


class BagWriter:
    """Write serialized messages of a few topics into a new rosbag2 bag directory."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise FileExistsError(f"bag directory {self.path} already exists; choose a new one")
        self.path.mkdir(parents=True)
        self.file_name = f"{self.path.name}_0.mcap"
        self._file = (self.path / self.file_name).open("xb")
        # CRCs of every chunk and of the data section, so that a reader can tell a
        # damaged file from a good one (eh_bench's analysis checks them).
        self._mcap = McapWriter(self._file, chunk_size=CHUNK_SIZE, compression=CompressionType.ZSTD,
                                enable_crcs=True, enable_data_crcs=True)
        self._mcap.start(profile="ros2", library="eh_msgs_util bag_writer (rosbag2 Jazzy layout)")
        self._typestore = get_typestore(Stores.ROS2_JAZZY)
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._topics: list[dict[str, Any]] = []
        self._custom_data: dict[str, str] = {}
        self.counts: dict[str, int] = {}
        self._first_ns: int | None = None
        self._last_ns = 0
        self._closed = False
        #: The first write the file system refused (a full disk): from then on nothing more is written.
        self.failure: OSError | None = None
        #: Messages not written because of :attr:`failure`.
        self.dropped = 0

    def add_topic(self, topic: str, msgtype: str, qos_profile) -> None:
        if topic in self._channels:
            raise ValueError(f"topic {topic} was added already")
        if msgtype not in self._schemas:
            definition, _ = self._typestore.generate_msgdef(msgtype, ros_version=2)
            self._schemas[msgtype] = self._mcap.register_schema(msgtype, "ros2msg", definition.encode())
        type_hash = type_description_hash(msgtype)
        profiles = [offered_qos(qos_profile)]
        self._channels[topic] = self._mcap.register_channel(
            topic, "cdr", self._schemas[msgtype],
            {
                "offered_qos_profiles": yaml.safe_dump(profiles, sort_keys=False).strip(),
                "topic_type_hash": type_hash,
            },
        )
        self._topics.append({
            "name": topic,
            "type": msgtype,
            "serialization_format": "cdr",
            "offered_qos_profiles": profiles,
            "type_description_hash": type_hash,
        })
        self.counts[topic] = 0

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
        """Add a message; once the file system has refused one (:attr:`failure`), count it dropped instead.

        A chunk the file system refused is half written, and the MCAP stream after it
        would be unreadable: the bag stays as it was, readable to its last complete chunk.
        """
        if self.failure is not None:
            self.dropped += 1
            return
        try:
            self._mcap.add_message(self._channels[topic], timestamp_ns, data, timestamp_ns)
        except OSError as exc:
            self.failure = exc
            self.dropped += 1
            return
        self.counts[topic] += 1
        if self._first_ns is None or timestamp_ns < self._first_ns:
            self._first_ns = timestamp_ns
        if timestamp_ns > self._last_ns:
            self._last_ns = timestamp_ns

    def set_custom_data(self, key: str, value: str) -> None:
        self._custom_data[str(key)] = str(value)

    def metadata(self) -> dict[str, Any]:
        """The ``metadata.yaml`` document, in rosbag2 Jazzy's order of keys."""
        start = self._first_ns or 0
        duration = max(0, self._last_ns - start) if self._first_ns is not None else 0
        count = sum(self.counts.values())
        return {
            "rosbag2_bagfile_information": {
                "version": METADATA_VERSION,
                "storage_identifier": "mcap",
                "duration": {"nanoseconds": duration},
                "starting_time": {"nanoseconds_since_epoch": start},
                "message_count": count,
                "topics_with_message_count": [
                    {"topic_metadata": topic, "message_count": self.counts[topic["name"]]} for topic in self._topics
                ],
                "compression_format": "",
                "compression_mode": "",
                "relative_file_paths": [self.file_name],
                "files": [{
                    "path": self.file_name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": count,
                }],
                "custom_data": dict(self._custom_data) or None,
                "ros_distro": ROS_DISTRO,
            }
        }

    def close(self) -> None:
        """Finish the MCAP and write ``metadata.yaml``; after a :attr:`failure`, only let go of the file.

        A bag whose writes failed keeps no ``metadata.yaml``: its counts would name
        messages that are not in the file. Readers read the MCAP alone, to its last
        complete chunk (a killed recorder's bag is the same).
        """
        if self._closed:
            return
        self._closed = True
        if self.failure is not None:
            try:
                self._file.close()
            except OSError:  # the buffered rest of the refused chunk: refused again
                pass
            return
        self._mcap.add_metadata("rosbag2", {"ROS_DISTRO": ROS_DISTRO})
        self._mcap.finish()
        self._file.close()
        temporary = self.path / "metadata.yaml.tmp"
        temporary.write_text(yaml.safe_dump(self.metadata(), sort_keys=False), encoding="utf-8")
        os.replace(temporary, self.path / "metadata.yaml")
