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

"""launch_testing: the installed bench.launch.py runs a bench, in a namespace, to its end.

A probe node in the test process follows the bench's state and command topics:
the state of every tick arrives in order, stamped with plant time (1 kHz of
simulated time), every tick is answered by a command, and the run finishes
after its ticks; after shutdown every process has exited with code 0. The
namespace reaches the nodes' parameters through the presets' ``/**/plant`` and
``/**/controller`` keys, so the run proves those too.

Run by ``colcon test`` (or ``launch_test``) where launch_testing is installed;
without it (a venv of the ROS 2 wheels) the module is skipped.
"""

import time
import unittest

import pytest
from launch_tests import TIMEOUT_S  # before launch_testing: skips this module without it
from launch import LaunchDescription
import launch_testing.actions
import launch_testing.asserts
import launch_testing.markers
import rclpy
from sensor_msgs.msg import JointState

from eh_msgs_util import qos, topics
from eh_msgs_util.environment import keep_discovery_local
from eh_msgs_util.launch_support import include

NAMESPACE = "launch_test_bench"
DURATION_S = 2.0
TICKS = int(round(DURATION_S * 1000))
TICK_NS = 1_000_000


@pytest.mark.launch_test
@launch_testing.markers.keep_alive
def generate_test_description():
    # waiting for the controller and this test's probe: the probe sees the run from tick 0
    bench = include("eh_plant_sim", "bench.launch.py", namespace=NAMESPACE, duration_s=str(DURATION_S),
                    wait_for_state_subscribers="2")
    return LaunchDescription([bench, launch_testing.actions.ReadyToTest()])


def _tick(message: JointState) -> int:
    assert message.name[0] == "tick", message.name
    return int(message.position[0])


class TestBenchRun(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        keep_discovery_local()
        rclpy.init()
        cls.node = rclpy.create_node("bench_launch_probe", namespace=NAMESPACE)
        cls.states = []
        cls.commands = []
        cls.node.create_subscription(
            JointState, topics.STATE,
            lambda m: cls.states.append((_tick(m), m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec,
                                         time.monotonic())),
            qos.SIGNAL_QOS,
        )
        cls.node.create_subscription(JointState, topics.COMMAND, lambda m: cls.commands.append(_tick(m)),
                                     qos.SIGNAL_QOS)

    @classmethod
    def tearDownClass(cls):
        cls.node.destroy_node()
        rclpy.shutdown()

    def test_every_tick_is_published_and_answered(self, proc_output):
        deadline = time.monotonic() + TIMEOUT_S
        while time.monotonic() < deadline and (len(self.states) < TICKS or len(set(self.commands)) < TICKS):
            rclpy.spin_once(self.node, timeout_sec=0.1)
        proc_output.assertWaitFor(f"finished after {TICKS} ticks", timeout=30)
        ticks = [tick for tick, _, _ in self.states]
        self.assertEqual(ticks[:TICKS], list(range(TICKS)), "state ticks out of order or missing")
        # 1 kHz of simulated time: each state is stamped with its tick's plant time.
        self.assertEqual([stamp for _, stamp, _ in self.states[:TICKS]], [t * TICK_NS for t in range(TICKS)])
        # Every tick answered by a command naming it.
        self.assertEqual(sorted(set(range(TICKS)) - set(self.commands)), [])
        # Lockstep runs as fast as the loop closes: a generous bound on the wall-clock rate.
        wall_s = self.states[TICKS - 1][2] - self.states[0][2]
        self.assertGreater((TICKS - 1) / wall_s, 50.0, f"{TICKS} ticks took {wall_s:.1f} s of wall time")


@launch_testing.post_shutdown_test()
class TestBenchExit(unittest.TestCase):

    def test_every_process_exits_cleanly(self, proc_info):
        launch_testing.asserts.assertExitCodes(proc_info)
