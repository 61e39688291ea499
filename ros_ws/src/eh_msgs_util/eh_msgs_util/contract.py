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

"""Bench signals to and from ``sensor_msgs/JointState`` and ``std_msgs/String``.

Every per-tick message is a JointState used as a named vector: ``name[0]`` is
``"tick"`` and ``position[0]`` the plant tick the message belongs to (the state's
own tick, or the tick a command answers); the remaining names are the signals,
each with its unit in the name, and ``position`` holds their values. ``velocity``
and ``effort`` stay empty. The stamp is the plant time of that tick, so a bag is
self-describing and every standard ROS tool can plot it by name.

Run descriptions (plant, controller, run) are JSON objects in ``std_msgs/String``
on latched topics.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from collections.abc import Mapping, Sequence
from typing import Any

from sensor_msgs.msg import JointState
from std_msgs.msg import String

from . import bounded_json
from .timebase import ns_to_stamp, stamp_to_ns

TICK_NAME = "tick"

REFERENCE_SIGNALS = ("xd_m", "xd_dot_m_s", "xd_ddot_m_s2", "xd_dddot_m_s3")

#: What the plant measured about its own loop at each tick (bench/timing):
#: wall_time_s       monotonic time the state was published, from the run's start
#: wake_error_s      real time: how late the loop woke after the tick's deadline
#: execution_time_s  from wake-up (or command arrival) to the state published
#: applied_command_tick  the tick answered by the command applied over the last
#:                   period; on time it is tick - 1, anything older was late
#: command_latency_s that command's arrival minus the publication of the state it
#:                   answers: the state -> command round trip seen by the plant
#: applied_command   the command the actuator got over the last period (after the
#:                   guard and the watchdog), in the bench's command unit
#: command_source    where that command came from: one of the SOURCE_* codes
#: overrun           real time: whether the loop missed this tick's deadline by a whole
#:                   period or more, one of the OVERRUN_* codes. A skipped tick has no
#:                   state, truth or /clock, and NaN wall and execution times
TIMING_SIGNALS = (
    "wall_time_s",
    "wake_error_s",
    "execution_time_s",
    "applied_command_tick",
    "command_latency_s",
    "applied_command",
    "command_source",
    "overrun",
)
OVERRUN_NONE = 0  # on schedule (woke less than a period after the deadline)
OVERRUN_CAUGHT_UP = 1  # missed, then sampled and published late (overrun_policy catch_up)
OVERRUN_SKIPPED = 2  # missed: the physics stepped through it, no sample (overrun_policy skip)
OVERRUNS = {OVERRUN_NONE: "on schedule", OVERRUN_CAUGHT_UP: "missed, caught up", OVERRUN_SKIPPED: "missed, skipped"}
SOURCE_CONTROLLER = 0  # the controller's command as sent
SOURCE_CLAMPED = 1  # beyond the actuator's limits: clamped
SOURCE_REPLACED = 2  # not finite, or out of range under the ``safe`` policy: the safe command
SOURCE_WATCHDOG = 3  # no command within the watchdog timeout: the safe command
SOURCE_NONE_YET = 4  # before the first command: the safe command
COMMAND_SOURCES = {
    SOURCE_CONTROLLER: "controller",
    SOURCE_CLAMPED: "clamped",
    SOURCE_REPLACED: "replaced by the safe command",
    SOURCE_WATCHDOG: "watchdog",
    SOURCE_NONE_YET: "no command yet",
}


class ContractError(ValueError):
    """A message does not match the bench's message contract."""


@dataclass(frozen=True)
class Sample:
    tick: int
    stamp_ns: int
    values: tuple[float, ...]


@dataclass(frozen=True)
class SignalLayout:
    """The names a per-tick message of one kind must carry, in order."""

    kind: str
    signals: tuple[str, ...]

    def __post_init__(self) -> None:
        if TICK_NAME in self.signals:
            raise ValueError(f"{self.kind}: signal name {TICK_NAME!r} is reserved")
        if len(set(self.signals)) != len(self.signals):
            raise ValueError(f"{self.kind}: duplicate signal names in {self.signals}")

    @property
    def names(self) -> list[str]:
        return [TICK_NAME, *self.signals]

    def encode(self, tick: int, stamp_ns: int, values: Sequence[float]) -> JointState:
        if len(values) != len(self.signals):
            raise ValueError(
                f"{self.kind}: {len(values)} values for {len(self.signals)} signals {self.signals}"
            )
        msg = JointState()
        msg.header.stamp = ns_to_stamp(stamp_ns)
        msg.name = self.names
        msg.position = [float(tick), *map(float, values)]
        return msg

    def decode(self, msg: Any) -> Sample:
        """Check ``msg`` against this layout and return its tick, stamp and values.

        Raises ContractError naming the first thing that does not match.
        """
        if not isinstance(msg, JointState):
            raise ContractError(
                f"{self.kind}: expected sensor_msgs/JointState, got {type(msg).__name__}"
            )
        names = list(msg.name)
        if names != self.names:
            raise ContractError(f"{self.kind}: signal names {names} do not match {self.names}")
        position = msg.position
        if len(position) != len(names):
            raise ContractError(
                f"{self.kind}: {len(position)} values in 'position' for {len(names)} names"
            )
        if len(msg.velocity) or len(msg.effort):
            raise ContractError(f"{self.kind}: 'velocity' and 'effort' must be empty")
        tick_value = position[0]
        if not math.isfinite(tick_value) or tick_value < 0 or tick_value != int(tick_value):
            raise ContractError(f"{self.kind}: tick {tick_value!r} is not a non-negative integer")
        return Sample(int(tick_value), stamp_to_ns(msg.header.stamp), tuple(position[1:]))


def state_layout(signals: Sequence[str]) -> SignalLayout:
    return SignalLayout("state", tuple(signals))


def command_layout(command_name: str) -> SignalLayout:
    return SignalLayout("command", (command_name,))


def reference_layout() -> SignalLayout:
    return SignalLayout("reference", REFERENCE_SIGNALS)


def truth_layout(names: Sequence[str]) -> SignalLayout:
    """The plant's true state (``bench/truth``): the model's ``truth_names``."""
    return SignalLayout("truth", tuple(names))


def timing_layout() -> SignalLayout:
    return SignalLayout("timing", TIMING_SIGNALS)


def estimates_layout(names: Sequence[str]) -> SignalLayout:
    return SignalLayout("estimates", tuple(names))


def encode_info(info: Mapping[str, Any]) -> String:
    return String(data=json.dumps(info, sort_keys=True, allow_nan=False))


def decode_info(msg: Any, kind: str = "info") -> dict[str, Any]:
    if not isinstance(msg, String):
        raise ContractError(f"{kind}: expected std_msgs/String, got {type(msg).__name__}")
    try:
        # bounded: a hostile latched message must give a ContractError, not a RecursionError in a callback
        info = bounded_json.loads(msg.data)
    except ValueError as exc:
        raise ContractError(f"{kind}: {exc}") from None
    if not isinstance(info, dict):
        raise ContractError(f"{kind}: JSON must be an object, got {type(info).__name__}")
    return info
