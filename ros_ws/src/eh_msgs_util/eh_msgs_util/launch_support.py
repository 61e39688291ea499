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

"""What the bench's launch files share: how they start a node, type its parameters, and find presets.

Imported by the launch files of eh_msgs_util, eh_plant_sim and eh_controllers, in the
``ros2 launch`` process; no node imports it. Every bench launch file takes the launch
arguments ``namespace`` (the nodes' namespace: their relative ``bench/*`` topics follow
it, and so does the clock: ``CLOCK_REMAPPING``) and ``log_level``.
"""

from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare

__all__ = ["bench_node", "include", "parameter_arguments", "preset_file", "preset_arguments", "namespace_argument",
           "log_level_argument"]


#: Each bench its own clock: ``/clock`` in no namespace, ``/<namespace>/clock`` in one. ``/clock``
#: is absolute, so two namespaced benches on one domain would otherwise both publish there and
#: each controller's sim time (rclpy's time source reads ``/clock``, remapped with it) and each
#: recorder's bag would hold both plants' times.
CLOCK_REMAPPING = ("/clock", "clock")


def bench_node(package, executable, name, parameters):
    """A bench node in the ``namespace`` argument's namespace, logging at ``log_level``, its output on screen."""
    return Node(
        package=package,
        executable=executable,
        name=name,
        namespace=LaunchConfiguration("namespace"),
        parameters=parameters,
        remappings=[CLOCK_REMAPPING],
        arguments=["--ros-args", "--log-level", LaunchConfiguration("log_level")],
        output="screen",
        emulate_tty=True,
    )


def include(package, launch_file, **arguments):
    """The installed ``share/<package>/launch/<launch_file>``, given these launch arguments."""
    return IncludeLaunchDescription(
        PythonLaunchDescriptionSource(PathJoinSubstitution([FindPackageShare(package), "launch", launch_file])),
        launch_arguments=arguments.items(),
    )


def parameter_arguments(*rows):
    """Launch arguments that each set the node parameter of their name.

    A row is ``(name, default, value_type, description)``; a default of None makes the
    argument required. Returns the arguments to declare and the node's parameters, each
    the argument's text as a ``value_type`` (checked when the launch file runs).
    """
    arguments = [DeclareLaunchArgument(name, default_value=default, description=description)
                 for name, default, _, description in rows]
    parameters = {name: ParameterValue(LaunchConfiguration(name), value_type=value_type)
                  for name, _, value_type, _ in rows}
    return arguments, parameters


def preset_file(package, argument):
    """``share/<package>/config/<argument's value>.yaml``, as substitutions.

    The ``.yaml`` is concatenated after the join: Jazzy's PathJoinSubstitution
    joins whole components only.
    """
    return [PathJoinSubstitution([FindPackageShare(package), "config", LaunchConfiguration(argument)]), ".yaml"]


def preset_arguments(node, package, default_preset):
    """``<node>_preset``, a name in ``share/<package>/config/``, and ``<node>_params``, by default its file."""
    return [
        DeclareLaunchArgument(
            f"{node}_preset",
            default_value=default_preset,
            description=f"{node} preset: a name in share/{package}/config/",
        ),
        DeclareLaunchArgument(
            f"{node}_params",
            default_value=preset_file(package, f"{node}_preset"),
            description=f"the {node}'s parameter file (default: the {node}_preset's file)",
        ),
    ]


def namespace_argument(description="namespace of the bench"):
    return DeclareLaunchArgument("namespace", default_value="", description=description)


def log_level_argument():
    return DeclareLaunchArgument("log_level", default_value="info", description="ROS log level")
