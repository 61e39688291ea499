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

"""The rig's instruments and data acquisition: what a controller sees of the plant.

A plant model integrates the physics and knows its true state (``truth_values``).
A controller on a real rig never sees that: it sees what the transducers, the
A/D board and the DAQ's software deliver, one sample per 1 ms tick. This module
is that chain, configured per bench from the rig's preset (docs/plants/*.md say
where each number comes from). Per measured channel, in this order:

1. **Transducer noise**: white, Gaussian, ``noise_std`` in the signal's unit,
   drawn from the rig's seeded generator (one seed reproduces a run).
2. **Transducer and anti-alias bandwidth**: an analog first-order lag of corner
   ``bandwidth_hz`` (0: none), acting on the continuous signal before the A/D.
   The signal is known at the ticks only, so the lag is discretised exactly for an
   input that moves linearly between two ticks (first-order hold): it lags a ramp by
   exactly tau = 1/(2 pi f), as the analog filter does. (A zero-order-hold
   discretisation would apply each new sample over the whole preceding tick and
   lag a ramp by only (1 - alpha)/alpha ticks: 0.26 ms instead of 0.64 ms at 250 Hz.)
3. **Quantisation**: the A/D converter (``codes`` levels of ``lsb`` from
   ``origin``; readings beyond its range clip to the end codes, as a saturated
   transducer does) or an encoder (``codes = 0``: counts of ``lsb``, unbounded).
4. **The DAQ's low-pass filter**: a first-order digital filter of corner
   ``lowpass_hz`` (0: none), ``y += (1 - exp(-2 pi f dt)) (q - y)``.

Where the rig measures no velocity or acceleration, the DAQ derives them from a
quantised position channel (:class:`DerivedChannel`):

* ``difference``: the backward difference of successive samples over dt, then a
  first-order low-pass of corner ``bandwidth_hz`` (0: the raw difference); the
  acceleration is the same applied to that velocity.
* ``observer``: a linear tracking observer of position, velocity and
  acceleration (a constant-acceleration model, the predictor-corrector form of an
  alpha-beta-gamma filter), its three error poles placed at
  z = exp(-2 pi bandwidth_hz dt). It tracks a constant acceleration without lag
  and trades noise against lag through its bandwidth.

Every filter starts settled on the first sample (the rig was at rest, switched on,
before the run) and every sample advances it by one tick: ``sample`` is called
once per tick. The filter state survives a change of the chain's coefficients
(run-time parameter changes), as a real DAQ's would.

The per-sample arithmetic is one kernel (``eh_msgs_util.jit``), compiled where numba is
installed; its coefficients are a float64 table built once per configuration.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from eh_msgs_util.jit import kernel

__all__ = ["Transducer", "DerivedChannel", "DataAcquisition", "observer_gains", "analog_lag_coefficients",
           "DERIVATION_METHODS"]

DERIVATION_METHODS = ("difference", "observer")
#: Noise is drawn in blocks of this many samples (the same sequence per seed, fewer calls).
_NOISE_BLOCK = 256

# Columns of the coefficient table, one row per channel (transducers, then derived).
(_KIND, _SOURCE, _NOISE_STD, _LAG_A, _LAG_B0, _LAG_B1, _LSB, _ORIGIN, _TOP_CODE, _ALPHA_LP, _ORDER,
 _ADVANCE, _GAIN_X, _GAIN_V, _GAIN_A) = range(15)
_COLUMNS = 15
# channel kinds
_MEASURED, _DIFFERENCE, _OBSERVER = 0.0, 1.0, 2.0
# Columns of the state table. A transducer: lag output, low-pass output (its reading), the
# quantised value (what a derived channel uses), the observer's position, velocity and
# acceleration estimates if one observes it, and the lag's previous input. A difference: its
# output, the previous input.
_STATE_COLUMNS = 7


@dataclass(frozen=True)
class Transducer:
    """A measured channel: a transducer through the A/D board into the DAQ.

    ``truth_index``: the position of the measured quantity in the model's
    ``truth_values()``. ``lsb`` 0 means no quantisation; ``codes`` 0 an encoder
    (no range). ``origin`` is the value of code 0 (the low end of the A/D range).
    """

    name: str
    truth_index: int
    noise_std: float = 0.0
    bandwidth_hz: float = 0.0
    lsb: float = 0.0
    origin: float = 0.0
    codes: int = 0
    lowpass_hz: float = 0.0

    @classmethod
    def adc(cls, name: str, truth_index: int, low: float, high: float, bits: int, *,
            noise_std: float = 0.0, bandwidth_hz: float = 0.0, lowpass_hz: float = 0.0) -> Transducer:
        """A channel through a ``bits``-bit converter spanning [low, high) (bits 0: ideal)."""
        if not high > low:
            raise ValueError(f"{name}: the A/D range needs high > low, got [{low!r}, {high!r}]")
        codes = 1 << bits if bits > 0 else 0
        lsb = (high - low) / codes if codes else 0.0
        return cls(name, truth_index, noise_std, bandwidth_hz, lsb, low if codes else 0.0, codes, lowpass_hz)

    @classmethod
    def encoder(cls, name: str, truth_index: int, resolution: float, *, noise_std: float = 0.0,
                lowpass_hz: float = 0.0) -> Transducer:
        """A counting position sensor: ``resolution`` per count, no range limit."""
        return cls(name, truth_index, noise_std, 0.0, resolution, 0.0, 0, lowpass_hz)


@dataclass(frozen=True)
class DerivedChannel:
    """Velocity (``order`` 1) or acceleration (2) the DAQ computes from position channel ``source``."""

    name: str
    source: str
    method: str
    order: int
    bandwidth_hz: float = 0.0


def _alpha(corner_hz: float, dt_s: float) -> float:
    """Gain of a digital first-order low-pass ``y += alpha (u - y)``; 1.0 (no filter) for corner 0."""
    return 1.0 - math.exp(-2.0 * math.pi * corner_hz * dt_s) if corner_hz > 0.0 else 1.0


def analog_lag_coefficients(corner_hz: float, dt_s: float) -> tuple[float, float, float]:
    """Coefficients (a, b0, b1) of the analog first-order lag ``y_k = a y_k-1 + b0 u_k + b1 u_k-1``.

    Exact for an input linear between samples; (0, 1, 0), a pass-through, for corner 0.
    """
    if not corner_hz > 0.0:
        return 0.0, 1.0, 0.0
    tau = 1.0 / (2.0 * math.pi * corner_hz)
    a = math.exp(-dt_s / tau)
    c = tau / dt_s * (1.0 - a)
    return a, 1.0 - c, c - a


def observer_gains(bandwidth_hz: float, dt_s: float) -> tuple[float, float, float]:
    """Corrector gains (position, velocity, acceleration) of the tracking observer.

    Prediction x- = F x with F the constant-acceleration transition over dt,
    correction x = x- + K (y - x-_position). The estimation error evolves by
    (I - K H) F; K places its three eigenvalues at p = exp(-2 pi f dt). Its
    characteristic polynomial is affine in K, so K solves a 3x3 linear system
    (matching the coefficients of (z - p)^3).
    """
    if not bandwidth_hz > 0.0:
        raise ValueError(f"observer bandwidth must be > 0 Hz, got {bandwidth_hz!r}")
    p = math.exp(-2.0 * math.pi * bandwidth_hz * dt_s)
    transition = np.array([[1.0, dt_s, 0.5 * dt_s * dt_s], [0.0, 1.0, dt_s], [0.0, 0.0, 1.0]])
    h = np.array([[1.0, 0.0, 0.0]])
    target = np.poly([p, p, p])[1:]

    def coefficients(k: np.ndarray) -> np.ndarray:
        return np.poly((np.eye(3) - k.reshape(3, 1) @ h) @ transition)[1:]

    base = coefficients(np.zeros(3))
    basis = np.column_stack([coefficients(e) - base for e in np.eye(3)])
    k = np.linalg.solve(basis, target - base)
    return float(k[0]), float(k[1]), float(k[2])


@kernel
def _sample(truth, noise, coef, state, first, dt_s, out):
    """One DAQ sample of every channel into ``out`` (see the module docstring for the chain)."""
    inv_dt = 1.0 / dt_s
    for i in range(coef.shape[0]):
        kind = coef[i, _KIND]
        if kind == _MEASURED:
            y = truth[int(coef[i, _SOURCE])] + coef[i, _NOISE_STD] * noise[i]
            if first:
                state[i, 0] = y
            else:
                state[i, 0] = coef[i, _LAG_A] * state[i, 0] + coef[i, _LAG_B0] * y + coef[i, _LAG_B1] * state[i, 6]
            state[i, 6] = y
            y = state[i, 0]
            lsb = coef[i, _LSB]
            if lsb > 0.0:
                origin = coef[i, _ORIGIN]
                code = (y - origin) / lsb + 0.5
                # beyond 2**52 a double is an integer already, and inf or NaN pass through
                if abs(code) < 4.5e15:
                    code = float(math.floor(code))
                top = coef[i, _TOP_CODE]
                if top > 0.0:
                    if code < 0.0:
                        code = 0.0
                    elif code > top:
                        code = top
                y = origin + code * lsb
            state[i, 2] = y
            if first:
                state[i, 1] = y
            else:
                state[i, 1] += coef[i, _ALPHA_LP] * (y - state[i, 1])
            out[i] = state[i, 1]
        elif kind == _DIFFERENCE:
            # of a transducer's quantised value (velocity) or of an earlier difference's output
            src = int(coef[i, _SOURCE])
            y = state[src, 2] if coef[src, _KIND] == _MEASURED else state[src, 0]
            if first:
                state[i, 0] = 0.0
            else:
                state[i, 0] += coef[i, _ALPHA_LP] * ((y - state[i, 1]) * inv_dt - state[i, 0])
            state[i, 1] = y
            out[i] = state[i, 0]
        else:
            # the observer of transducer `src`; its estimates live in that transducer's row
            src = int(coef[i, _SOURCE])
            if coef[i, _ADVANCE] != 0.0:
                y = state[src, 2]
                if first:
                    state[src, 3] = y
                    state[src, 4] = 0.0
                    state[src, 5] = 0.0
                else:
                    a = state[src, 5]
                    v = state[src, 4] + dt_s * a
                    x = state[src, 3] + dt_s * state[src, 4] + 0.5 * dt_s * dt_s * a
                    r = y - x
                    state[src, 3] = x + coef[i, _GAIN_X] * r
                    state[src, 4] = v + coef[i, _GAIN_V] * r
                    state[src, 5] = a + coef[i, _GAIN_A] * r
            out[i] = state[src, 3 + int(coef[i, _ORDER])]


class DataAcquisition:
    """The measurement chain of one rig: ``sample(truth)`` gives the readings of one tick.

    ``transducers`` and ``derived`` together name every signal, in ``signal_names``
    order (the bench's state message order). ``seed`` seeds the transducer noise.
    """

    def __init__(self, signal_names: Sequence[str], transducers: Sequence[Transducer],
                 derived: Sequence[DerivedChannel] = (), *, dt_s: float, seed: int) -> None:
        self.signal_names = tuple(signal_names)
        self._dt = float(dt_s)
        self._seed = int(seed)
        self.configure(transducers, derived)
        self.reset()

    def configure(self, transducers: Sequence[Transducer], derived: Sequence[DerivedChannel] = ()) -> None:
        """New coefficients (a run-time parameter change); the filters keep their state."""
        every_channel: tuple[Transducer | DerivedChannel, ...] = (*transducers, *derived)
        channels = {c.name: c for c in every_channel}
        missing = [name for name in self.signal_names if name not in channels]
        extra = sorted(set(channels) - set(self.signal_names))
        if missing or extra or len(channels) != len(transducers) + len(derived):
            raise ValueError(
                f"instruments: the channels must name each signal once; missing {missing}, "
                f"not signals {extra}, of {list(self.signal_names)}"
            )
        row_of = {name: i for i, name in enumerate(self.signal_names)}
        coef = np.zeros((len(self.signal_names), _COLUMNS))
        for t in transducers:
            for what in ("noise_std", "lsb", "bandwidth_hz", "lowpass_hz"):
                value = getattr(t, what)
                if not (math.isfinite(value) and value >= 0.0):
                    raise ValueError(f"instruments: {t.name}.{what} must be finite and >= 0, got {value!r}")
            row = coef[row_of[t.name]]
            row[_KIND], row[_SOURCE], row[_NOISE_STD] = _MEASURED, t.truth_index, t.noise_std
            row[_LAG_A], row[_LAG_B0], row[_LAG_B1] = analog_lag_coefficients(t.bandwidth_hz, self._dt)
            row[_ALPHA_LP] = _alpha(t.lowpass_hz, self._dt)
            row[_LSB], row[_ORIGIN], row[_TOP_CODE] = t.lsb, t.origin, max(t.codes - 1, 0)
        observer_bandwidth: dict[str, float] = {}
        for d in derived:
            source = channels.get(d.source)
            if d.method not in DERIVATION_METHODS:
                raise ValueError(f"instruments: {d.name}: method {d.method!r} is not one of "
                                 f"{', '.join(DERIVATION_METHODS)}")
            if d.order not in (1, 2):
                raise ValueError(f"instruments: {d.name}: order must be 1 or 2, got {d.order!r}")
            if source is None or row_of[d.source] > row_of[d.name]:
                raise ValueError(f"instruments: {d.name} is computed from {d.source!r}, "
                                 f"which must be a channel before it")
            if not (math.isfinite(d.bandwidth_hz) and d.bandwidth_hz >= 0.0):
                raise ValueError(f"instruments: {d.name}.bandwidth_hz must be finite and >= 0, got {d.bandwidth_hz!r}")
            row = coef[row_of[d.name]]
            row[_SOURCE], row[_ORDER] = row_of[d.source], d.order
            if d.method == "difference":
                row[_KIND], row[_ALPHA_LP] = _DIFFERENCE, _alpha(d.bandwidth_hz, self._dt)
                continue
            if not isinstance(source, Transducer):
                raise ValueError(f"instruments: {d.name}: an observer observes a transducer, not {d.source!r}")
            bandwidth = observer_bandwidth.setdefault(d.source, d.bandwidth_hz)
            if bandwidth != d.bandwidth_hz:
                raise ValueError(f"instruments: the observer of {d.source!r} has one bandwidth, got {bandwidth!r} "
                                 f"and {d.bandwidth_hz!r}")
            row[_KIND] = _OBSERVER
            # the first channel of an observer advances it, the others read it
            row[_ADVANCE] = 1.0 if sum(1 for e in derived if e.method == "observer" and e.source == d.source
                                       and row_of[e.name] < row_of[d.name]) == 0 else 0.0
            row[_GAIN_X], row[_GAIN_V], row[_GAIN_A] = observer_gains(d.bandwidth_hz, self._dt)
        self._coef = coef
        self._noisy_rows = [i for i in range(len(coef)) if coef[i, _KIND] == _MEASURED and coef[i, _NOISE_STD] > 0.0]
        self.transducers = tuple(transducers)
        self.derived = tuple(derived)

    def reset(self, seed: int | None = None) -> None:
        """Filters back to 'not yet sampled', the noise generator re-seeded."""
        if seed is not None:
            self._seed = int(seed)
        self._state = np.zeros((len(self.signal_names), _STATE_COLUMNS))
        self._first = True
        self._rng = np.random.default_rng(self._seed)
        self._noise_block = np.zeros((0, len(self.signal_names)))
        self._noise_pos = 0
        self._out = np.zeros(len(self.signal_names))
        self._zeros = np.zeros(len(self.signal_names))

    def sample(self, truth: np.ndarray) -> list[float]:
        """The readings of one tick from the true values (float64 array in the model's truth order)."""
        if self._noisy_rows:
            if self._noise_pos >= len(self._noise_block):
                block = np.zeros((_NOISE_BLOCK, len(self.signal_names)))
                block[:, self._noisy_rows] = self._rng.standard_normal((_NOISE_BLOCK, len(self._noisy_rows)))
                self._noise_block = block
                self._noise_pos = 0
            noise = self._noise_block[self._noise_pos]
            self._noise_pos += 1
        else:
            noise = self._zeros
        _sample(truth, noise, self._coef, self._state, self._first, self._dt, self._out)
        self._first = False
        return self._out.tolist()
