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

"""A bench: the plant node and the controller node, lockstep (real ROS 2 install).

    ros2 launch eh_plant_sim bench.launch.py
    ros2 launch eh_plant_sim bench.launch.py plant_preset:=guan2008_long_pipes namespace:=rig1
    ros2 launch eh_plant_sim bench.launch.py plant_preset:=huang2008_rig \
        controller_preset:=fat_amssc_huang2008 duration_s:=8.0
    ros2 launch eh_plant_sim bench.launch.py plant_params:=/path/to/my_rig.yaml \
        controller_params:=/path/to/my_controller.yaml

The plant preset chooses the plant (valve, pneumatic or pump cylinder), the
controller file the law. Record it with ``ros2 launch eh_msgs_util
recorder.launch.py`` (start it first and give ``wait_for_state_subscribers:=2
wait_for_command_subscribers:=2``, so that the run starts once the recorder
hears both the state and the command) or with rosbag2, e.g. ``ros2 bag record -s mcap -a``. The ``eh-bench run``
command does all of this (plus its recorder and the analysis) without a ROS
install.

Launch arguments:
  plant_preset        plant preset, a name in share/eh_plant_sim/config/ (default guan2008_nominal)
  plant_params        the plant's parameter file (default: that preset's file)
  controller_preset   controller preset, a name in share/eh_controllers/config/ (default asmc_guan2008)
  controller_params   the controller's parameter file (default: that preset's file)
  namespace           namespace of both nodes, their relative bench/* topics and their clock (default none)
  duration_s          run length in simulated seconds; 0 runs until stopped (default 0.0)
  wait_for_state_subscribers
                      the plant starts once this many subscribers are on bench/state:
                      the controller, plus a recorder if there is one (default 1)
  wait_for_command_subscribers
                      the controller takes states once this many subscribers are on
                      bench/command: the plant, plus a recorder if there is one (default 1)
  use_sim_time        the controller follows /clock (default true); the plant is the
                      clock's source and keeps its own tick time either way
  log_level           debug, info, warn, error or fatal (default info)

The parameter files go to the nodes as they are (``--params-file``). The shipped
ones are keyed ``/**/plant:`` and ``/**/controller:``, so they apply in any
namespace; a file of your own may use those keys, ``/**:``, or the node's full
name (``/rig1/plant:``). ``duration_s`` and ``wait_for_state_subscribers`` come
after the plant's file and override it, ``use_sim_time`` and
``wait_for_command_subscribers`` after the controller's.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.parameter_descriptions import ParameterFile

from eh_msgs_util.launch_support import (bench_node, include, log_level_argument, namespace_argument,
                                         parameter_arguments, preset_arguments)

PACKAGE = "eh_plant_sim"
CONTROLLER_PACKAGE = "eh_controllers"


def generate_launch_description():
    arguments, parameters = parameter_arguments(
        ("duration_s", "0.0", float, "run length in simulated seconds; 0: until stopped"),
        ("wait_for_state_subscribers", "1", int,
         "subscribers on bench/state the plant waits for (controller, recorder)"),
    )
    return LaunchDescription([
        *preset_arguments("plant", PACKAGE, "guan2008_nominal"),
        *preset_arguments("controller", CONTROLLER_PACKAGE, "asmc_guan2008"),
        *arguments,
        DeclareLaunchArgument(
            "wait_for_command_subscribers", default_value="1",
            description="subscribers on bench/command the controller waits for (plant, recorder)"
        ),
        DeclareLaunchArgument(
            "use_sim_time", default_value="true", description="the controller follows /clock from the plant"
        ),
        namespace_argument(),
        log_level_argument(),
        # the file first: the arguments after it override it
        bench_node(PACKAGE, "plant_node", "plant", [ParameterFile(LaunchConfiguration("plant_params")), parameters]),
        include(CONTROLLER_PACKAGE, "controller.launch.py",
                **{name: LaunchConfiguration(name)
                   for name in ("controller_params", "namespace", "use_sim_time", "wait_for_command_subscribers",
                                "log_level")}),
    ])
