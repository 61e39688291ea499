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

"""Start the live view: the bench served over the Foxglove WebSocket protocol (real ROS 2 install).

    ros2 launch eh_msgs_util live.launch.py
    ros2 launch eh_msgs_util live.launch.py namespace:=rig1 port:=8766 display_rate_hz:=50

Start it beside the recorder, before the bench, and tell the plant to wait for it
as well (``ros2 launch eh_plant_sim bench.launch.py wait_for_state_subscribers:=3``
with the recorder), so that it serves the run from its first tick; then open
Foxglove, "Open connection", "Foxglove WebSocket", ``ws://localhost:8765``, and
import a layout (``eh-bench layout BENCH --for foxglove``). It serves run after run
until Ctrl-C.

Launch arguments:
  namespace        namespace of the bench to serve (default none)
  host             address to serve on (default 127.0.0.1, this machine only; another
                   address is served with a warning: the protocol has no authentication)
  port             TCP port (default 8765)
  display_rate_hz  rate of the per-tick topics and of bench/plot served (default 100)
  log_level        debug, info, warn, error or fatal (default info)
"""

from launch import LaunchDescription

from eh_msgs_util.launch_support import bench_node, log_level_argument, namespace_argument, parameter_arguments

PACKAGE = "eh_msgs_util"


def generate_launch_description():
    arguments, parameters = parameter_arguments(
        ("host", "127.0.0.1", str, "address to serve on (127.0.0.1: this machine only)"),
        ("port", "8765", int, "TCP port of the WebSocket server"),
        ("display_rate_hz", "100", float, "rate of the per-tick topics and of bench/plot served"),
    )
    return LaunchDescription([
        *arguments,
        namespace_argument("namespace of the bench to serve"),
        log_level_argument(),
        bench_node(PACKAGE, "live_node", "live", [parameters]),
    ])
