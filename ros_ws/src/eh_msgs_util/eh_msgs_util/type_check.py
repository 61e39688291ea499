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

"""Noticing a publisher that does not belong on a bench topic: of the wrong type, or one too many.

DDS never matches a reader with a writer of another type, so such a message
would simply never arrive and the bench would wait in silence. The graph still
lists the publisher and its type: a node checks it and says once, clearly, who
publishes what where.

Where one node alone publishes (the plant the states, the controller the
commands), a second publisher of the right type is said once too: on a real
install that is mostly a second bench started on the same domain without a
namespace, whose states or commands then mix with this bench's.
"""

from __future__ import annotations


#: What the graph reports for an endpoint whose node is not discovered yet.
UNKNOWN_NODE_NAME = "_NODE_NAME_UNKNOWN_"


def _full_name(info) -> str:
    """The publishing node's full name (``/rig1/plant``) from a graph endpoint."""
    return f"{info.node_namespace.rstrip('/')}/{info.node_name}"


class TopicTypeWatch:
    """Checks ``topic``'s publishers every ``period_s``; ``sole_publisher`` names the one node that publishes there."""

    def __init__(self, node, topic: str, expected_type: str, period_s: float = 1.0,
                 sole_publisher: str | None = None) -> None:
        self._node = node
        self._topic = node.resolve_topic_name(topic)
        self._expected = expected_type
        self._reported: set[tuple[bytes, str]] = set()
        self._sole_publisher = sole_publisher
        self._reported_sets: set[frozenset[bytes]] = set()
        self._period_s = period_s
        self._next_check = 0.0

    def check(self, now_s: float) -> None:
        if now_s < self._next_check:
            return
        self._next_check = now_s + self._period_s
        publishers = self._node.get_publishers_info_by_topic(self._topic)
        if self._sole_publisher is not None:
            self._check_sole([info for info in publishers if info.topic_type == self._expected])
        for info in publishers:
            if info.topic_type == self._expected or info.node_name == UNKNOWN_NODE_NAME:
                continue  # fine, or its node not discovered yet: named at a later check
            key = (bytes(info.endpoint_gid), info.topic_type)
            if key not in self._reported:
                self._reported.add(key)
                self._node.get_logger().error(
                    f"rejected publisher {_full_name(info)} on {self._topic}: it offers {info.topic_type}, "
                    f"the bench contract is {self._expected}"
                )

    def _check_sole(self, publishers) -> None:
        if len(publishers) < 2 or any(info.node_name == UNKNOWN_NODE_NAME for info in publishers):
            return  # as it should be, or not all discovered yet: named at a later check
        gids = frozenset(bytes(info.endpoint_gid) for info in publishers)
        if gids in self._reported_sets:
            return
        self._reported_sets.add(gids)
        names = ", ".join(sorted(_full_name(info) for info in publishers))
        self._node.get_logger().warning(
            f"{self._topic} has {len(publishers)} publishers ({names}); only {self._sole_publisher} "
            "publishes there: a second bench on this domain, or a stray publisher? Its messages mix "
            "with this bench's; give each bench its own ROS_DOMAIN_ID or namespace"
        )
