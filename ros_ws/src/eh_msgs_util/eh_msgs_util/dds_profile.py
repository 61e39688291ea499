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

"""The Fast DDS profile every bench node starts with, unless the user has one.

With Fast DDS's defaults, lockstep runs of 10 s on a loaded 2-core machine
lost 2–6 s in single stalls of 0.5–3 s, in which the recorder received nothing
and the plant waited for it (interleaved runs, docs/ARCHITECTURE.md § Time).
Two defaults fit that:

* A participant receives all its shared-memory traffic through one port queue
  of 512 messages. The recorder takes five to six messages per tick, so when the
  machine takes its CPU away for a few tens of milliseconds the queue can
  overflow and messages are dropped at the transport.
* A reliable writer repairs such a loss when it next sends a heartbeat, every
  3 s by default. Meanwhile the reader delivers nothing after the gap; in
  lockstep the recorder's progress stops, and the plant waits for it.

Raising either made such stalls rare; with both, none occurred in the runs
measured.

The profile keeps the default transports (shared memory and UDPv4; which hosts
are reached is still set by ``ROS_AUTOMATIC_DISCOVERY_RANGE``), gives the
shared-memory port a queue of 8192 messages and a 4 MiB segment, and makes
reliable writers send a heartbeat every 100 ms, so a loss costs at most that.

It is applied by setting ``FASTRTPS_DEFAULT_PROFILES_FILE`` before
``rclpy.init``, only for Fast DDS (the ROS 2 default) and only if neither that
variable nor ``FASTDDS_DEFAULT_PROFILES_FILE`` is set already.
``EH_BENCH_DDS_PROFILE=0`` leaves Fast DDS at its defaults.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from .environment import private_directory

SWITCH_VARIABLE = "EH_BENCH_DDS_PROFILE"
PROFILE_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
FAST_DDS_IMPLEMENTATIONS = ("rmw_fastrtps_cpp", "rmw_fastrtps_dynamic_cpp")

SHM_PORT_QUEUE_CAPACITY = 8192
SHM_SEGMENT_SIZE_BYTES = 4 * 1024 * 1024
HEARTBEAT_PERIOD_NS = 100_000_000

PROFILE_XML = f"""<?xml version="1.0" encoding="UTF-8" ?>
<!-- Written by eh_msgs_util.dds_profile: the bench nodes' Fast DDS settings. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>eh_bench_shm</transport_id>
        <type>SHM</type>
        <segment_size>{SHM_SEGMENT_SIZE_BYTES}</segment_size>
        <port_queue_capacity>{SHM_PORT_QUEUE_CAPACITY}</port_queue_capacity>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>eh_bench_udpv4</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="eh_bench_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>eh_bench_shm</transport_id>
          <transport_id>eh_bench_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
    <data_writer profile_name="eh_bench_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>{HEARTBEAT_PERIOD_NS}</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
"""


def profile_path() -> Path:
    """Where the profile is written: this user's private directory, named by its content.

    Not the shared temporary directory: there another local user could create the
    file first, and so block the nodes or hand them a profile of theirs.
    """
    digest = hashlib.sha256(PROFILE_XML.encode()).hexdigest()[:12]
    return private_directory() / f"eh_bench_fastdds_{digest}.xml"


def write_profile() -> Path:
    path = profile_path()
    if not path.exists() or path.read_text() != PROFILE_XML:
        partial = path.with_name(f"{path.name}.{os.getpid()}.partial")
        partial.write_text(PROFILE_XML)
        os.replace(partial, path)  # atomic: nodes starting together never read half a file
    return path


def uses_fast_dds() -> bool:
    """Whether this process's middleware is Fast DDS (the ROS 2 default)."""
    return (os.environ.get("RMW_IMPLEMENTATION") or "rmw_fastrtps_cpp") in FAST_DDS_IMPLEMENTATIONS


def use_bench_profile() -> Path | None:
    """Point Fast DDS at the bench profile (before ``rclpy.init``).

    Returns the path, or None if the profile does not apply (another middleware, the
    user's own profile, switched off).
    """
    if os.environ.get(SWITCH_VARIABLE, "1").strip() == "0" or not uses_fast_dds():
        return None
    if any(os.environ.get(name) for name in PROFILE_VARIABLES):
        return None
    path = write_profile()
    os.environ[PROFILE_VARIABLES[0]] = str(path)
    return path
