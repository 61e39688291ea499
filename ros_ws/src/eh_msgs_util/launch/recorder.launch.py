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

"""Start the bench recorder: every bench topic into one rosbag2 bag (real ROS 2 install).

    ros2 launch eh_msgs_util recorder.launch.py output_dir:=my_run_bag
    ros2 launch eh_msgs_util recorder.launch.py output_dir:=rig1_bag namespace:=rig1

Start it before the bench and tell the plant to wait for it as well as for the
controller, and the controller for it as well as for the plant (``ros2 launch
eh_plant_sim bench.launch.py wait_for_state_subscribers:=2
wait_for_command_subscribers:=2``), so the bag holds the run from its first tick. It closes the bag (index and
``metadata.yaml``) and exits once the run is over, or on Ctrl-C.

Launch arguments:
  output_dir              the bag directory to create; it must not exist (required)
  namespace               namespace of the bench to record (default none)
  stop_when_run_finished  close the bag and exit once the run is over (default true)
  live_port               also serve what is recorded live over the Foxglove WebSocket
                          protocol on this TCP port; 0: any free port (default -1: no live view)
  live_host               address of the live view (default 127.0.0.1: this machine only)
  live_rate_hz            rate of the per-tick topics in the live view (default 100.0)
  log_level               debug, info, warn, error or fatal (default info)
"""

from launch import LaunchDescription

from eh_msgs_util.launch_support import bench_node, log_level_argument, namespace_argument, parameter_arguments

PACKAGE = "eh_msgs_util"


def generate_launch_description():
    arguments, parameters = parameter_arguments(
        ("output_dir", None, str, "the bag directory to create (must not exist)"),
        ("stop_when_run_finished", "true", bool, "close the bag and exit once the run is over"),
        ("live_port", "-1", int, "serve the recording live on this TCP port (0: any free port; -1: no live view)"),
        ("live_host", "127.0.0.1", str, "address of the live view (127.0.0.1: this machine only)"),
        ("live_rate_hz", "100.0", float, "rate of the per-tick topics in the live view"),
    )
    return LaunchDescription([
        *arguments,
        namespace_argument("namespace of the bench to record"),
        log_level_argument(),
        bench_node(PACKAGE, "recorder_node", "recorder", [parameters]),
    ])
