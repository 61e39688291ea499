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

"""FAT-based adaptive multiple-surface sliding control of Huang & Tsai (2008), sec. III.

A. C. Huang, Y. C. Tsai, *FAT based adaptive controller design for pressure-sensor free
pneumatic servo systems*, Proc. 7th World Congress on Intelligent Control and
Automation (WCICA 2008), Chongqing (``shared/seeds/huang_tsai_2008_fat_amssc_pneumatic.txt``).
Equation numbers are the paper's; the full documentation (every parameter, the
retuning, the comparison with Fig. 2) is ``docs/controllers/huang2008_fat_amssc.md``.

Design model (eqs 1-2)
----------------------
The pneumatic servo y1' = y2, y2' = f2 + g2 y3, y3' = f3 + g3 u (y3 = P1A1 - P2A2) is
re-written without the chamber pressures by taking the controller's own integral of
its output as the third state (eq. 2)::

    x1 = y1,  x2 = y2,  x3 = int(u dt):   x1' = x2,  x2' = F(t) + G(t) x3,  x3' = u

F(t) and G(t) are unknown, time-varying, "mismatched" uncertainties (they involve the
payload M(t), friction and the pneumatic dynamics). The law reads the position and
the velocity only: no pressure, no acceleration.

Control law (eqs 3-6, 10, 17)
-----------------------------
::

    s1 = x1 - x1d,  x2d = x1d' - k1 s1                                             (3)
    s2 = x2 - x2d,  G = GN + GV,  GN = c - GV_hat  (so GN + GV_hat = c)            (4a-4c)
    x3d = (-F_hat + x2d' - k2 s2) / c,   x2d' = x1d'' - k1 (x2 - x1d')
    s3 = x3 - x3d,  x3d' = x3dk - x3du                                               (5)
    x3dk = [-F_hat' + x1d''' + (k1 + k2) x1d'' - k1 k2 (x2 - x1d')] / c   (computable)
    x3du = (k1 + k2) x2' / c                        (needs the acceleration: unknown)
    u = x3dk - x3du_hat - k3 s3                                                      (6)

Function approximation (FAT): F_hat = wF^T z, GV_hat = wg^T z, x3du_hat = w3^T z with the
7-term Fourier basis z(t) = [1, cos wt, sin wt, cos 2wt, sin 2wt, cos 3wt, sin 3wt]
(the paper: "finite-term Fourier series", nF = ng = n3du = 7; its w is not given:
``basis_frequency_rad_s``). Update laws with sigma-modification::

    w3'  = Q3^-1 (z s3 - sigma3 w3)                                                  (10)
    wF'  = QF^-1 (z s2 - sigma2 wF),   wg' = Qg^-1 (z s2 x3 - sigma2 wg)             (17)

Gains of the paper (sec. IV): QF = Qg = Q3 = 100 I7, [k1, k2, k3] = [1000, 100, 2],
c = 1, [sigma2, sigma3] = [1, 1], initial weights [1, 0, ..., 0].

Implementation choices (1 kHz, zero-order hold; all documented in the docs page)
--------------------------------------------------------------------------------
* The valve input is ``valve_null_voltage_v + output_gain_v * u``, clipped to the
  command limits [0, 10] V. x3 integrates the u that was actually applied (after the
  clip), exactly for the zero-order hold: x3[k+1] = x3[k] + u_applied[k] dt. This is
  the paper's x3 = int(u dt) of the plant's input, and it cannot wind up.
* F_hat' = wF'^T z + wF^T z' uses this tick's update wF' (known, not estimated).
* Euler steps of the update laws with the s2, s3 of this tick.
* With GN = c - GV_hat (the paper's choice) GV_hat cancels from x3d and x3dk: the wg
  update (17) runs and is reported, but it does not change the command.
* The tick is a kernel (``eh_msgs_util.jit``: compiled by numba where it is installed,
  this Python source otherwise, the same floats bit for bit): in CPython the three
  weight updates held the in-process pneumatic bench below 50x real time.

Gains on the bench (docs, sec. "Retuning")
------------------------------------------
The paper's gains (registry name ``fat-amssc-paper``) make the linearised loop unstable
on this plant at 1 kHz (the valve's force-rate gain G is 80..200 m/s^3 per V at the
hold, so G/c is ~150 with c = 1); the hold is then a valve-saturating limit cycle that
happens to stay within 0.5 mm. The bench preset (``fat-amssc``) keeps the law and places
a triple pole of the linearised design model (G/c = 0.5, p = 60 rad/s), makes QF small
enough for F_hat to carry the x3 mismatch (on the real plant F_hat ~ -c x3 after the
move), shrinks sigma2 for a small hold offset, and takes a basis period of 1000 s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Mapping
from typing import Any

import numpy as np

from eh_msgs_util.jit import kernel
from eh_msgs_util.params import check_less, check_within, param, validate_fields

from .base import ControlLaw, LawParameters, ReferenceSample

__all__ = [
    "Huang2008Params",
    "Huang2008FatAmsscLaw",
    "fourier_basis",
    "PAPER_GAINS",
    "estimate_names",
]

#: Gains of the paper, sec. IV.
PAPER_GAINS = {
    "k1_per_s": 1000.0,
    "k2_per_s": 100.0,
    "k3_per_s": 2.0,
    "c_gain": 1.0,
    "q_f": 100.0,
    "q_g": 100.0,
    "q_3": 100.0,
    "sigma_2": 1.0,
    "sigma_3": 1.0,
}


def _first_unit(n: int) -> tuple[float, ...]:
    return (1.0,) + (0.0,) * (n - 1)


_INITIAL_WEIGHTS = ("initial_weights_f", "initial_weights_g", "initial_weights_3")


@dataclass(frozen=True)
class Huang2008Params(LawParameters):
    """Configuration of :class:`Huang2008FatAmsscLaw`; defaults are the paper's sec. IV values.

    The basis frequency (not given in the paper) defaults to 2 pi / 1000 s: a period long
    against the 50 s experiment, so that over a run the basis spans slowly varying
    functions (a constant, slopes, curvature) and weights learnt during the move keep
    their meaning during the hold (docs: ω = 2π/50 s makes the hold error wander).
    Build with :meth:`from_mapping` (flat mapping, e.g. a ROS 2 parameter file);
    unknown names, wrong types and bad ranges raise ``ValueError`` naming the parameter.

    Units: u is a pure number (the valve gets ``valve_null_voltage_v + output_gain_v u``),
    so x3 = int(u dt) is in s and G, c in m/s^3 (eq. 2).

    Start-up only (``runtime=False``): the basis (its size and frequency: the weights are
    its coefficients), the initial weights and the command's name. The gains, the
    update laws' rates, the output mapping and its limits may change while running.
    """

    # --- sliding surfaces (eqs 3-6) ---------------------------------------------------
    k1_per_s: float = param(1000.0, 0.0, lo_open=True, doc="k1 of x2d = x1d' - k1 s1 (eq. 3)")
    k2_per_s: float = param(100.0, 0.0, lo_open=True, doc="k2 of x3d (eq. 4c)")
    k3_per_s: float = param(2.0, 0.0, lo_open=True, doc="k3 of u (eq. 6)")
    c_gain: float = param(1.0, 0.0, lo_open=True, unit="m/s^3", doc="c = GN + GV_hat, nominal input gain of eq. (2)")
    # --- FAT and update laws (eqs 10, 17) ------------------------------------------------
    fourier_terms: int = param(7, 1, unit="1", runtime=False, doc="basis size 1 + 2 * harmonics (odd)")
    basis_frequency_rad_s: float = param(2.0 * math.pi / 1000.0, 0.0, lo_open=True, runtime=False,
                                         doc="w of the Fourier basis (not in the paper)")
    q_f: float = param(100.0, 0.0, lo_open=True, unit="s^2", doc="QF = q_f I (eq. 17)")
    q_g: float = param(100.0, 0.0, lo_open=True, unit="s^4", doc="Qg = q_g I (eq. 17)")
    q_3: float = param(100.0, 0.0, lo_open=True, unit="s^2", doc="Q3 = q_3 I (eq. 10)")
    sigma_2: float = param(1.0, 0.0, unit="s (wF law), s^3 (wg law)", doc="sigma-modification of wF, wg (eq. 17)")
    sigma_3: float = param(1.0, 0.0, unit="s", doc="sigma-modification of w3 (eq. 10)")
    initial_weights_f: tuple[float, ...] = param(_first_unit(7), -math.inf, math.inf, unit="m/s^2", runtime=False,
                                                 doc="wF(0), fourier_terms entries")
    initial_weights_g: tuple[float, ...] = param(_first_unit(7), -math.inf, math.inf, unit="m/s^3", runtime=False,
                                                 doc="wg(0), fourier_terms entries")
    initial_weights_3: tuple[float, ...] = param(_first_unit(7), -math.inf, math.inf, unit="1", runtime=False,
                                                 doc="w3du(0), fourier_terms entries")
    adaptation: bool = param(True, doc="false: all weights frozen at their current values")
    # --- output to the valve ----------------------------------------------------------------
    valve_null_voltage_v: float = param(5.0, -math.inf, math.inf,
                                        doc="nominal closed centre of the valve, in [command_min_v, command_max_v]")
    output_gain_v: float = param(1.0, 0.0, lo_open=True, doc="valve volts per unit of u")
    command_min_v: float = param(0.0, -math.inf, math.inf, doc="lower limit of the valve input")
    command_max_v: float = param(10.0, -math.inf, math.inf, doc="upper limit of the valve input")
    # the bench's name of the command it drives (the law is model-free: any actuator whose
    # input moves the piston one way above the null and the other way below it)
    command_name: str = param("valve_voltage_V", runtime=False, doc="name of the command signal (the bench's)")

    def __post_init__(self) -> None:
        validate_fields(self)
        n = self.fourier_terms
        if n % 2 == 0:
            raise ValueError(
                f"parameter 'fourier_terms' = {n!r} out of range: must be odd and >= 1 (1 + 2 * harmonics)"
            )
        for name in _INITIAL_WEIGHTS:
            if len(getattr(self, name)) != n:
                raise ValueError(
                    f"parameter {name!r}: expected {n} numbers (fourier_terms), got {len(getattr(self, name))}"
                )
        check_less("command_min_v", self.command_min_v, "command_max_v", self.command_max_v)
        check_within("valve_null_voltage_v", self.valve_null_voltage_v,
                     "command_min_v", self.command_min_v, "command_max_v", self.command_max_v)

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]) -> Huang2008Params:
        # a basis size given without initial weights: the paper's [1, 0, ..., 0] of that size
        n = mapping.get("fourier_terms") if isinstance(mapping, Mapping) else None
        if isinstance(n, int) and not isinstance(n, bool) and n >= 1:
            mapping = {**{name: _first_unit(n) for name in _INITIAL_WEIGHTS}, **mapping}
        return super().from_mapping(mapping)


@kernel
def fourier_basis_into(t_s: float, omega_rad_s: float, z: np.ndarray, dz: np.ndarray) -> None:
    """z(t) and z'(t) into ``z``, ``dz`` (their length is the basis size): see :func:`fourier_basis`."""
    wt = omega_rad_s * t_s
    c1 = math.cos(wt)
    s1 = math.sin(wt)
    z[0] = 1.0
    dz[0] = 0.0
    c = 1.0
    s = 0.0
    for j in range(1, (z.shape[0] - 1) // 2 + 1):
        c, s = c * c1 - s * s1, s * c1 + c * s1
        w = j * omega_rad_s
        z[2 * j - 1] = c
        z[2 * j] = s
        dz[2 * j - 1] = -w * s
        dz[2 * j] = w * c


def fourier_basis(t_s: float, omega_rad_s: float, n_terms: int) -> tuple[list[float], list[float]]:
    """(z(t), z'(t)): [1, cos wt, sin wt, cos 2wt, sin 2wt, ...] (n_terms entries) and its time derivative.

    Harmonics by the angle-addition recurrence from one cos/sin pair.
    """
    z = np.empty(n_terms)
    dz = np.empty(n_terms)
    fourier_basis_into(t_s, omega_rad_s, z, dz)
    return z.tolist(), dz.tolist()


# Where the tick kernel finds its constants (``_derive``) and keeps its state.
_K1, _K2, _K3, _C, _INV_QF, _INV_QG, _INV_Q3, _SIGMA2, _SIGMA3, _NULL, _GAIN, _LO, _HI, _OMEGA = range(14)
_X3, _S1, _S2, _S3, _U = range(5)


@kernel
def _tick(t_s: float, x1: float, x2: float, xd: float, vd: float, ad: float, jd: float, dt_s: float,
          constants: np.ndarray, adaptation: bool, estimates: np.ndarray, state: np.ndarray) -> float:
    """One tick (steps 1-5 of :class:`Huang2008FatAmsscLaw`): the valve input.

    ``estimates`` holds wF, wg, w3 (n entries each), then F_hat, GV_hat, x3du_hat;
    ``state`` x3, s1, s2, s3, u. Both are updated in place, unless u is not finite:
    then that u is returned and nothing is changed.
    """
    n = (estimates.shape[0] - 3) // 3
    k1 = constants[_K1]
    k2 = constants[_K2]
    k3 = constants[_K3]
    c = constants[_C]
    z = np.empty(n)
    dz = np.empty(n)
    fourier_basis_into(t_s, constants[_OMEGA], z, dz)
    f_hat = 0.0
    g_hat = 0.0
    x3du_hat = 0.0
    for i in range(n):
        f_hat += estimates[i] * z[i]
        g_hat += estimates[n + i] * z[i]
        x3du_hat += estimates[2 * n + i] * z[i]
    x3 = state[_X3]

    # --- surfaces, eqs (3)-(5) ------------------------------------------------------
    s1 = x1 - xd
    x2d = vd - k1 * s1
    s2 = x2 - x2d
    dx2d = ad - k1 * (x2 - vd)                # x2d' without the acceleration
    x3d = (-f_hat + dx2d - k2 * s2) / c       # eq. (4c): GN + GV_hat = c
    s3 = x3 - x3d

    # --- F_hat' = wF'^T z + wF^T z', with this tick's update (17) ---------------------------
    qf = constants[_INV_QF]
    sg2 = constants[_SIGMA2]
    df_hat = 0.0
    if adaptation:
        for i in range(n):
            df_hat += qf * (z[i] * s2 - sg2 * estimates[i]) * z[i] + estimates[i] * dz[i]
    else:
        for i in range(n):
            df_hat += estimates[i] * dz[i]

    # --- control law (6) -----------------------------------------------------------------
    x3dk = (-df_hat + jd + (k1 + k2) * ad - k1 * k2 * (x2 - vd)) / c
    u = x3dk - x3du_hat - k3 * s3
    if not math.isfinite(u):
        return u
    null = constants[_NULL]
    gain = constants[_GAIN]
    command = null + gain * u
    if command > constants[_HI]:
        command = constants[_HI]
    elif command < constants[_LO]:
        command = constants[_LO]
    u_applied = (command - null) / gain

    # --- commit: x3 of the applied u, Euler steps of the update laws (10), (17) --------------
    state[_X3] = x3 + u_applied * dt_s
    if adaptation:
        qg = constants[_INV_QG]
        q3 = constants[_INV_Q3]
        sg3 = constants[_SIGMA3]
        s2x3 = s2 * x3
        for i in range(n):
            wfi = estimates[i]
            wgi = estimates[n + i]
            w3i = estimates[2 * n + i]
            estimates[i] = wfi + dt_s * (qf * (z[i] * s2 - sg2 * wfi))                # (17)
            estimates[n + i] = wgi + dt_s * (qg * (z[i] * s2x3 - sg2 * wgi))          # (17)
            estimates[2 * n + i] = w3i + dt_s * (q3 * (z[i] * s3 - sg3 * w3i))        # (10)
    estimates[3 * n] = f_hat
    estimates[3 * n + 1] = g_hat
    estimates[3 * n + 2] = x3du_hat
    state[_S1] = s1
    state[_S2] = s2
    state[_S3] = s3
    state[_U] = u
    return command


def estimate_names(n_terms: int = 7) -> tuple[str, ...]:
    """Names of the estimates: the three weight vectors, then the approximated functions."""
    return (
        tuple(f"wF_{i}" for i in range(n_terms))
        + tuple(f"wG_{i}" for i in range(n_terms))
        + tuple(f"w3_{i}" for i in range(n_terms))
        + ("F_hat", "GV_hat", "x3du_hat")
    )


class Huang2008FatAmsscLaw(ControlLaw[Huang2008Params]):
    """Huang & Tsai (2008) FAT-based AMSSC position control of a pneumatic cylinder without pressure feedback.

    ``update`` reads x and v measured at t_k and returns the valve voltage held over
    [t_k, t_k + dt]. One tick:

    1. basis z(t_k), z'(t_k); F_hat = wF^T z, GV_hat = wg^T z, x3du_hat = w3^T z;
    2. s1, x2d, s2 (eq. 3), x2d', x3d (eq. 4c with GN = c - GV_hat), s3 (eq. 5);
    3. update rates (10), (17); F_hat' = wF'^T z + wF^T z';
    4. x3dk and u = x3dk - x3du_hat - k3 s3 (eq. 6); valve input null + gain u, clipped;
    5. commit: x3 += u_applied dt, weights += dt * rates (Euler).

    ``estimates()`` returns the 3 x 7 weights (wF_i, wG_i, w3_i) and the approximated
    functions F_hat, GV_hat, x3du_hat of the last tick. ``estimate_bounds()`` is empty:
    sigma-modification gives uniform ultimate boundedness, not a priori bounds.
    """

    name = "huang2008_fat_amssc"
    required_signals = ("x_m", "v_m_s")
    command_name = "valve_voltage_V"
    command_limits = (0.0, 10.0)

    params_class = Huang2008Params

    def _derive(self) -> None:
        """Every constant ``update`` uses: the gains, the update laws' 1/Q and sigma, the valve output."""
        p = self.params
        self.command_limits = (p.command_min_v, p.command_max_v)
        self.command_name = p.command_name
        self._n = p.fourier_terms
        self.estimate_names = estimate_names(self._n)
        self._adaptation = p.adaptation
        self._constants = np.array([
            p.k1_per_s, p.k2_per_s, p.k3_per_s, p.c_gain, 1.0 / p.q_f, 1.0 / p.q_g, 1.0 / p.q_3,
            p.sigma_2, p.sigma_3, p.valve_null_voltage_v, p.output_gain_v, p.command_min_v, p.command_max_v,
            p.basis_frequency_rad_s,
        ])

    # ------------------------------------------------------------------ contract
    def reset(self) -> None:
        p = self.params
        z, _ = fourier_basis(0.0, p.basis_frequency_rad_s, self._n)
        weights = (p.initial_weights_f, p.initial_weights_g, p.initial_weights_3)
        self._estimates = np.array([*weights[0], *weights[1], *weights[2], *(_dot(w, z) for w in weights)])
        #: x3, then the last tick's surfaces and requested (unclipped) u, for diagnostics
        self._state = np.zeros(5)

    def estimate_values(self) -> tuple[float, ...]:
        """The weights wF, wg, w3 and F_hat, GV_hat, x3du_hat of the last tick (:func:`estimate_names`)."""
        return tuple(self._estimates.tolist())

    @property
    def x3(self) -> float:
        """The controller's third state x3 = int(u dt) (eq. 2)."""
        return float(self._state[_X3])

    @property
    def last_s(self) -> tuple[float, float, float]:
        """The last tick's surfaces s1, s2, s3 (eqs 3, 5)."""
        return float(self._state[_S1]), float(self._state[_S2]), float(self._state[_S3])

    @property
    def last_u(self) -> float:
        """The last tick's requested u, before the valve's limits."""
        return float(self._state[_U])

    def update(self, t_s: float, signals: Mapping[str, float], ref: ReferenceSample, dt_s: float) -> float:
        x1, x2 = self._position_and_velocity(signals)
        if not (dt_s > 0.0 and math.isfinite(dt_s)):
            raise ValueError(f"{self.name}: dt_s must be finite and > 0, got {dt_s!r}")
        command = float(_tick(t_s, x1, x2, ref.xd, ref.xd_dot, ref.xd_ddot, ref.xd_dddot, dt_s,
                              self._constants, self._adaptation, self._estimates, self._state))
        if not math.isfinite(command):
            raise ValueError(f"{self.name}: the command is not finite (u = {command!r}) for signals {dict(signals)!r}")
        return command


def _dot(a, b) -> float:
    total = 0.0
    for x, y in zip(a, b):
        total += x * y
    return total
