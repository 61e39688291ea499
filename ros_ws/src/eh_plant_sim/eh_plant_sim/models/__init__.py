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

"""Pure plant models (no rclpy): one module per bench, shared pieces beside them.

valve_cylinder      Guan & Pan 2008 valve-controlled double-rod cylinder
pneumatic_cylinder  Huang & Tsai 2008 pneumatic cylinder with a 5/3 proportional valve
pump_cylinder       Wang et al. 2022 pump-controlled closed circuit
base                what the three share: parameter class, construction, run-time changes, DAQ
friction            LuGre seal friction (stiction, Stribeck), shared by the three
integration         exact second-order lag, sub-step count, generic RK4
timing              the timed runs behind each model's benchmark()

Import the model modules themselves; this package imports none of them, so that
``eh_plant_sim.instruments`` (which the models use) imports no model. The physics
are compiled kernels (``eh_msgs_util.jit``: numba, the same Python source as fallback).
"""
