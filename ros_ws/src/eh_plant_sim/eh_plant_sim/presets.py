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
namespace), and the in-process path reads the same file with :func:`load_preset`,
which returns the flat mapping (``{"preset": ..., "mass_kg": 100.0, ...}``) that
``<Params>.from_mapping`` accepts. The file is read by
:mod:`eh_msgs_util.parameter_files`, as the node reads it; the search order of
the config directories is that of :class:`eh_msgs_util.parameter_files.PresetDirectory`.
"""

from __future__ import annotations

from pathlib import Path

from eh_msgs_util.parameter_files import PresetDirectory

__all__ = ["PACKAGE", "NODE_KEY", "config_dirs", "available_presets", "preset_path", "load_preset", "read_preset_file"]

PACKAGE = "eh_plant_sim"
#: Name of the node the parameter files configure.
NODE_KEY = "plant"

_PRESETS = PresetDirectory(PACKAGE, NODE_KEY, Path(__file__).resolve().parent.parent / "config")

# The package's front on its presets: PresetDirectory's methods, under the names callers use.
config_dirs = _PRESETS.config_dirs
available_presets = _PRESETS.available
preset_path = _PRESETS.path
read_preset_file = _PRESETS.read
load_preset = _PRESETS.load
