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

"""launch_testing: the installed recorder.launch.py records a bench run into a Jazzy bag.

The recorder and a bench (bench.launch.py, the plant waiting for both the
controller and the recorder on the state, the controller for both the plant and
the recorder on the command) start in one namespace; the recorder closes its
bag and exits once the run is over. After shutdown: every process exited with
code 0, the bag's metadata.yaml is rosbag2 Jazzy's (version 9, ``ros_distro:
jazzy``, type hashes), it holds every tick's state and command, and rosbags
opens it.

Run by ``colcon test`` (or ``launch_test``) where launch_testing is installed;
without it (a venv of the ROS 2 wheels) the module is skipped.
"""

import json
import tempfile
import time
import unittest
from pathlib import Path

import pytest
from launch_tests import TIMEOUT_S  # before launch_testing: skips this module without it
from launch import LaunchDescription
import launch_testing.actions
import launch_testing.asserts
import launch_testing.markers
from rosbags.rosbag2 import Reader
import yaml

from eh_msgs_util.launch_support import include

NAMESPACE = "launch_test_recorder"
DURATION_S = 1.0
TICKS = int(round(DURATION_S * 1000))


@pytest.mark.launch_test
@launch_testing.markers.keep_alive
def generate_test_description():
    bag = Path(tempfile.mkdtemp(prefix="eh_recorder_launch_")) / "bag"
    return LaunchDescription([
        include("eh_msgs_util", "recorder.launch.py", output_dir=str(bag), namespace=NAMESPACE),
        include("eh_plant_sim", "bench.launch.py", namespace=NAMESPACE, duration_s=str(DURATION_S),
                wait_for_state_subscribers="2", wait_for_command_subscribers="2"),
        launch_testing.actions.ReadyToTest(),
    ]), {"bag": bag}


class TestRecording(unittest.TestCase):

    def test_recorder_closes_its_bag_after_the_run(self, proc_output, bag):
        proc_output.assertWaitFor(f"finished after {TICKS} ticks", timeout=TIMEOUT_S)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (bag / "metadata.yaml").is_file():
            time.sleep(0.2)
        self.assertTrue((bag / "metadata.yaml").is_file(), f"{bag}/metadata.yaml was not written")


@launch_testing.post_shutdown_test()
class TestBag(unittest.TestCase):

    def test_every_process_exits_cleanly(self, proc_info):
        launch_testing.asserts.assertExitCodes(proc_info)

    def test_the_bag_is_rosbag2_jazzy_and_complete(self, bag):
        info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        self.assertEqual((info["version"], info["ros_distro"], info["storage_identifier"]), (9, "jazzy", "mcap"))
        topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
        state, command = topics[f"/{NAMESPACE}/bench/state"], topics[f"/{NAMESPACE}/bench/command"]
        self.assertGreaterEqual(state["message_count"], TICKS)
        self.assertGreaterEqual(command["message_count"], TICKS)
        for entry in topics.values():
            self.assertTrue(entry["topic_metadata"]["type_description_hash"].startswith("RIHS01_"))
        summary = json.loads(info["custom_data"]["eh_bench.recorder"])
        self.assertTrue(summary.get("complete"), summary)
        with Reader(bag) as reader:
            self.assertEqual(reader.ros_distro, "jazzy")
            self.assertEqual(reader.message_count, info["message_count"])
