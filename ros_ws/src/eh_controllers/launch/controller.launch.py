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

"""Start one bench controller node (for a real ROS 2 install).

    ros2 launch eh_controllers controller.launch.py
    ros2 launch eh_controllers controller.launch.py controller_preset:=pid_wang2022 namespace:=rig1
    ros2 launch eh_controllers controller.launch.py controller_params:=/path/to/my_controller.yaml

Launch arguments:
  controller_preset  controller preset, a name in share/eh_controllers/config/
                     (default asmc_guan2008)
  controller_params  the controller's parameter file (default: that preset's file)
  namespace          namespace for the node and its relative bench/* topics (default none)
  use_sim_time       follow /clock, which the plant publishes (default true)
  wait_for_command_subscribers
                     the controller takes states once this many subscribers are on
                     bench/command: the plant, plus a recorder if there is one (default 1)
  log_level          debug, info, warn, error or fatal (default info)

The parameter file goes to the node as it is (``--params-file``): the shipped
ones are keyed ``/**/controller:`` and apply in any namespace; a file of your
own may use that key, ``/**:``, or the node's full name (``/rig1/controller:``).
``use_sim_time`` and ``wait_for_command_subscribers`` come after the file and
override it.

bench.launch.py in eh_plant_sim includes this file for its controller.
"""

from launch import LaunchDescription
from launch.substitutions import LaunchConfiguration
from launch_ros.parameter_descriptions import ParameterFile

from eh_msgs_util.launch_support import (bench_node, log_level_argument, namespace_argument, parameter_arguments,
                                         preset_arguments)

PACKAGE = "eh_controllers"


def generate_launch_description():
    arguments, parameters = parameter_arguments(
        ("use_sim_time", "true", bool, "follow /clock published by the plant"),
        ("wait_for_command_subscribers", "1", int,
         "subscribers on bench/command the controller waits for (plant, recorder)"),
    )
    return LaunchDescription([
        *preset_arguments("controller", PACKAGE, "asmc_guan2008"),
        *arguments,
        namespace_argument(),
        log_level_argument(),
        # the file first: the arguments after it override it
        bench_node(PACKAGE, "controller_node", "controller",
                   [ParameterFile(LaunchConfiguration("controller_params")), parameters]),
    ])
