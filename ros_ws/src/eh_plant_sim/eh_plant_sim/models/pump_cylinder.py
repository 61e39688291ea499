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

"""Pump-controlled closed-circuit cylinder (Wang et al. 2022, Processes 10:1674).

Pure Python (no rclpy); the physics of a step is a compiled kernel (``eh_msgs_util.jit``).
Equation numbers refer to the paper
(``seeds/wang_2022_pump_control_backstepping_deadzone.txt``); the origin of every
number and every interpretation: ``docs/plants/pump_cylinder.md``.

State (7): piston position x (0 = mid-stroke = the paper's working point 82.06 mm),
velocity v, chamber pressures pA, pB (absolute, Pa), motor speed w (rad/s), the
seal's bristle deflection z (m), and the strip's entry-thickness force F_h (N),
held over a tick.

Signal chain, richer than the paper's reduced model (eqs 1-10):

* System dead-zone, eq. (39), between the command and the motor. Interpretation
  (docs): the command v is read in millivolts, the dead-zone output is the motor
  speed set-point n* in r/min, so br, bl are in mV and mr, ml in (r/min)/mV::

      n* = mr (v - br)   v >= br;     0   bl < v < br;     ml (v - bl)   v <= bl

  (0.1364 (r/min)/mV = 136.4 r/min per volt, ~0.7 of Table 1's Km = 200 (r/min)/V,
  eq. 1), saturated at +-motor_max_speed_rpm.
* Servo motor with its speed loop: first-order lag  dw/dt = (w* - w)/T_m, integrated
  exactly (w* = n* 2 pi/60 is constant over a tick: zero-order hold).
* Fixed-displacement pump, eq. (2): Q_p = D_p w (D_p per radian), internal leakage
  C_ip (pA - pB) across the pump, external leakage C_ep (p_i - p_acc) from each
  port to the case drain, which returns to the low-pressure accumulator.
* Symmetric cylinder, eq. (3), chamber volumes V_A0 + A x and V_B0 - A x, internal
  leakage C_ic (pA - pB), external leakage C_ec (p_i - p_acc)::

      dpA/dt = be/(V_A0 + A x) ( Q_p - A v - C_i (pA - pB) - C_e (pA - p_acc) + q_mA - q_rA)
      dpB/dt = be/(V_B0 - A x) (-Q_p + A v + C_i (pA - pB) - C_e (pB - p_acc) + q_mB - q_rB)

  C_i = C_ip + C_ic, C_e = C_ep + C_ec; the paper's total Ct = C_ic + C_ec/2 + C_ip
  + C_ep/2 (below eq. 6) is what the reduced model (4) keeps.
* Make-up check valves from the accumulator (p_acc, ideal gas-charged source)::

      q_m = G_m * ramp(p_acc - p_crack - p)

  and relief valves to the accumulator, full flow ``relief_rated_flow`` at
  ``relief_pressure_pa`` (the hard maximum), cracking ``relief_override_pa`` lower::

      q_r = G_r * ramp(p - (p_relief - p_override)),   G_r = q_rated / p_override

  ramp(y) = 0 (y <= 0), y^2/(2 delta) (0 < y < delta), y - delta/2 (y >= delta):
  a C1 corner of width delta = ``valve_smoothing_pa`` so that RK4 keeps its order.
* Load, eq. (5), with seal friction F_f in place of the paper's viscous B_c v::

      m a = A (pA - pB) - K x - d(t) - F_f
      F_f = sigma0 z + sigma1 dz/dt + sigma2 v,   dz/dt = v - sigma0 |v| z / g(v)   (LuGre)
      g(v) = F_c + (F_s - F_c) exp(-(v/v_s)^2),   sigma2 = B_c of Table 1

  (``friction.lugre``). d(t) is the load the roll gap puts on the cylinder:
  Table 1's constant d (4e4 N, the roll and tooling weight) plus the rolling-force
  disturbance of the strip in the gap (the application of the paper's rig, a
  lithium-battery pole-strip mill's AGC)::

      d(t) = load_force_n + F_ecc sin(2 pi f_roll t + phi) + F_h(t)

  F_ecc sin(...) the roll eccentricity (once per roll revolution), F_h the entry
  thickness variation: a first-order Gauss-Markov process of std sigma_h and
  correlation time tau_h, discretised exactly at the tick and held over it,
  F_h(k+1) = a F_h(k) + sigma_h sqrt(1 - a^2) xi_k, a = exp(-dt/tau_h), xi_k from
  the plant's own generator (stream ``_ROLL_STREAM`` of ``seed``, apart from the
  sensor noise); F_h(0) = 0. The sine is evaluated at the RK4 stage times.
* End stops at +-stroke/2: perfectly inelastic contact (exact clamp), as in the
  valve-cylinder model. In contact the piston is held (v = 0): the seal does not
  slide, so its bristles keep the deflection z they had when the piston stopped
  (LuGre's dz/dt is 0 at v = 0) and the stop takes the rest of the force, sigma0 z
  included; the piston leaves when the net force points inwards. Pressures
  projected onto [cavitation_pressure_pa, relief_pressure_pa] after each sub-step
  (ideal valves beyond their rating).

Instruments (``instruments.DataAcquisition``, built from the parameters): the rig
(the AGC of sec. 5) measures the piston position only, with its displacement
sensor (an encoder: noise, then counts of ``position_resolution_m``); velocity and
acceleration are the DAQ's tracking observer of that position (one bandwidth
``observer_bandwidth_hz``); the two chamber pressures through a unipolar A/D
converter; the motor speed is the servo drive's speed feedback. ``measure()`` is one
sample of the DAQ: call it once per tick.

Integration. The hydraulic natural frequency is
w_h = sqrt(be A^2 (1/V_A + 1/V_B)/m + K/m) ~ 8.56e3 rad/s at mid-stroke (the
paper's 4 be A^2/(Vt m) for V_A = V_B = Vt/2), 1.3e4 rad/s at the end stops: a
fixed 1 ms explicit step (h w_h ~ 8.6) is unstable. One ``step`` takes n equal
classical-RK4 sub-steps of (x, v, pA, pB, z), n the smallest with
h <= integrator_max_substep_s and h * lambda <= STIFFNESS_STEP_FACTOR, lambda the
largest local eigenvalue estimate of the hydraulics (w_h and the pressure-relaxation
rates be (C_i + C_e + G_m + G_r)/V), and h * lambda_f <= FRICTION_STEP_FACTOR for the
seal (``friction.lugre_rate``); the motor speed enters exactly at the RK4 stage times.
Tested against scipy's LSODA at rtol 1e-11 (tests/test_pump_cylinder_model.py), and
compiled against pure Python bit for bit (tests/test_compiled_pump_cylinder.py); cost
from :func:`benchmark`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from eh_msgs_util.jit import COMPILED, kernel
from eh_msgs_util import params as _params
from eh_msgs_util.params import param

from ..instruments import DerivedChannel, Transducer
from .base import DAQ_SAMPLE_PERIOD_S, PlantModel, PlantParameters
from .friction import check_lugre_parameters, lugre, lugre_rate
from .integration import end_stop, substep_count, within
from .timing import best_time, tick_rates, tick_timings

__all__ = ["PumpCylinderParams", "PumpCylinderModel", "dead_zone_rpm", "benchmark", "RPM_TO_RAD_S",
           "DAQ_SAMPLE_PERIOD_S", "TRUTH_NAMES"]

RPM_TO_RAD_S = 2.0 * math.pi / 60.0
#: RK4 sub-step bound h * lambda_h <= this for the hydraulic modes (9 sub-steps per 1 ms
#: tick at mid-stroke). RK4's stability limit on the imaginary axis is 2.83; at 1.0 its
#: amplitude error on the hydraulic mode is ~1/144 per sub-step (|R(i y)| = 1 - y^6/144
#: + ...). Measured against scipy (LSODA, rtol 1e-11) on a 1 s run through the dead-zone
#: with the make-up valve opening and the seal sliding both ways: max position error
#: 0.08 nm, pressure 13 Pa (0.5: 0.005 nm, 1.0 Pa; 2.0: 0.5 nm, 98 Pa), against a
#: 100 nm sensor resolution and a 381 Pa LSB.
STIFFNESS_STEP_FACTOR = 1.0
#: The same bound for the seal friction's modes (``lugre_rate``): dissipative, so a looser
#: one (as on the other benches). With the preset's seal it never binds here.
FRICTION_STEP_FACTOR = 2.0
#: Stream of the plant's seed that drives the entry-thickness force (the sensor noise
#: is the DAQ's own stream, the faults' another): "roll".
_ROLL_STREAM = 0x726F6C6C
#: Entry-thickness draws are made in blocks of this many ticks (the same sequence per seed).
_DRAW_BLOCK = 256

# State vector (float64), in this order.
_X, _V, _PA, _PB, _W, _Z, _FH = range(7)
_STATE_SIZE = 7
# Kernel constants (float64 vector, built by PumpCylinderModel._derive).
(_A, _INV_M, _K, _LOAD, _BE, _VA0, _VB0, _DP, _CI, _CE, _PACC, _P_MAKEUP, _G_MAKEUP, _P_CRACK, _G_RELIEF,
 _DL, _XMAX, _P_MIN, _P_MAX, _T_MOTOR, _FC, _FS, _VS, _SIGMA0, _SIGMA1, _SIGMA2, _ECC, _OMEGA_ROLL, _PHASE,
 _FH_STD, _FH_TAU, _BE_A2, _LAM_VALVES, _H_MAX, _STEP_FACTOR, _FRICTION_FACTOR) = range(36)
_CONSTANTS_SIZE = 36
#: truth_values() order: the measured quantities (signal_names), then the extras.
TRUTH_NAMES = ("x_m", "v_m_s", "a_m_s2", "pa_pa", "pb_pa", "motor_speed_rad_s", "load_force_n",
               "friction_force_n", "bristle_deflection_m")
_T_X, _T_V, _T_A, _T_PA, _T_PB, _T_W, _T_LOAD, _T_FRICTION, _T_Z = range(9)


def dead_zone_rpm(v_mv: float, br_mv: float, bl_mv: float, mr: float, ml: float) -> float:
    """Eq. (39): dead-zone output (motor speed set-point, r/min) of the command v in mV."""
    if v_mv >= br_mv:
        return mr * (v_mv - br_mv)
    if v_mv <= bl_mv:
        return ml * (v_mv - bl_mv)
    return 0.0


# ------------------------------------------------------------------ kernels
@kernel
def _ramp(y, dl):
    """The valves' C1 ramp: 0 (y <= 0), y^2/(2 dl) (0 < y < dl), y - dl/2 (y >= dl)."""
    if y <= 0.0:
        return 0.0
    if y < dl:
        return y * y / (2.0 * dl)
    return y - 0.5 * dl


@kernel
def _load_force(fh, t, c):
    """d(t) = load_force_n + F_h + F_ecc sin(2 pi f_roll t + phi): the roll gap's load at time t."""
    d = c[_LOAD] + fh
    if c[_ECC] != 0.0:
        d += c[_ECC] * math.sin(c[_OMEGA_ROLL] * t + c[_PHASE])
    return d


@kernel
def _force_balance(x, v, pa, pb, z, load, c):
    """(a, F_f, dz/dt): eq. (5) with LuGre seal friction; no outward acceleration in end-stop contact."""
    f, dz = lugre(v, z, c[_FC], c[_FS], c[_VS], c[_SIGMA0], c[_SIGMA1], c[_SIGMA2])
    a = (c[_A] * (pa - pb) - c[_K] * x - load - f) * c[_INV_M]
    xmax = c[_XMAX]
    if x >= xmax:
        if a > 0.0:
            a = 0.0
    elif x <= -xmax:
        if a < 0.0:
            a = 0.0
    return a, f, dz


@kernel
def _rhs(x, v, pa, pb, z, w, load, c):
    """(dx, dv, dpA, dpB, dz)/dt at one state, motor speed w and load d: eqs (2), (3), (5) and the valves."""
    a, _, dz = _force_balance(x, v, pa, pb, z, load, c)
    xmax = c[_XMAX]
    xc = xmax if x > xmax else (-xmax if x < -xmax else x)  # the volumes stop at the stops
    dl = c[_DL]
    # make-up check valves (into the chamber) and relief valves (out of it)
    qa = c[_G_MAKEUP] * _ramp(c[_P_MAKEUP] - pa, dl) - c[_G_RELIEF] * _ramp(pa - c[_P_CRACK], dl)
    qb = c[_G_MAKEUP] * _ramp(c[_P_MAKEUP] - pb, dl) - c[_G_RELIEF] * _ramp(pb - c[_P_CRACK], dl)
    # eqs (2)-(3): pump flow, internal leakage and piston flow; external leakage to the accumulator
    q = c[_DP] * w - c[_A] * v - c[_CI] * (pa - pb)
    axc = c[_A] * xc
    dpa = c[_BE] / (c[_VA0] + axc) * (q - c[_CE] * (pa - c[_PACC]) + qa)
    dpb = c[_BE] / (c[_VB0] - axc) * (-q - c[_CE] * (pb - c[_PACC]) + qb)
    return v, a, dpa, dpb, dz


@kernel
def _hydraulic_rate(x, c):
    """Largest eigenvalue estimate (1/s) of the hydraulics at position x.

    max(w_h, be (C_i + C_e + G_m + G_r)/min(V_A, V_B)), w_h = sqrt((be A^2 (1/V_A + 1/V_B) + K)/m).
    """
    xmax = c[_XMAX]
    xc = xmax if x > xmax else (-xmax if x < -xmax else x)
    va = c[_VA0] + c[_A] * xc
    vb = c[_VB0] - c[_A] * xc
    wh = math.sqrt((c[_BE_A2] * (1.0 / va + 1.0 / vb) + c[_K]) * c[_INV_M])
    lam = c[_LAM_VALVES] / (vb if vb < va else va)
    return lam if lam > wh else wh


@kernel
def _step(s, c, w_set, dt, t0, xi):
    """One tick of dt from time t0, motor set-point w_set held: s updated in place; the sub-step count.

    Classical RK4 on (x, v, pA, pB, z) in n equal sub-steps, n the smallest with
    h <= integrator_max_substep_s, h lambda_h <= STIFFNESS_STEP_FACTOR and h lambda_f <=
    FRICTION_STEP_FACTOR (lambda_f: ``lugre_rate`` at the speed the piston may reach
    within the tick, |v| + |a| dt); the motor lag exact at the stage times; end stops
    and pressure limits after each sub-step. Then the entry-thickness force moves to
    its value for the next tick (exact Gauss-Markov update with the draw xi).
    """
    x, v, pa, pb, w, z, fh = s[_X], s[_V], s[_PA], s[_PB], s[_W], s[_Z], s[_FH]
    d0 = _load_force(fh, t0, c)
    a = _force_balance(x, v, pa, pb, z, d0, c)[0]
    lam_f = lugre_rate(abs(v) + abs(a) * dt, c[_FC], c[_FS], c[_VS], c[_SIGMA0], c[_SIGMA1], c[_SIGMA2],
                       c[_INV_M])
    n = substep_count(dt, c[_H_MAX], _hydraulic_rate(x, c), c[_STEP_FACTOR])
    m = substep_count(dt, c[_H_MAX], lam_f, c[_FRICTION_FACTOR])
    if m > n:
        n = m
    h = dt / n
    h2 = 0.5 * h
    h6 = h / 6.0
    f_half = math.exp(-h2 / c[_T_MOTOR])
    f_full = math.exp(-h / c[_T_MOTOR])
    xmax, pmin, pmax = c[_XMAX], c[_P_MIN], c[_P_MAX]
    for j in range(n):
        # the motor speed, exact at t, t + h/2, t + h; the load at the same times
        e = w - w_set
        w_mid = w_set + f_half * e
        w_end = w_set + f_full * e
        d_mid = _load_force(fh, t0 + (j + 0.5) * h, c)
        d_end = _load_force(fh, t0 + (j + 1.0) * h, c)
        k1x, k1v, k1a, k1b, k1z = _rhs(x, v, pa, pb, z, w, d0, c)
        k2x, k2v, k2a, k2b, k2z = _rhs(x + h2 * k1x, v + h2 * k1v, pa + h2 * k1a, pb + h2 * k1b, z + h2 * k1z,
                                       w_mid, d_mid, c)
        k3x, k3v, k3a, k3b, k3z = _rhs(x + h2 * k2x, v + h2 * k2v, pa + h2 * k2a, pb + h2 * k2b, z + h2 * k2z,
                                       w_mid, d_mid, c)
        k4x, k4v, k4a, k4b, k4z = _rhs(x + h * k3x, v + h * k3v, pa + h * k3a, pb + h * k3b, z + h * k3z,
                                       w_end, d_end, c)
        x += h6 * (k1x + 2.0 * (k2x + k3x) + k4x)
        v += h6 * (k1v + 2.0 * (k2v + k3v) + k4v)
        pa += h6 * (k1a + 2.0 * (k2a + k3a) + k4a)
        pb += h6 * (k1b + 2.0 * (k2b + k3b) + k4b)
        z += h6 * (k1z + 2.0 * (k2z + k3z) + k4z)
        w = w_end
        d0 = d_end
        # inelastic end stops: the piston is held, the seal keeps its deflection
        x, v = end_stop(x, v, -xmax, xmax)
        # ideal limits beyond the valves' rating
        pa, _ = within(pa, pmin, pmax)
        pb, _ = within(pb, pmin, pmax)
    # entry thickness: first-order Gauss-Markov, exact over the tick
    decay = math.exp(-dt / c[_FH_TAU])
    s[_X], s[_V], s[_PA], s[_PB], s[_W], s[_Z] = x, v, pa, pb, w, z
    s[_FH] = decay * fh + c[_FH_STD] * math.sqrt(1.0 - decay * decay) * xi
    return n


@kernel
def _truth(s, c, t, out):
    """The true values at time t into out (TRUTH_NAMES order)."""
    load = _load_force(s[_FH], t, c)
    a, f, _ = _force_balance(s[_X], s[_V], s[_PA], s[_PB], s[_Z], load, c)
    out[_T_X] = s[_X]
    out[_T_V] = s[_V]
    out[_T_A] = a
    out[_T_PA] = s[_PA]
    out[_T_PB] = s[_PB]
    out[_T_W] = s[_W]
    out[_T_LOAD] = load
    out[_T_FRICTION] = f
    out[_T_Z] = s[_Z]


@dataclasses.dataclass(frozen=True)
class PumpCylinderParams(PlantParameters):
    """Parameters of the pump-controlled closed-circuit cylinder; a unit in every name.

    Pressures are absolute. Defaults are the preset ``wang2022_rig`` (Table 1 of the
    paper where it gives a value; the rest are stated assumptions, see the docs).
    """

    # --- cylinder and load, eq. (5), Table 1 ---
    piston_area_m2: float = param(0.1134, 0.0, 10.0, lo_open=True, doc="effective piston area A_c (Table 1)")
    stroke_m: float = param(0.006, 0.0, 1.0, lo_open=True,
                            doc="full stroke, end stops at +-stroke/2 (assumption: Vt/2 = 4.0 mm of A_c)")
    mass_kg: float = param(500.0, 0.0, 1e7, lo_open=True, doc="moving mass m_c (Table 1)")
    viscous_damping_n_s_m: float = param(150.0, 0.0, 1e9,
                                         doc="viscous damping B_c (Table 1): the seal friction's sigma2")
    spring_stiffness_n_m: float = param(9e7, 0.0, 1e12, doc="load stiffness K about mid-stroke (Table 1)")
    load_force_n: float = param(4e4, -1e8, 1e8, doc="constant load d opposing extension (Table 1)")
    # --- seal friction (LuGre; assumptions, docs) ---
    coulomb_friction_n: float = param(1500.0, 0.0, 1e7, doc="seal Coulomb (sliding) friction F_c")
    static_friction_n: float = param(2200.0, 0.0, 1e7, doc="seal breakaway (static) friction F_s >= F_c")
    stribeck_velocity_m_s: float = param(5e-4, 0.0, 10.0, lo_open=True,
                                         doc="Stribeck velocity v_s: g(v) falls from F_s to F_c over it")
    bristle_stiffness_n_m: float = param(1e8, 0.0, 1e12, lo_open=True,
                                         doc="bristle (pre-sliding) stiffness sigma0")
    bristle_damping_n_s_m: float = param(2.2e5, 0.0, 1e9, doc="bristle damping sigma1")
    # --- rolling-force disturbance of the strip in the roll gap (assumptions, docs) ---
    roll_eccentricity_force_n: float = param(0.0, 0.0, 1e7,
                                             doc="amplitude F_ecc of the roll-eccentricity force (once per revolution)")
    roll_speed_hz: float = param(0.4, 0.0, 100.0, doc="roll rotation frequency f_roll")
    roll_eccentricity_phase_rad: float = param(0.0, -1e3, 1e3, doc="phase phi of the eccentricity force at t = 0")
    entry_thickness_force_std_n: float = param(0.0, 0.0, 1e7,
                                               doc="std sigma_h of the entry-thickness force F_h (Gauss-Markov)")
    entry_thickness_correlation_s: float = param(0.5, 0.0, 1e4, lo_open=True,
                                                 doc="correlation time tau_h of the entry-thickness force")
    # --- hydraulics, eqs (2)-(4), Table 1 ---
    bulk_modulus_pa: float = param(6.5e8, 0.0, 1e10, lo_open=True, doc="effective bulk modulus beta_e (Table 1)")
    chamber_volume_a_m3: float = param(4.575e-4, 0.0, 1.0, lo_open=True,
                                       doc="chamber A volume at mid-stroke incl. lines (Vt/2, Table 1)")
    chamber_volume_b_m3: float = param(4.575e-4, 0.0, 1.0, lo_open=True,
                                       doc="chamber B volume at mid-stroke incl. lines (Vt/2, Table 1)")
    pump_displacement_m3_rev: float = param(8e-6, 0.0, 1e-2, lo_open=True, doc="pump displacement D_p (Table 1)")
    pump_internal_leakage_m3_s_pa: float = param(7e-11, 0.0, 1e-8, doc="pump internal leakage C_ip")
    pump_external_leakage_m3_s_pa: float = param(1e-11, 0.0, 1e-8,
                                                 doc="pump external leakage C_ep (to the accumulator)")
    cylinder_internal_leakage_m3_s_pa: float = param(1.5e-11, 0.0, 1e-8, doc="cylinder internal leakage C_ic")
    cylinder_external_leakage_m3_s_pa: float = param(0.0, 0.0, 1e-8, doc="cylinder external leakage C_ec")
    # --- servo motor and the system dead-zone, eqs (1), (39) ---
    motor_time_constant_s: float = param(0.003, 0.0, 10.0, lo_open=True, doc="speed-loop time constant T_m")
    motor_max_speed_rpm: float = param(3000.0, 0.0, 1e5, lo_open=True, doc="speed set-point saturation")
    deadzone_right_break_mv: float = param(27.92, 0.0, 1e4, doc="b_r of eq. (39), mV")
    deadzone_left_break_mv: float = param(-47.31, -1e4, 0.0, doc="b_l of eq. (39), mV")
    deadzone_right_slope_rpm_mv: float = param(0.1364, 0.0, 100.0, lo_open=True, doc="m_r of eq. (39), (r/min)/mV")
    deadzone_left_slope_rpm_mv: float = param(0.142, 0.0, 100.0, lo_open=True, doc="m_l of eq. (39), (r/min)/mV")
    # --- make-up and relief valves (Fig. 1; not in the reduced model) ---
    accumulator_pressure_pa: float = param(5e5, 0.0, 1e8, lo_open=True, doc="low-pressure accumulator (absolute)")
    check_valve_cracking_pa: float = param(2e4, 0.0, 1e7, doc="make-up check valve cracking pressure")
    check_valve_conductance_m3_s_pa: float = param(1e-9, 0.0, 1e-6, doc="make-up check valve conductance G_m")
    relief_pressure_pa: float = param(1e7, 0.0, 1e9, lo_open=True,
                                      doc="relief valve full-flow pressure = hard maximum (absolute)")
    relief_override_pa: float = param(5e5, 0.0, 1e8, lo_open=True, doc="relief cracking-to-full-flow rise")
    relief_rated_flow_m3_s: float = param(2e-4, 0.0, 1.0, lo_open=True, doc="relief flow at relief_pressure_pa")
    valve_smoothing_pa: float = param(2e3, 0.0, 1e6, lo_open=True, doc="C1 corner width delta of the valve laws")
    cavitation_pressure_pa: float = param(0.0, 0.0, 1e6, doc="lowest chamber pressure (absolute)")
    # --- the rig's instruments and DAQ (assumptions, docs) ---
    position_resolution_m: float = param(1e-7, 0.0, 1e-3,
                                         doc="count of the AGC's displacement sensor (encoder; 0 = none)")
    position_noise_std_m: float = param(5e-8, 0.0, 1e-3, doc="noise std of the displacement sensor, before counting")
    observer_bandwidth_hz: float = param(60.0, 0.0, 500.0, lo_open=True,
                                         doc="the DAQ's tracking observer (v, a from position): its triple pole")
    pressure_noise_std_pa: float = param(5e3, 0.0, 1e7, doc="noise std of each pressure transducer")
    pressure_adc_bits: int = param(16, 0, 24, doc="A/D bits of the pressure channels (0 = ideal)")
    pressure_full_scale_pa: float = param(2.5e7, 0.0, 1e9, lo_open=True,
                                          doc="pressure transducer range 0..FS (absolute)")
    motor_speed_noise_std_rad_s: float = param(0.05, 0.0, 100.0, doc="noise std of the servo drive's speed feedback")
    seed: int = param(0, 0, 2**63 - 1, unit="1",
                      doc="seed of the sensor noise and of the entry-thickness force (own streams)")
    # --- initial state ---
    initial_position_m: float = param(0.0, -1.0, 1.0, doc="initial piston position (0 = mid-stroke)")
    initial_equilibrium: bool = param(True, doc=("start at rest, holding the load at t = 0 with the seal relaxed: "
                                                 "pA = pB + (K x0 + d(0))/A, z = 0, motor at the holding speed"))
    initial_pressure_a_pa: float = param(8.527e5, 0.0, 1e9, doc="pA(0) if not initial_equilibrium")
    initial_pressure_b_pa: float = param(5e5, 0.0, 1e9, doc="pB(0) (in both cases)")
    initial_motor_speed_rad_s: float = param(0.0, -1e4, 1e4, doc="motor speed at t = 0 if not initial_equilibrium")
    # --- numerics ---
    integrator_max_substep_s: float = param(2.5e-4, 0.0, 1e-2, lo_open=True, doc="largest RK4 sub-step")

    def __post_init__(self) -> None:
        _params.validate_fields(self)
        a_half = self.piston_area_m2 * self.stroke_m / 2.0
        for name in ("chamber_volume_a_m3", "chamber_volume_b_m3"):
            v = getattr(self, name)
            if not v > 1.25 * a_half:
                raise ValueError(
                    f"parameter {name!r} = {v!r} out of range: must exceed 1.25*piston_area_m2*stroke_m/2 = "
                    f"{1.25 * a_half:.6g} m^3 (the chamber volume at an end stop must stay > 20 % of it)"
                )
        check_lugre_parameters(self.coulomb_friction_n, self.static_friction_n)
        if not self.deadzone_left_break_mv <= self.deadzone_right_break_mv:
            raise ValueError("parameters 'deadzone_left_break_mv' <= 'deadzone_right_break_mv' required")
        lowest_makeup = self.accumulator_pressure_pa - self.check_valve_cracking_pa
        if not self.cavitation_pressure_pa < lowest_makeup:
            raise ValueError(
                f"parameter 'cavitation_pressure_pa' = {self.cavitation_pressure_pa!r} out of range: must be < "
                f"accumulator_pressure_pa - check_valve_cracking_pa = {lowest_makeup:g}"
            )
        if not self.accumulator_pressure_pa < self.relief_pressure_pa - self.relief_override_pa:
            raise ValueError(
                f"parameter 'accumulator_pressure_pa' = {self.accumulator_pressure_pa!r} out of range: must be < "
                f"relief_pressure_pa - relief_override_pa = {self.relief_pressure_pa - self.relief_override_pa:g}"
            )
        half_stroke = self.stroke_m / 2.0
        _params.check_within("initial_position_m", self.initial_position_m, "-stroke_m/2", -half_stroke,
                             "stroke_m/2", half_stroke)
        pa0, pb0 = self.initial_pressures_pa()
        for name, p in (("initial_pressure_a_pa", pa0), ("initial_pressure_b_pa", pb0)):
            if not self.cavitation_pressure_pa <= p <= self.relief_pressure_pa - self.relief_override_pa:
                from_load = name.endswith("a_pa") and self.initial_equilibrium
                extra = " (from the load at initial_position_m)" if from_load else ""
                raise ValueError(
                    f"parameter {name!r}: p = {p:.6g} Pa{extra} out of range: allowed cavitation_pressure_pa "
                    f"({self.cavitation_pressure_pa:g}) <= p <= relief cracking pressure "
                    f"({self.relief_pressure_pa - self.relief_override_pa:g})"
                )

    # ------------------------------------------------------------ derived values
    @property
    def pump_displacement_m3_rad(self) -> float:
        return self.pump_displacement_m3_rev / (2.0 * math.pi)

    @property
    def internal_leakage_m3_s_pa(self) -> float:
        return self.pump_internal_leakage_m3_s_pa + self.cylinder_internal_leakage_m3_s_pa

    @property
    def external_leakage_m3_s_pa(self) -> float:
        return self.pump_external_leakage_m3_s_pa + self.cylinder_external_leakage_m3_s_pa

    def total_leakage_m3_s_pa(self) -> float:
        """Ct of the reduced model (below eq. 6): C_ic + C_ec/2 + C_ip + C_ep/2."""
        return self.internal_leakage_m3_s_pa + 0.5 * self.external_leakage_m3_s_pa

    def total_volume_m3(self) -> float:
        """Vt of eq. (4) (volumes at mid-stroke)."""
        return self.chamber_volume_a_m3 + self.chamber_volume_b_m3

    def hydraulic_natural_frequency_rad_s(self, x_m: float = 0.0) -> float:
        """sqrt(be A^2 (1/V_A + 1/V_B)/m + K/m) at position x_m."""
        A = self.piston_area_m2
        va = self.chamber_volume_a_m3 + A * x_m
        vb = self.chamber_volume_b_m3 - A * x_m
        stiffness = self.bulk_modulus_pa * A * A * (1.0 / va + 1.0 / vb) + self.spring_stiffness_n_m
        return math.sqrt(stiffness / self.mass_kg)

    def initial_load_force_n(self) -> float:
        """d(0): the constant load plus the eccentricity force at t = 0 (the thickness force starts at 0)."""
        return self.load_force_n + self.roll_eccentricity_force_n * math.sin(self.roll_eccentricity_phase_rad)

    def initial_pressures_pa(self) -> tuple[float, float]:
        """(pA, pB) at t = 0.

        At equilibrium the seal is relaxed (z = 0, no friction force), so the pressures
        hold the whole load: any pA - pB within +-F_s/A of it would hold too.
        """
        pb = self.initial_pressure_b_pa
        if self.initial_equilibrium:
            load = self.spring_stiffness_n_m * self.initial_position_m + self.initial_load_force_n()
            return pb + load / self.piston_area_m2, pb
        return self.initial_pressure_a_pa, pb


class PumpCylinderModel(PlantModel[PumpCylinderParams]):
    """Pump-controlled closed-circuit cylinder plant, see the module docstring.

    ``update_parameters(changes)`` (from :class:`RuntimeParameters`) changes parameters
    while running; the state is kept (the bristle deflection and the entry-thickness
    force included) and ``_derive()`` rebuilds the kernel constants and reconfigures
    the instruments, whose filters keep their state.
    """

    params_class = PumpCylinderParams
    bench = "pump_cylinder"
    signal_names = ("x_m", "v_m_s", "a_m_s2", "pa_pa", "pb_pa", "motor_speed_rad_s")
    truth_names = TRUTH_NAMES
    command_name = "motor_command_V"
    command_limits = (-10.0, 10.0)
    safe_command = 0.0  # inside the dead-zone: speed set-point 0, motor stopped
    #: read only by reset(): refused by update_parameters
    startup_only_parameters = frozenset({
        "seed", "initial_position_m", "initial_equilibrium", "initial_pressure_a_pa", "initial_pressure_b_pa",
        "initial_motor_speed_rad_s",
    })

    def _derive(self) -> None:
        """Everything computed from self.params outside reset(); the state is not touched.

        The kernel constants (``self._c``) and the instruments' configuration. The
        dead-zone and motor_max_speed_rpm are read by every step() (the set-point).
        """
        p = self.params
        A = p.piston_area_m2
        c = np.zeros(_CONSTANTS_SIZE)
        c[_A], c[_INV_M], c[_K], c[_LOAD] = A, 1.0 / p.mass_kg, p.spring_stiffness_n_m, p.load_force_n
        c[_BE], c[_VA0], c[_VB0] = p.bulk_modulus_pa, p.chamber_volume_a_m3, p.chamber_volume_b_m3
        c[_DP], c[_CI], c[_CE] = p.pump_displacement_m3_rad, p.internal_leakage_m3_s_pa, p.external_leakage_m3_s_pa
        c[_PACC] = p.accumulator_pressure_pa
        c[_P_MAKEUP] = p.accumulator_pressure_pa - p.check_valve_cracking_pa  # make-up valves open below it
        c[_G_MAKEUP] = p.check_valve_conductance_m3_s_pa
        c[_P_CRACK] = p.relief_pressure_pa - p.relief_override_pa             # relief valves open above it
        c[_G_RELIEF] = p.relief_rated_flow_m3_s / p.relief_override_pa
        c[_DL], c[_XMAX] = p.valve_smoothing_pa, p.stroke_m / 2.0
        c[_P_MIN], c[_P_MAX], c[_T_MOTOR] = p.cavitation_pressure_pa, p.relief_pressure_pa, p.motor_time_constant_s
        c[_FC], c[_FS], c[_VS] = p.coulomb_friction_n, p.static_friction_n, p.stribeck_velocity_m_s
        c[_SIGMA0], c[_SIGMA1], c[_SIGMA2] = p.bristle_stiffness_n_m, p.bristle_damping_n_s_m, p.viscous_damping_n_s_m
        c[_ECC], c[_OMEGA_ROLL] = p.roll_eccentricity_force_n, 2.0 * math.pi * p.roll_speed_hz
        c[_PHASE] = p.roll_eccentricity_phase_rad
        c[_FH_STD], c[_FH_TAU] = p.entry_thickness_force_std_n, p.entry_thickness_correlation_s
        c[_BE_A2] = p.bulk_modulus_pa * A * A
        c[_LAM_VALVES] = p.bulk_modulus_pa * (p.internal_leakage_m3_s_pa + p.external_leakage_m3_s_pa
                                              + p.check_valve_conductance_m3_s_pa + c[_G_RELIEF])
        c[_H_MAX], c[_STEP_FACTOR], c[_FRICTION_FACTOR] = (p.integrator_max_substep_s, STIFFNESS_STEP_FACTOR,
                                                           FRICTION_STEP_FACTOR)
        self._c = c
        self._setpoint_constants = (p.deadzone_right_break_mv, p.deadzone_left_break_mv, p.deadzone_right_slope_rpm_mv,
                                    p.deadzone_left_slope_rpm_mv, p.motor_max_speed_rpm)
        self._configure_instruments(*self._channels())

    def _channels(self) -> tuple[list[Transducer], list[DerivedChannel]]:
        """The rig's measurement chain from the parameters (docs/plants/pump_cylinder.md, 'Instruments')."""
        p = self.params
        transducers = [
            # the AGC's displacement sensor: counts of position_resolution_m
            Transducer.encoder("x_m", _T_X, p.position_resolution_m, noise_std=p.position_noise_std_m),
            Transducer.adc("pa_pa", _T_PA, 0.0, p.pressure_full_scale_pa, p.pressure_adc_bits,
                           noise_std=p.pressure_noise_std_pa),
            Transducer.adc("pb_pa", _T_PB, 0.0, p.pressure_full_scale_pa, p.pressure_adc_bits,
                           noise_std=p.pressure_noise_std_pa),
            Transducer("motor_speed_rad_s", _T_W, noise_std=p.motor_speed_noise_std_rad_s),  # the drive's feedback
        ]
        derived = [
            DerivedChannel("v_m_s", "x_m", "observer", 1, p.observer_bandwidth_hz),
            DerivedChannel("a_m_s2", "x_m", "observer", 2, p.observer_bandwidth_hz),
        ]
        return transducers, derived

    # ------------------------------------------------------------------ state
    def holding_speed_rad_s(self, x_m: float, pa_pa: float, pb_pa: float) -> float:
        """Motor speed that keeps pA - pB constant at rest (dpA/dt = dpB/dt, v = 0, valves closed)."""
        p = self.params
        A = p.piston_area_m2
        va = p.chamber_volume_a_m3 + A * x_m
        vb = p.chamber_volume_b_m3 - A * x_m
        ci, ce, pacc = p.internal_leakage_m3_s_pa, p.external_leakage_m3_s_pa, p.accumulator_pressure_pa
        c1 = ci * (pa_pa - pb_pa) + ce * (pa_pa - pacc)
        c2 = ci * (pa_pa - pb_pa) - ce * (pb_pa - pacc)
        return (c1 * vb + c2 * va) / (va + vb) / p.pump_displacement_m3_rad

    def reset(self) -> None:
        """Back to the initial state; the instruments and the entry-thickness draws re-seeded from params.seed.

        The seal starts relaxed (z = 0) and the entry-thickness force at its mean (0).
        """
        p = self.params
        pa, pb = p.initial_pressures_pa()
        s = np.zeros(_STATE_SIZE)
        s[_X], s[_PA], s[_PB] = p.initial_position_m, pa, pb
        if p.initial_equilibrium:
            s[_W] = self.holding_speed_rad_s(s[_X], pa, pb)
        else:
            s[_W] = p.initial_motor_speed_rad_s
        self._s = s
        self._truth_buffer = np.empty(len(TRUTH_NAMES))
        self._u = self.safe_command
        self._w_set = float(s[_W])
        self._reset_clock()
        self._roll_rng = np.random.default_rng([p.seed, _ROLL_STREAM])
        self._draws: list[float] = []
        self._draw_pos = 0
        self.instruments.reset(p.seed)

    def speed_setpoint_rad_s(self, command_v: float) -> float:
        """Dead-zone (39) and set-point saturation: motor speed set-point for a command in volts."""
        br, bl, mr, ml, nmax = self._setpoint_constants
        n = dead_zone_rpm(1000.0 * command_v, br, bl, mr, ml)
        n = nmax if n > nmax else (-nmax if n < -nmax else n)
        return n * RPM_TO_RAD_S

    # --------------------------------------------------------------- dynamics
    def step(self, command: float, dt_s: float) -> None:
        """Hold ``command`` (volts; clamped to command_limits; NaN -> safe_command) for ``dt_s``."""
        u, dt = self._hold(command, dt_s)
        self._w_set = self.speed_setpoint_rad_s(u)
        if self._draw_pos >= len(self._draws):  # one draw per tick, made in blocks
            self._draws = self._roll_rng.standard_normal(_DRAW_BLOCK).tolist()
            self._draw_pos = 0
        xi = self._draws[self._draw_pos]
        self._draw_pos += 1
        self._substeps_last = _step(self._s, self._c, self._w_set, dt, self._t, xi)
        self._advance_clock(dt)

    # ---------------------------------------------------------------- outputs
    def truth_values(self) -> np.ndarray:
        """The true values at time_s, in ``truth_names`` order (a fresh float64 array)."""
        out = np.empty(len(TRUTH_NAMES))
        _truth(self._s, self._c, self._t, out)
        return out

    def measure_values(self) -> list[float]:
        """One sample of the rig's instruments, ordered as signal_names (advances the DAQ by one tick).

        Position: the displacement sensor (noise, counts of position_resolution_m);
        v and a: the DAQ's tracking observer of that position; pressures: noise and
        a unipolar pressure_adc_bits converter over [0, pressure_full_scale_pa);
        motor speed: the drive's feedback with its noise. Call once per tick.
        """
        truth = self._truth_buffer  # the DAQ reads it at once: no fresh array needed
        _truth(self._s, self._c, self._t, truth)
        return self.instruments.sample(truth)

    def valve_flows_m3_s(self) -> dict[str, float]:
        """Make-up (into the chamber) and relief (out of it) flows at the current state."""
        c = self._c
        pa, pb, dl = float(self._s[_PA]), float(self._s[_PB]), float(c[_DL])
        return {
            "makeup_a_m3_s": float(c[_G_MAKEUP] * _ramp(c[_P_MAKEUP] - pa, dl)),
            "makeup_b_m3_s": float(c[_G_MAKEUP] * _ramp(c[_P_MAKEUP] - pb, dl)),
            "relief_a_m3_s": float(c[_G_RELIEF] * _ramp(pa - c[_P_CRACK], dl)),
            "relief_b_m3_s": float(c[_G_RELIEF] * _ramp(pb - c[_P_CRACK], dl)),
        }

    def true_state(self) -> dict[str, float]:
        """Noiseless physical state (tests and analysis)."""
        p = self.params
        truth = dict(zip(TRUTH_NAMES, self.truth_values().tolist()))
        x = truth["x_m"]
        xmax = p.stroke_m / 2.0
        contact = 1.0 if x >= xmax else -1.0 if x <= -xmax else 0.0
        c = self._c
        thickness = float(self._s[_FH])
        eccentricity = float(c[_ECC]) * math.sin(float(c[_OMEGA_ROLL]) * self._t + float(c[_PHASE]))
        return {
            "time_s": self._t,
            **truth,
            "load_pressure_pa": truth["pa_pa"] - truth["pb_pa"],
            "motor_setpoint_rad_s": self._w_set,
            "command_V": self._u,
            "pump_flow_m3_s": p.pump_displacement_m3_rad * truth["motor_speed_rad_s"],
            **self.valve_flows_m3_s(),
            "eccentricity_force_n": eccentricity,
            "thickness_force_n": thickness,
            "end_stop_contact": contact,
            "substeps_last_step": float(self._substeps_last),
        }


def benchmark(seconds: float = 2.0, dt_s: float = 1e-3, params: PumpCylinderParams | None = None,
              repeats: int = 3) -> dict[str, float]:
    """Time model.step (and step + measure) at dt_s; prints and returns the figures.

    Command 1.8 V + 0.5 V sin(2 pi t) (holding speed ~ 240 r/min plus a +-70 r/min swing,
    the piston moves ~+-0.1 mm about mid-stroke), and full speed: +10 V for the whole
    run (the piston runs up until Table 1's leakage stalls it at ~2 MPa load pressure).
    Baseline in the same run: ValveCylinderModel.step at the same dt. Best of ``repeats``,
    after one untimed run (the kernels compiled or loaded from numba's cache).
    """
    params = params or PumpCylinderParams()
    n = int(round(seconds / dt_s))
    cmds = [1.8 + 0.5 * math.sin(2.0 * math.pi * k * dt_s) for k in range(n)]

    def run_baseline(valve):
        # baseline in the same run: the valve-cylinder plant (RK4, ~2 sub-steps) on its own test command
        for k in range(n):
            valve.step(2.0 * math.cos(math.pi * k * dt_s), dt_s)

    from .valve_cylinder import ValveCylinderModel

    probe = PumpCylinderModel(params)
    probe.measure_values()
    probe.step(cmds[0], dt_s)
    substeps = probe.true_state()["substeps_last_step"]
    t_step, t_both, t_stop = tick_timings(PumpCylinderModel, params, cmds, dt_s, 10.0, repeats)
    t_base = best_time(ValveCylinderModel, None, run_baseline, repeats)
    out = {
        "compiled": float(COMPILED),
        "substeps_per_step": substeps,
        **tick_rates(seconds, n, t_step, t_both),
        "step_full_speed_us": 1e6 * t_stop / n,
        "baseline_valve_cylinder_step_us": 1e6 * t_base / n,
    }
    print(
        f"pump_cylinder @ dt={dt_s * 1e3:g} ms ({'compiled' if COMPILED else 'pure Python'}): {substeps:.0f} RK4 "
        f"sub-steps per step, step {out['step_us']:.1f} us "
        f"({out['cpu_s_per_simulated_s'] * 1e3:.1f} ms CPU per simulated s, {out['real_time_factor']:.0f}x real time); "
        f"step+measure {out['step_plus_measure_us']:.1f} us ({out['real_time_factor_with_measure']:.0f}x); "
        f"full speed (+10 V) {out['step_full_speed_us']:.1f} us\n"
        f"  baseline, same run: valve_cylinder step {out['baseline_valve_cylinder_step_us']:.1f} us "
        f"(pump/valve = {t_step / t_base:.2f})"
    )
    return out


if __name__ == "__main__":  # python -m eh_plant_sim.models.pump_cylinder
    benchmark()
