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

"""Faults that are not parameters: a layer around any plant model (no rclpy).

:class:`FaultLayer` wraps a plant model and has the same interface (``bench``,
``signal_names``, ``command_name``, ``command_limits``, ``safe_command``,
``time_s``, ``params``, ``reset``, ``measure``, ``step``, ``true_state``), so the
node and the in-process simulation use it in place of the model. Without an
active fault it is transparent: the same readings and the same commands reach the
model, bit for bit.

Sensor faults act on one signal of ``signal_names``, on the reading the model
gives (after its own noise, quantisation and A/D):

==================  ======================================================================
``sensor_bias``     ``value`` (signal unit) is added to the reading
``sensor_noise``    extra Gaussian noise of std ``value`` (signal unit), from the layer's
                    own seeded generator (the model's noise sequence is unchanged)
``sensor_stuck``    the reading freezes: at ``value`` if given, else at the last reading
                    before the fault (the first reading if there was none yet)
``sensor_dropout``  the reading is NaN: no value. A controller must cope (hold its last
                    value, or go safe); a non-finite command is replaced by the safe one
==================  ======================================================================

Per signal, in this order: bias, then noise, then stuck (which holds what the
sensor read), then dropout (NaN whatever else is active).

Actuator faults act on the command given to ``step`` (target: ``command_name``):

==================  ======================================================================
``command_offset``  ``value`` (command unit) is added: a valve null offset, an amplifier
                    offset
``command_limit``   the command is clamped to a narrower range: ``value`` a number w gives
                    ``safe_command +- w``, or ``[low, high]``; e.g. a motor speed limit
``actuator_stuck``  the actuator keeps the command it had when the fault began (the last
                    applied one), or ``value`` if given: a stuck spool, a frozen drive
==================  ======================================================================

``actuator_stuck`` wins over the other two; otherwise the command is
``clamp(command + offset)``. The model then clamps to its physical
``command_limits`` as always.

Run-time parameter changes go through :meth:`FaultLayer.update_parameters`
(delegated to the model's, see ``models/base.py``). :meth:`FaultLayer.reset` is
the start of a run again: faults cleared, the parameters the layer was built
with restored, the model reset, the fault noise re-seeded.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "FaultKind",
    "FAULT_KINDS",
    "SENSOR_FAULTS",
    "ACTUATOR_FAULTS",
    "FaultLayer",
    "check_fault_value",
    "supports_parameter_changes",
]

#: Second word of the fault generator's seed: a stream apart from the model's noise.
_FAULT_STREAM = 0x6661756C74  # "fault"


@dataclass(frozen=True)
class FaultKind:
    name: str
    sensor: bool          # True: targets a signal; False: targets the command
    value: str            # "none", "optional" or "required"
    meaning: str


FAULT_KINDS: dict[str, FaultKind] = {
    k.name: k
    for k in (
        FaultKind("sensor_dropout", True, "none", "the signal reads NaN (no value)"),
        FaultKind("sensor_stuck", True, "optional",
                  "the signal holds its last reading before the fault, or value"),
        FaultKind("sensor_noise", True, "required", "extra Gaussian noise, std = value (signal unit)"),
        FaultKind("sensor_bias", True, "required", "value (signal unit) added to the reading"),
        FaultKind("command_offset", False, "required", "value (command unit) added to the command"),
        FaultKind("command_limit", False, "required",
                  "command clamped to safe_command +- value, or to [low, high]"),
        FaultKind("actuator_stuck", False, "optional",
                  "the actuator keeps the command applied when the fault began, or value"),
    )
}
SENSOR_FAULTS = tuple(k for k, spec in FAULT_KINDS.items() if spec.sensor)
ACTUATOR_FAULTS = tuple(k for k, spec in FAULT_KINDS.items() if not spec.sensor)


def _kind_spec(kind: Any) -> FaultKind:
    spec = FAULT_KINDS.get(kind) if isinstance(kind, str) else None
    if spec is None:
        close = difflib.get_close_matches(str(kind), list(FAULT_KINDS), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(f"unknown fault kind {kind!r}{hint}; known kinds: {', '.join(FAULT_KINDS)}")
    return spec


def _finite(kind: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"fault {kind!r}: value must be a number, got {type(value).__name__} {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"fault {kind!r}: value must be finite, got {value!r}")
    return value


def check_fault_value(kind: str, value: Any) -> Any:
    """The value of a fault of ``kind``, checked and normalised (float, [low, high] or None).

    ValueError naming the fault kind and what is expected otherwise.
    """
    spec = _kind_spec(kind)
    if value is None:
        if spec.value == "required":
            raise ValueError(f"fault {kind!r} needs a value: {spec.meaning}")
        return None
    if spec.value == "none":
        raise ValueError(f"fault {kind!r} takes no value, got {value!r}")
    if kind == "command_limit":
        if isinstance(value, (list, tuple)):
            if len(value) != 2:
                raise ValueError(f"fault 'command_limit': value must be a number > 0 or [low, high], got {value!r}")
            low, high = (_finite(kind, v) for v in value)
            if not low < high:
                raise ValueError(f"fault 'command_limit': [low, high] needs low < high, got {value!r}")
            return [low, high]
        width = _finite(kind, value)
        if not width > 0.0:
            raise ValueError(f"fault 'command_limit': the half-width must be > 0, got {width!r}")
        return width
    value = _finite(kind, value)
    if kind == "sensor_noise" and value < 0.0:
        raise ValueError(f"fault 'sensor_noise': the std must be >= 0, got {value!r}")
    return value


def supports_parameter_changes(model: Any) -> bool:
    """Whether ``model`` (or the model under a FaultLayer) can change parameters while running."""
    inner = model.model if isinstance(model, FaultLayer) else model
    return callable(getattr(inner, "update_parameters", None))


def _of_the_model(name: str) -> Any:
    """A read-only attribute of the wrapped model, under the same name."""
    return property(lambda layer: getattr(layer.model, name), doc=f"The model's ``{name}``.")


class FaultLayer:
    """A plant model with sensor and actuator faults; the PlantModel interface, see the module docstring."""

    def __init__(self, model: Any, seed: int | None = None) -> None:
        if isinstance(model, FaultLayer):
            raise TypeError("FaultLayer: the model is already wrapped in a FaultLayer")
        self.model = model
        values = getattr(model, "measure_values", None)
        #: the model's readings as a list of floats (measure_values, else measure().tolist())
        self._model_values = values if values is not None else (lambda: model.measure().tolist())
        self._initial_params = model.params
        self._seed = int(getattr(model.params, "seed", 0) if seed is None else seed)
        self._index = {name: i for i, name in enumerate(model.signal_names)}
        self._clear_state()

    # ------------------------------------------------------------- interface
    # the model's own, passed through unchanged
    bench: str = _of_the_model("bench")
    signal_names: tuple[str, ...] = _of_the_model("signal_names")
    command_name: str = _of_the_model("command_name")
    command_limits: tuple[float, float] = _of_the_model("command_limits")
    safe_command: float = _of_the_model("safe_command")
    params: Any = _of_the_model("params")
    time_s: float = _of_the_model("time_s")
    truth_names: tuple[str, ...] = _of_the_model("truth_names")

    def truth_values(self) -> np.ndarray:
        """The model's true state (``truth_names`` order): faults act on readings, never on truth."""
        return self.model.truth_values()

    def true_state(self) -> dict[str, float]:
        return self.model.true_state()

    def reset(self) -> None:
        """Back to the start: faults cleared, start-up parameters restored, model reset, noise re-seeded."""
        if self.model.params != self._initial_params:
            initial = self._initial_params.to_mapping()
            current = self.model.params.to_mapping()
            self.model.update_parameters({k: v for k, v in initial.items() if current[k] != v})
        self.model.reset()
        self._clear_state()

    def update_parameters(self, changes: Mapping[str, Any]) -> dict[str, Any]:
        """The model's ``update_parameters``: new values now, state kept, previous values returned."""
        if not supports_parameter_changes(self.model):
            raise ValueError(
                f"bench {self.bench!r}: {type(self.model).__name__} does not support run-time parameter "
                f"changes yet (docs/faults.md: 'Run-time parameter changes in a model')"
            )
        return self.model.update_parameters(changes)

    # ---------------------------------------------------------------- faults
    def _clear_state(self) -> None:
        self._sensor: dict[str, dict[str, Any]] = {k: {} for k in SENSOR_FAULTS}
        self._actuator: dict[str, Any] = {}
        self._rng = np.random.default_rng([self._seed, _FAULT_STREAM])
        self._last_reading: np.ndarray | list[float] | None = None  # measure() or measure_values()
        self._last_command = float(self.model.safe_command)
        self._refresh()

    def _refresh(self) -> None:
        """Precompute what measure() and step() do, from the active faults."""
        ix = self._index
        s = self._sensor
        self._bias = [(ix[n], v) for n, v in s["sensor_bias"].items()]
        self._noise = sorted((ix[n], v) for n, v in s["sensor_noise"].items())
        self._stuck_ix = [(ix[n], n) for n in s["sensor_stuck"]]
        self._dropout_ix = [ix[n] for n in s["sensor_dropout"]]
        self._sensor_active = any(s.values())
        a = self._actuator
        self._offset = a.get("command_offset", 0.0)
        self._limit = a.get("command_limit")
        self._stuck_command = a.get("actuator_stuck")
        self._actuator_active = bool(a)

    def _target(self, spec: FaultKind, target: str | None) -> str:
        if spec.sensor:
            if target is None or target not in self._index:
                raise ValueError(
                    f"fault {spec.name!r}: signal {target!r} is not one of this bench's signals "
                    f"{', '.join(self.signal_names)}"
                )
            return target
        if target not in (None, self.command_name):
            raise ValueError(
                f"fault {spec.name!r} acts on the command {self.command_name!r}, not on {target!r}"
            )
        return self.command_name

    def set_fault(self, kind: str, target: str | None = None, value: Any = None) -> Any:
        """Start (or change) a fault now; returns the value it replaced (None if it was not active).

        ``target``: the signal name for sensor faults; for actuator faults None or
        ``command_name``. ``value``: see the module docstring (checked by
        :func:`check_fault_value`). The fault acts from the next ``measure``/``step``.
        """
        spec = _kind_spec(kind)
        target = self._target(spec, target)
        value = check_fault_value(kind, value)
        if spec.sensor:
            slot = self._sensor[kind]
            previous = slot.get(target)
            if kind == "sensor_stuck" and value is None:
                # the last reading before the fault; None: take the first one (no reading yet)
                last = self._last_reading
                value = None if last is None else float(last[self._index[target]])
            slot[target] = value
        else:
            previous = self._actuator.get(kind)
            if kind == "actuator_stuck" and value is None:
                value = self._last_command
            elif kind == "command_limit" and not isinstance(value, list):
                safe = float(self.safe_command)
                value = [safe - value, safe + value]
            self._actuator[kind] = value
        self._refresh()
        return _copy(previous)

    def clear_fault(self, kind: str = "all", target: str | None = None) -> dict[str, dict[str, Any]]:
        """End faults now: ``"all"``, every fault of ``kind``, or ``kind`` on ``target``.

        Returns what was cleared, shaped like :meth:`active_faults` (empty if nothing was).
        """
        cleared: dict[str, dict[str, Any]] = {}
        if kind == "all":
            if target is not None:
                raise ValueError(f"clear 'all' takes no target, got {target!r}")
            cleared = self.active_faults()
            self._sensor = {k: {} for k in SENSOR_FAULTS}
            self._actuator = {}
        else:
            spec = _kind_spec(kind)
            if spec.sensor:
                slot = self._sensor[kind]
                names = list(slot) if target is None else [self._target(spec, target)]
                for name in names:
                    if name in slot:
                        cleared.setdefault(kind, {})[name] = _copy(slot.pop(name))
            else:
                self._target(spec, target)
                if kind in self._actuator:
                    cleared[kind] = {self.command_name: _copy(self._actuator.pop(kind))}
        self._refresh()
        return cleared

    def active_faults(self) -> dict[str, dict[str, Any]]:
        """``{kind: {target: value}}`` of every active fault (JSON-able; a copy)."""
        out = {kind: {n: _copy(v) for n, v in slot.items()} for kind, slot in self._sensor.items() if slot}
        for kind, value in self._actuator.items():
            out[kind] = {self.command_name: _copy(value)}
        return out

    # -------------------------------------------------------------- the loop
    def measure(self) -> np.ndarray:
        """The model's readings with the sensor faults applied (order = signal_names)."""
        y = self.model.measure()
        if not self._sensor_active:
            self._last_reading = y
            return y
        return self._with_faults(np.array(y, dtype=np.float64))

    def sample(self) -> tuple[list[float], np.ndarray]:
        """(the readings with the sensor faults applied, the model's truth) of this tick, in one call."""
        readings, truth = self.model.sample()
        if self._sensor_active:
            readings = self._with_faults(np.array(readings, dtype=np.float64)).tolist()
        else:
            self._last_reading = readings
        return readings, truth

    def _with_faults(self, y: np.ndarray) -> np.ndarray:
        """``y`` (a reading, changed in place) with every active sensor fault applied."""
        for i, b in self._bias:
            y[i] += b
        if self._noise:
            z = self._rng.standard_normal(len(self._noise))
            for (i, std), zi in zip(self._noise, z):
                y[i] += std * zi
        if self._stuck_ix:
            held = self._sensor["sensor_stuck"]
            for i, name in self._stuck_ix:
                value = held[name]
                if value is None:
                    value = held[name] = float(y[i])
                y[i] = value
        if self._dropout_ix:
            self._last_reading = y.copy()
            y[self._dropout_ix] = np.nan
        else:
            self._last_reading = y
        return y

    def measure_values(self) -> list[float]:
        """:meth:`measure` as a list of plain floats (the same values): the in-process loop's reading.

        Without a sensor fault the model's own ``measure_values`` (when it has one) is
        passed through, and no array is built.
        """
        if not self._sensor_active:
            y = self._model_values()
            self._last_reading = y
            return y
        return self.measure().tolist()

    def step(self, command: float, dt_s: float) -> None:
        """Apply the actuator faults to ``command``, then the model's ``step``."""
        u = float(command)
        if self._actuator_active:
            if self._stuck_command is not None:
                u = self._stuck_command
            elif math.isfinite(u):
                u += self._offset
                if self._limit is not None:
                    low, high = self._limit
                    u = low if u < low else high if u > high else u
        self.model.step(u, dt_s)
        if math.isfinite(u):
            low, high = self.model.command_limits
            self._last_command = low if u < low else high if u > high else u
        else:
            self._last_command = float(self.model.safe_command)


def _copy(value: Any) -> Any:
    return list(value) if isinstance(value, list) else value
