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

"""What every plant model shares: its parameters, its construction, its instruments.

:class:`PlantParameters` is the base of a model's frozen parameter dataclass
(building from and flattening to a mapping, the start-up-only checks).
:class:`PlantModel` is the base of the model: construction from such parameters,
the DAQ built and reconfigured from them, the simulated time and ``measure()``.
Each model keeps its own physics: the kernels, ``_derive()``, ``reset()``,
``step()``, ``truth_values()`` and ``measure_values()``.

:class:`RuntimeParameters` is a mixin of :class:`PlantModel`. A model that
implements ``_derive()`` gets :meth:`RuntimeParameters.update_parameters`: the
physical parameters change between two steps and the integrator state (positions,
velocities, pressures, spool or motor state, time, the noise generator) is kept.

The contract a model fulfils to use it (docs/faults.md has the checklist):

* ``self.params`` is the frozen parameter dataclass, and *every* value the model
  computes from it outside ``reset()`` is computed in ``_derive()``: constants
  cached as attributes, the right-hand-side closure, caches keyed by step size
  whose content depends on a parameter. ``__init__`` (:class:`PlantModel`'s) calls
  ``_derive()`` then ``reset()``; ``update_parameters`` calls ``_derive()`` alone.
* ``_derive()`` reads only ``self.params``, never the state, and does not touch
  the state: what is integrated stays as it is.
* ``startup_only_parameters`` names the parameters that only ``reset()`` reads
  (initial state, noise seed). Changing one of them while running would have no
  effect until the next reset, so it is refused with an error saying so.

No rclpy import.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, Generic, Protocol, Self, TypeVar

import numpy as np

from eh_msgs_util import params as _params
from eh_msgs_util.timebase import TICK_PERIOD_S

from ..instruments import DataAcquisition, DerivedChannel, Transducer

__all__ = ["PlantParameters", "PlantModel", "RuntimeParameters", "Instrumented", "DAQ_SAMPLE_PERIOD_S"]

#: The DAQ samples once per bench tick (eh_msgs_util.timebase.TICK_PERIOD_S): one measure() each.
DAQ_SAMPLE_PERIOD_S = TICK_PERIOD_S


class PlantParameters:
    """Base of every plant's frozen parameter dataclass (fields declared with ``eh_msgs_util.params.param``).

    Building from a flat mapping and flattening go through the framework, so an
    unknown or misspelt name is refused the same way for every plant and law.
    """

    #: Seed of the model's noise generators (every plant has one; read only by ``reset()``).
    seed: int

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]) -> Self:
        """Build from a flat mapping; unknown names, wrong types, bad ranges -> ValueError.

        Missing names take their defaults; the reserved keys ``preset`` and ``bench`` are ignored.
        """
        return _params.from_mapping(cls, mapping)

    def to_mapping(self) -> dict[str, Any]:
        """Flat ``{name: value}`` dict (ROS 2 parameter / JSON friendly)."""
        return _params.to_mapping(self)

    def check_initial_state(self) -> None:
        """Start-up-only checks, made when a model is built from these parameters: none here.

        A relation that involves the initial state but need not hold for a change while
        running (the change validates the merged parameters with ``__post_init__``
        alone) belongs here rather than in ``__post_init__``.
        """


class _Sampling(Protocol):
    """What :meth:`Instrumented.sample` needs from the model it is mixed into."""

    @property
    def instruments(self) -> DataAcquisition: ...

    def truth_values(self) -> np.ndarray: ...


class RuntimeParameters:
    """Mixin: ``update_parameters(changes)`` for a plant model with a ``_derive()`` hook."""

    #: Parameters read only by ``reset()``; refused by ``update_parameters``.
    startup_only_parameters: frozenset[str] = frozenset({"seed"})
    #: Set by the model's ``__init__``; each model declares its own parameter class.
    params: PlantParameters

    def _derive(self) -> None:
        """Recompute everything the model derives from ``self.params`` (not the state)."""
        raise NotImplementedError(
            f"{type(self).__name__} must implement _derive() to support run-time parameter changes"
        )

    def update_parameters(self, changes: Mapping[str, Any]) -> dict[str, Any]:
        """Change some parameters now, keeping the state; return their previous values.

        Validation is start-up's: ``Params.from_mapping({**current, **changes})``, so an
        unknown name, a wrong type, a value out of range or a broken relation between
        parameters raises the same ValueError, naming the parameter and the allowed
        range. On any error nothing changes (``eh_msgs_util.params.install`` rolls a
        failed ``_derive()`` back). The new values act from the next
        ``measure()``/``step()`` on; pressures above a lowered supply (or relief)
        pressure are cut to it by the next step, as the model's ideal check valves do.
        """
        if not isinstance(changes, Mapping):
            raise ValueError(
                f"{type(self).__name__}.update_parameters: expected a mapping of parameter names to values, "
                f"got {type(changes).__name__}"
            )
        old = self.params
        _params.check_names(type(old), list(changes))
        fixed = sorted(set(changes) & self.startup_only_parameters)
        if fixed:
            raise ValueError(
                f"parameter(s) {', '.join(repr(n) for n in fixed)} of {type(old).__name__} act only at reset "
                f"(initial state, noise seed) and cannot be changed while running"
            )
        return _params.install(self, _params.replace(old, changes), changes)


class Instrumented:
    """Mixin: a tick's readings and its truth in one call, from ``truth_values()`` and ``instruments``.

    The readings are ``instruments.sample(truth)`` of the very truth returned beside them:
    the same values as ``measure_values()`` followed by ``truth_values()``, with the
    truth computed once.
    """

    def sample(self: _Sampling) -> tuple[list[float], Any]:
        truth = self.truth_values()
        return self.instruments.sample(truth), truth


#: A model's parameter dataclass: what ``PlantModel[P].params`` holds.
P = TypeVar("P", bound=PlantParameters)


class PlantModel(RuntimeParameters, Instrumented, Generic[P]):
    """Base of every plant model, generic in its parameter dataclass ``P``.

    A model sets the class attributes below (``params_class``: its parameter
    dataclass) and implements ``_derive`` (which ends with
    :meth:`_configure_instruments`), ``reset`` (which ends with
    ``instruments.reset(seed)``), ``step``, ``truth_values`` and ``measure_values``.
    ``step`` and the reset of the state are each model's own: the per-tick path
    calls the model's kernel directly, between :meth:`_hold` (the command the
    actuator holds) and :meth:`_advance_clock`.
    """

    #: The bench's name (``eh_plant_sim.registry``).
    bench: str
    #: The measured signals, in the order of ``measure_values()``.
    signal_names: tuple[str, ...]
    #: The true physical quantities, in the order of ``truth_values()``.
    truth_names: tuple[str, ...]
    #: The command's name, its limits ([min, max], where ``step`` clamps it) and the watchdog's value.
    command_name: str
    command_limits: tuple[float, float]
    safe_command: float
    params_class: type[P]
    params: P
    instruments: DataAcquisition
    _t: float
    _u: float

    def __init__(self, params: P | None = None) -> None:
        params = _params.instance_of(self.params_class, params)
        params.check_initial_state()
        self.params = params
        self._derive()
        self.reset()

    def _configure_instruments(self, transducers: Sequence[Transducer],
                               derived: Sequence[DerivedChannel] = ()) -> None:
        """The DAQ of these channels: built by the first ``_derive()``, reconfigured by later ones.

        A reconfigured DAQ keeps its state (filters, noise generator); ``reset()``
        re-seeds it.
        """
        if getattr(self, "instruments", None) is None:
            self.instruments = DataAcquisition(self.signal_names, transducers, derived, dt_s=DAQ_SAMPLE_PERIOD_S,
                                               seed=self.params.seed)
        else:
            self.instruments.configure(transducers, derived)

    def reset(self) -> None:  # pragma: no cover - abstract
        """Back to the initial state; the instruments re-seeded from ``params.seed``."""
        raise NotImplementedError(f"{type(self).__name__} must implement reset()")

    @property
    def time_s(self) -> float:
        """Simulated time of the current state."""
        return self._t

    def _reset_clock(self) -> None:
        """Time back to 0, no step taken yet (``reset``)."""
        self._t = 0.0
        self._t_base, self._dt_run, self._n_run = 0.0, 0.0, 0
        self._substeps_last = 0

    def _hold(self, command: float, dt_s: float) -> tuple[float, float]:
        """The command ``step`` holds (clamped to command_limits; NaN -> safe_command), and dt_s checked."""
        dt = float(dt_s)
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"dt_s must be a positive finite number of seconds, got {dt_s!r}")
        u = float(command)
        if u != u:
            u = self.safe_command
        lo, hi = self.command_limits
        u = lo if u < lo else hi if u > hi else u
        self._u = u
        return u, dt

    def _advance_clock(self, dt: float) -> None:
        """Time after a ``step`` of ``dt``: base + count * dt while dt repeats, no drift from summing dt."""
        if dt == self._dt_run:
            self._n_run += 1
        else:
            self._t_base, self._dt_run, self._n_run = self._t, dt, 1
        self._t = self._t_base + self._n_run * dt

    def truth_values(self) -> np.ndarray:  # pragma: no cover - abstract
        """The true values at ``time_s``, in ``truth_names`` order (a fresh float64 array)."""
        raise NotImplementedError(f"{type(self).__name__} must implement truth_values()")

    def measure_values(self) -> list[float]:  # pragma: no cover - abstract
        """One DAQ sample as plain floats, in ``signal_names`` order (advances the DAQ by one tick)."""
        raise NotImplementedError(f"{type(self).__name__} must implement measure_values()")

    def measure(self) -> np.ndarray:
        """:meth:`measure_values` as a float64 array: the same sample (call one of them once per tick)."""
        return np.array(self.measure_values(), dtype=np.float64)
