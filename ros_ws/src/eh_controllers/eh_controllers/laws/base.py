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

"""The control-law contract (docs/ARCHITECTURE.md, "Control law").

A law is a plain Python object, no rclpy: the controller node (or the in-process
simulation) calls ``update`` once per tick with the state measured at t_k and
holds the returned command over [t_k, t_k + dt].  A law gets only its own
configuration (nominal parameters, bounds, gains), never the plant's parameters.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Generic, Self, TypeVar

from eh_msgs_util import params as _params

from ..trajectories import ReferenceSample

__all__ = ["ControlLaw", "LawParameters", "RESERVED_KEYS", "ReferenceSample", "clip"]

#: Keys a law's parameter mapping may carry that name things rather than configure it:
#: a preset file's own name, the law and the controller it is for, the bench it drives.
RESERVED_KEYS = frozenset({"law", "preset", "controller", "bench"})


class LawParameters:
    """Base of every law's parameter dataclass (fields declared with ``eh_msgs_util.params.param``).

    Building from a flat mapping, flattening and changing go through the framework,
    so an unknown or misspelt name is refused the same way for every law and plant:
    named, with the closest known name as a hint.
    """

    reserved_keys = RESERVED_KEYS

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]) -> Self:
        return _params.from_mapping(cls, mapping)

    def to_mapping(self) -> dict[str, Any]:
        return _params.to_mapping(self)

    def replace(self, **changes: Any) -> Self:
        """A copy with ``changes`` applied, validated as at start-up (``eh_msgs_util.params.replace``)."""
        return _params.replace(self, changes)


def command_limits_param(default: tuple[float, float] = (-10.0, 10.0)):
    """The ``command_limits`` field of a law that drives any bench: [min, max] in the command's unit."""
    return _params.param(default, -math.inf, math.inf, size=2, unit="u", doc="[min, max] of the command, min < max")


def check_command_limits(law_params: Any, inside: str) -> None:
    """``command_limits`` ordered, and the field named ``inside`` (a command level) within them."""
    lo, hi = law_params.command_limits
    _params.check_less("command_limits[0]", lo, "command_limits[1]", hi)
    _params.check_within(inside, getattr(law_params, inside), "command_limits[0]", lo, "command_limits[1]", hi)


def clip(value: float, lo: float, hi: float) -> float:
    """Clamp ``value`` to [lo, hi] (plain floats, no numpy)."""
    if value < lo:
        return lo
    if value > hi:
        return hi
    return value


#: A law's parameter dataclass: what ``ControlLaw[P].params`` holds.
P = TypeVar("P", bound=LawParameters)


class ControlLaw(Generic[P]):
    """Base class of every control law, generic in its parameter dataclass ``P``.

    Subclasses set the class attributes (``params_class``: its parameter dataclass)
    and implement ``_derive``, ``reset`` and ``update``. An adaptive law names its
    estimates in ``estimate_names`` and returns their values from ``estimate_values``;
    ``estimates`` pairs the two. All three, and ``estimate_bounds``, default to empty
    (a non-adaptive law).

    Live parameter changes (:meth:`update_parameters`) rest on one rule: *every*
    value the law computes from ``self.params`` outside ``reset()`` is computed in
    ``_derive()`` (or read from ``self.params`` in ``update``), and ``_derive()``
    reads only ``self.params``, never the state. ``__init__`` calls ``_derive()``
    then ``reset()``; a change calls ``_derive()`` alone, so the state (estimates,
    integrators, filters) is kept. What sets the initial state or what the state is
    defined on (initial estimates, projection boxes, a basis, the command's name) is
    declared ``runtime=False`` and refused while running.
    """

    name: str = ""
    required_signals: tuple[str, ...] = ()
    command_name: str = ""
    command_limits: tuple[float, float] = (-math.inf, math.inf)
    #: Names of the adaptive estimates, in the order of ``estimate_values()``.
    estimate_names: tuple[str, ...] = ()
    params_class: type[P]

    def __init__(self, params: P | None = None) -> None:
        self.params = _params.instance_of(self.params_class, params)
        self._derive()
        self.reset()

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]) -> Self:
        """The law configured by a flat mapping (a ROS 2 parameter file's ``ros__parameters``)."""
        return cls(cls.params_class.from_mapping(mapping))

    def _derive(self) -> None:  # pragma: no cover - abstract
        """Recompute everything the law derives from ``self.params`` (never the state)."""
        raise NotImplementedError(f"{type(self).__name__} must implement _derive()")

    def update_parameters(self, changes: Mapping[str, Any]) -> dict[str, Any]:
        """Change some parameters now, keeping the law's state; return their previous values.

        Validation is start-up's (``eh_msgs_util.params.replace_while_running``): an
        unknown name, a wrong type, a value out of range or a broken relation between
        parameters raises the ValueError ``from_mapping`` raises, and a start-up-only
        parameter is refused as such. On any error nothing changes
        (``eh_msgs_util.params.install`` rolls a failed ``_derive()`` back). The new
        values act from the next ``update`` on.
        """
        return _params.install(self, _params.replace_while_running(self.params, changes), changes)

    def reset(self) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def update(
        self,
        t_s: float,
        signals: Mapping[str, float],
        ref: ReferenceSample,
        dt_s: float,
    ) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def estimates(self) -> dict[str, float]:
        """The adaptive estimates by name: ``estimate_names`` paired with ``estimate_values()``."""
        return dict(zip(self.estimate_names, self.estimate_values()))

    def estimate_values(self) -> tuple[float, ...]:
        """The values of ``estimates()``, in its order, without building the dict (once per tick)."""
        return ()

    def estimate_bounds(self) -> dict[str, tuple[float, float]]:
        return {}

    def config_mapping(self) -> dict[str, Any]:
        """Flat, JSON-serialisable configuration of the law (for ``bench/controller_info``)."""
        return self.params.to_mapping()

    def describe(self) -> dict[str, Any]:
        """Everything ``bench/controller_info`` publishes about the law."""
        return {
            "law": self.name,
            "required_signals": list(self.required_signals),
            "command_name": self.command_name,
            "command_limits": list(self.command_limits),
            "parameters": self.config_mapping(),
            "estimate_bounds": {k: [lo, hi] for k, (lo, hi) in self.estimate_bounds().items()},
        }

    # helpers for subclasses
    def _position_and_velocity(self, signals: Mapping[str, float]) -> tuple[float, float]:
        """``x_m`` and ``v_m_s`` as finite floats, or the error naming what is wrong with the readings."""
        try:
            x = float(signals["x_m"])
            v = float(signals["v_m_s"])
        except (KeyError, TypeError, ValueError):
            raise self._signal_error(signals) from None
        if not (math.isfinite(x) and math.isfinite(v)):
            raise self._signal_error(signals)
        return x, v

    def _signal_error(self, signals: Mapping[str, float]) -> ValueError:
        """A clear error naming the missing or non-finite signals."""
        missing = [n for n in self.required_signals if n not in signals]
        if missing:
            return ValueError(f"{self.name}: missing signal(s) {missing}; required {list(self.required_signals)}")
        bad = []
        for n in self.required_signals:
            try:
                if not math.isfinite(float(signals[n])):
                    bad.append(n)
            except (TypeError, ValueError):
                bad.append(n)
        if bad:
            return ValueError(f"{self.name}: non-finite or non-numeric signal(s) {bad}")
        return ValueError(f"{self.name}: the command is not finite for signals {dict(signals)!r}")
