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

"""QoS profiles of the bench topics.

Signals are reliable with five seconds of history at 1 kHz, so that in real time
a recorder starved of CPU for a while catches up without loss (lockstep never
lets it fall that far behind); descriptions of the run are latched so that a
late joiner (the recorder, a probe, Foxglove) still gets them. ``/diagnostics`` is
offered as diagnostic_updater offers it, so that ROS tools treat the bench's like any.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

SIGNAL_HISTORY_DEPTH = 5000


def _reliable(depth: int, durability: DurabilityPolicy) -> QoSProfile:
    """Every bench profile keeps the last ``depth`` samples and is reliable; they differ in depth and durability."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=durability)


SIGNAL_QOS = _reliable(SIGNAL_HISTORY_DEPTH, DurabilityPolicy.VOLATILE)

LATCHED_QOS = _reliable(1, DurabilityPolicy.TRANSIENT_LOCAL)

CLOCK_QOS = _reliable(SIGNAL_HISTORY_DEPTH, DurabilityPolicy.VOLATILE)

#: As diagnostic_updater offers ``/diagnostics`` (C++ and Python: ``create_publisher(DiagnosticArray,
#: "/diagnostics", 1)``): the default profile with a history of one, reliable and volatile.
DIAGNOSTICS_QOS = _reliable(1, DurabilityPolicy.VOLATILE)

#: For a reader that keeps every status (the recorder): matches DIAGNOSTICS_QOS (depth does
#: not decide matching) with a deep history. Several nodes publish on ``/diagnostics``, all
#: into the one instance of a keyless topic, so a reader of depth 1 would drop one of two
#: statuses that arrive together.
DIAGNOSTICS_READER_QOS = _reliable(100, DurabilityPolicy.VOLATILE)

#: Every event of a run matters and there are few: keep them all for late joiners too.
EVENTS_QOS = _reliable(1000, DurabilityPolicy.TRANSIENT_LOCAL)
