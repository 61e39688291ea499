"""Who publishes on a bench topic (eh_msgs_util.type_check), from the graph as rclpy reports it."""

from types import SimpleNamespace

from eh_msgs_util.type_check import UNKNOWN_NODE_NAME, TopicTypeWatch

JOINT_STATE = "sensor_msgs/msg/JointState"


class FakeNode:
    """The three calls the watch makes of a node; the graph is what the test puts in ``publishers``."""

    def __init__(self):
        self.publishers = []
        self.lines = []
        logger = SimpleNamespace(warning=self.lines.append, error=self.lines.append)
        self.get_logger = lambda: logger

    def resolve_topic_name(self, topic):
        return f"/{topic}"

    def get_publishers_info_by_topic(self, _topic):
        return list(self.publishers)


def _publisher(node_name, gid, topic_type=JOINT_STATE, namespace="/"):
    return SimpleNamespace(node_name=node_name, node_namespace=namespace, endpoint_gid=[gid] * 16,
                           topic_type=topic_type)


def test_a_second_publisher_where_one_belongs_is_said_once_per_set_of_publishers():
    node = FakeNode()
    watch = TopicTypeWatch(node, "bench/state", JOINT_STATE, period_s=0.0, sole_publisher="the plant")
    node.publishers = [_publisher("plant", 1)]
    watch.check(1.0)
    assert node.lines == []  # the plant alone
    node.publishers.append(_publisher(UNKNOWN_NODE_NAME, 2))
    watch.check(2.0)
    assert node.lines == []  # not discovered yet: named at a later check
    node.publishers[1] = _publisher("plant", 2, namespace="/")
    watch.check(3.0)
    watch.check(4.0)
    assert node.lines == [
        "/bench/state has 2 publishers (/plant, /plant); only the plant publishes there: a second bench on "
        "this domain, or a stray publisher? Its messages mix with this bench's; give each bench its own "
        "ROS_DOMAIN_ID or namespace"
    ]
    node.publishers.append(_publisher("_ros2cli_77", 3))  # one more: a new set, said again
    watch.check(5.0)
    assert len(node.lines) == 2 and "3 publishers (/_ros2cli_77, /plant, /plant)" in node.lines[1]
    # a publisher of another type is not counted here (it is named as the wrong type instead)
    node.publishers = [_publisher("plant", 1), _publisher("wrong", 4, topic_type="std_msgs/msg/String")]
    watch.check(6.0)
    assert len(node.lines) == 3 and "offers std_msgs/msg/String" in node.lines[2]


def test_without_a_sole_publisher_only_the_type_is_checked():
    node = FakeNode()
    watch = TopicTypeWatch(node, "bench/command", JOINT_STATE, period_s=0.0)
    node.publishers = [_publisher("controller", 1), _publisher("controller", 2)]
    watch.check(1.0)
    assert node.lines == []
