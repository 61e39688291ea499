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

"""Find and load plant presets (ROS 2 parameter files in ``eh_plant_sim/config``).

A preset ``<name>.yaml`` is a ROS 2 parameter file for the node ``plant`` in any
namespace::

    /**/plant:
      ros__parameters:
        preset: <name>
        mass_kg: 100.0
        ...

so the plant node takes it with ``--ros-args --params-file`` (also under a
namespace), and the in-process path reads the same file with ``PRESETS.load``,
which returns the flat mapping (``{"preset": ..., "mass_kg": 100.0, ...}``) that
``<Params>.from_mapping`` accepts. The file is read by
:mod:`eh_msgs_util.parameter_files` as the node reads it, from the first of the
config directories in :class:`~eh_msgs_util.parameter_files.PresetDirectory`'s
search order that holds it.
"""

from pathlib import Path

from eh_msgs_util.parameter_files import PresetDirectory

#: The package's presets: ``PRESETS.load(name)``, ``.path(name)``, ``.available()``, ``.read(path)``.
PRESETS = PresetDirectory("eh_plant_sim", "plant", Path(__file__).resolve().parent.parent / "config")
