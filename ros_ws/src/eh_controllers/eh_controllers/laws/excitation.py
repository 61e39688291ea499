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

"""The plant-only frequency-response test: an excited command about an operating point.

Not a controller to rank: a test instrument (``eh_controllers.registry.TEST_INSTRUMENTS``).
It holds the piston with a weak, stated position loop and adds an excitation signal
(:mod:`eh_controllers.excitation_signals`) to the command, so that the plant's
command -> velocity and command -> position responses can be measured
(docs/freqresp.md)::

    u_k = clip(u0 + kp (xd_k - x_k) + kd (xd_dot_k - v_k) + r(t_k), u_min, u_max)

with x, v the measured position and velocity, xd the reference (a constant: the
operating point), u0 the ``operating_command`` and r the excitation. The loop only
keeps the piston near the operating point; the estimator takes it out of the
estimate by the indirect method, H = S_ry / S_ru with r the excitation, which is
exact for a linear loop whatever kp and kd are, since r is the only input
correlated with itself. No integral action: the offset a weak P loop leaves
(the command the plant needs to hold, less u0, over kp) is stated, not hidden.

Every parameter may change while running (the signal is rebuilt in ``_derive``)
except the command's name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Mapping

from eh_msgs_util.params import param, validate_fields

from .base import ControlLaw, LawParameters, ReferenceSample, check_command_limits, command_limits_param
from ..excitation_signals import (
    EXCITATION_TYPES, excitation_from_mapping, PHASE_RULES, signal_keys, SPACINGS, SWEEPS,
)

__all__ = ["ExcitationParams", "ExcitationLaw", "EXCITATIONS"]

#: ``excitation`` values: a signal type, or none (the loop alone: a hold)
EXCITATIONS = ("none",) + EXCITATION_TYPES


@dataclass(frozen=True)
class ExcitationParams(LawParameters):
    """Configuration of :class:`ExcitationLaw`; ``u`` is the command's unit."""

    operating_command: float = param(0.0, -math.inf, math.inf, unit="u",
                                     doc="u0, the command about which the test excites, inside command_limits")
    kp_per_m: float = param(0.0, 0.0, unit="u/m", doc="gain of the weak position loop that holds the piston")
    kd_s_per_m: float = param(0.0, 0.0, unit="u s/m", doc="velocity feedback of that loop, on the measured v_m_s")
    excitation: str = param("chirp", choices=EXCITATIONS, doc="signal added to the command (none: a hold)")
    excitation_amplitude: float = param(0.5, 0.0, unit="u", doc="peak of the excitation added to the command")
    f_start_hz: float = param(1.0, 0.0, lo_open=True, doc="first (lowest) excited frequency")
    f_end_hz: float = param(100.0, 0.0, lo_open=True, doc="last excited frequency")
    duration_s: float = param(20.0, 0.0, lo_open=True, doc="length of the excitation")
    start_time_s: float = param(1.0, 0.0, doc="when the excitation starts (the loop holds before)")
    taper_s: float = param(0.5, 0.0, doc="rise and fall of the excitation's envelope")
    sweep: str = param("linear", choices=SWEEPS, doc="chirp: linear or logarithmic sweep")
    period_s: float = param(0.0, 0.0, doc="multisine: period (0: 1/f_start_hz)")
    lines: int = param(0, 0, 100000, unit="1", doc="multisine: lines, log-spaced (0: every harmonic)")
    phase_rule: str = param("schroeder", choices=PHASE_RULES, doc="multisine: phases of the lines")
    seed: int = param(0, 0, 2**31 - 1, unit="1", doc="multisine: seed of the random phase rule")
    steps: int = param(10, 1, 100000, unit="1", doc="stepped sine: number of frequencies")
    spacing: str = param("log", choices=SPACINGS, doc="stepped sine: log or linear spacing of the steps")
    command_name: str = param("valve_voltage_V", runtime=False, doc="name of the command signal (the bench's)")
    command_limits: tuple[float, float] = command_limits_param()

    def __post_init__(self) -> None:
        validate_fields(self)
        check_command_limits(self, "operating_command")
        self.signal()  # the signal's own checks (taper against duration, a multisine's harmonics)

    def signal_mapping(self) -> dict:
        """The excitation as an ``excitation_signals`` mapping (its type and keys); {} for none."""
        if self.excitation == "none":
            return {}
        mapping = {"type": self.excitation, "amplitude": self.excitation_amplitude}
        for key in signal_keys(self.excitation):
            if key != "amplitude":
                mapping[key] = getattr(self, key)
        return mapping

    def signal(self):
        """The excitation signal, or None."""
        mapping = self.signal_mapping()
        return excitation_from_mapping(mapping) if mapping else None


class ExcitationLaw(ControlLaw[ExcitationParams]):
    """u0 + a weak PD position loop + an excitation on the command; see the module docstring."""

    name = "excitation"
    required_signals = ("x_m", "v_m_s")
    params_class = ExcitationParams

    def _derive(self) -> None:
        p = self.params
        self.command_name = p.command_name
        self.command_limits = p.command_limits
        self.signal = p.signal()
        self._value = self.signal.value if self.signal is not None else None

    def reset(self) -> None:
        self.last_excitation = 0.0

    def excitation_at(self, t_s: float) -> float:
        """r(t_s), the excitation added to the command at t_s."""
        return self._value(t_s) if self._value is not None else 0.0

    def update(self, t_s: float, signals: Mapping[str, float], ref: ReferenceSample, dt_s: float) -> float:
        x, v = self._position_and_velocity(signals)
        p = self.params
        r = self._value(t_s) if self._value is not None else 0.0
        self.last_excitation = r
        raw = p.operating_command + p.kp_per_m * (ref.xd - x) + p.kd_s_per_m * (ref.xd_dot - v) + r
        lo, hi = p.command_limits
        return lo if raw < lo else (hi if raw > hi else raw)
