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

"""Valve-controlled double-rod cylinder (Guan & Pan 2008, Control Eng. Practice 16:1275).

No rclpy. Equation numbers refer to the paper
(``shared/seeds/guan_pan_2008_adaptive_sliding_valve_hydraulic.txt``);
full documentation with the origin of every number: ``docs/plants/valve_cylinder.md``.

State (7): piston position x, velocity v, chamber pressures P1, P2 (gauge, Pa),
spool position xs and its rate (both in volt-equivalent: xs = u in steady state),
and the seal's bristle deflection z (m).

Physics, richer than the controller's design model (eqs 6-10):

* Force balance, eq. (1), with the paper's lumped Fl(t) split into a constant load
  force and the seal friction F (LuGre, ``friction.lugre``: stiction, Stribeck
  curve, pre-sliding, viscous)::

      m*a = (P1 - P2)*A - K*x - F_load - F(v, z)
      F = sigma0*z + sigma1*dz/dt + sigma2*v,   dz/dt = v - sigma0*|v|*z/g(v)
      g(v) = F_c + (F_s - F_c)*exp(-(v/v_s)^2)

* Chamber continuity, eq. (2), volumes V1 + A*x and V2 - A*x, internal leakage Ct::

      dP1/dt = be/(V1 + A*x) * ( Q1 - A*v - Ct*(P1 - P2))
      dP2/dt = be/(V2 - A*x) * ( A*v + Ct*(P1 - P2) - Q2)

* Orifice flows, eqs. (3)-(5), with the spool position xs in place of u
  (the paper's xv = l*u, high-response valve) and a regularised signed square root::

      xs >= 0:  Q1 = g1*xs*sq(Ps - P1),   Q2 = g2*xs*sq(P2 - Pr)
      xs <  0:  Q1 = g1*xs*sq(P1 - Pr),   Q2 = g2*xs*sq(Ps - P2)
      sq(d) = d / (d^2 + p_lam^2)^(1/4)   (-> sign(d)*sqrt|d| for |d| >> p_lam,
                                            linear, laminar-like, for |d| << p_lam)

  The signed form lets flow reverse when a chamber is above supply / below return.
  The effective opening is saturated at +-valve_spool_limit_v (spool travel stop).
* Spool: second-order lag  xs'' = wn^2 (u - xs) - 2 zeta wn xs',  wn = 2*pi*f_v
  (f_v = frequency of -90 deg phase lag). Integrated exactly (zero-order hold).
* End stops at +-stroke/2: perfectly inelastic contact (exact clamp: x is projected
  onto the stroke and the outward velocity is removed; the outward acceleration is
  zero while in contact). No penetration, no tunnelling, no stiff contact spring.
  While the piston rests on a stop the seal does not slide (v = 0), so the bristle
  keeps its own equation with v = 0: dz/dt = 0, z holds the deflection it had on
  arrival, and the seal unloads through it when the piston leaves, as at any reversal.
* Pressures stay physical: projected onto [cavitation_pressure_pa, Ps] after each
  sub-step (ideal anti-cavitation make-up check valves from return, ideal check
  valves to the supply line).

Initial state: at rest, spool centred, z = 0 (an undeflected seal, as after a rest
without load history), P1 - P2 = (K x0 + F_load)/A. With friction the piston rests
at any force below breakaway; z = 0 picks the friction-free equilibrium of that set.

The rig's instruments (``instruments.DataAcquisition``, built in ``_derive``): the
paper's seven transducers (x, v, a, P1, P2, Ps, Pr), each with noise, the paper's
low-pass filter (first-order, analog, before the A/D: ``signal_lowpass_hz``) and the
paper's 12-bit A/D over the transducer's range. ``measure()`` is one DAQ sample: call
it once per 1 ms tick.

Integration (kernel ``_step``, compiled by ``eh_msgs_util.jit`` where numba is installed):
fixed, equal sub-steps of classical RK4 for (x, v, P1, P2, z) inside one ``step``;
the spool enters exactly at the RK4 stage times. The sub-step is the largest that
satisfies ``h <= integrator_max_substep_s``, ``h * lambda_h <= 1`` and
``h * lambda_f <= 2``: lambda_h estimates the fastest hydraulic eigenvalue (natural
frequency, pressure flow-gain of the orifices incl. the laminar region), lambda_f
the seal friction's (``lugre_rate``, dominated at speed by the bristle relaxation
sigma0 |v| / F_c; dissipative, hence the looser bound).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from eh_msgs_util.jit import COMPILED, kernel
from eh_msgs_util import params as _params
from eh_msgs_util.params import param

from ..instruments import Transducer
from .base import DAQ_SAMPLE_PERIOD_S, PlantModel, PlantParameters
from .friction import check_lugre_parameters, lugre, lugre_rate
from .integration import end_stop, substep_count, within
from .timing import tick_rates, tick_timings

__all__ = ["ValveCylinderParams", "ValveCylinderModel", "benchmark", "DAQ_SAMPLE_PERIOD_S"]

#: Cylinder 40 mm bore / 22 mm rod / 300 mm stroke (paper sec. 4).
_PISTON_AREA_M2 = math.pi / 4.0 * (0.040**2 - 0.022**2)  # 8.7650e-4 m^2

#: RK4 step-size bound h * lambda <= this for the hydraulic modes (stability limit 2.785 on the real axis).
STIFFNESS_STEP_FACTOR = 1.0
#: The same bound for the seal friction's modes (``lugre_rate``): dissipative, so a looser one.
FRICTION_STEP_FACTOR = 2.0
#: Most sub-steps in one step (a guard; the nominal rig needs at most ~20 per 1 ms).
MAX_SUBSTEPS = 100000

# State vector (float64): piston, chambers, spool, seal bristle.
_X, _V, _P1, _P2, _XS, _VS, _Z = range(7)
_STATE_SIZE = 7
# Constants of the kernels (float64 vector, built by _derive from the parameters).
(_A, _INV_M, _K, _F_LOAD, _F_C, _F_S, _V_S, _SIGMA0, _SIGMA1, _SIGMA2, _BE, _CT, _G1, _G2, _V1, _V2,
 _PS, _PR, _PL2, _X_MAX, _XS_MAX, _P_MIN, _H_MAX, _WN, _ZETA) = range(25)
_CONSTANTS_SIZE = 25
# Spool transition cache: the sub-step h it is for (0: none yet), Phi(h/2), Phi(h) (4 each).
_LAG_H, _LAG_HALF, _LAG_FULL = 0, 1, 5
_LAG_SIZE = 9
# truth_values() order; the first seven are the measured quantities (signal_names).
_TRUTH_NAMES = ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "ps_pa", "pr_pa", "spool_V",
                "friction_force_n", "bristle_deflection_m")


@dataclasses.dataclass(frozen=True)
class ValveCylinderParams(PlantParameters):
    """Parameters of the valve-controlled double-rod cylinder; a unit in every name.

    Pressures are gauge (relative to atmosphere), like the paper's Ps = 60 bar, Pr ~ 0.
    """

    # --- cylinder and load (eq. 1), paper sec. 4 / MODELS.md sec. 1 ---
    piston_area_m2: float = param(_PISTON_AREA_M2, 0.0, 1.0, lo_open=True,
                                  doc="annulus area A = pi/4 (D^2 - d^2), 40/22 mm")
    stroke_m: float = param(0.3, 0.0, 10.0, lo_open=True, doc="full stroke; end stops at +-stroke/2")
    mass_kg: float = param(100.0, 0.0, 1e6, lo_open=True, doc="moving mass m")
    spring_stiffness_n_m: float = param(7000.0, 0.0, 1e10, doc="load spring K")
    external_force_n: float = param(0.0, -1e7, 1e7, doc="constant load force F_load (part of Fl)")
    # --- seal friction (part of Fl), LuGre: models/friction.py ---
    coulomb_friction_n: float = param(40.0, 0.0, 1e6, doc="Coulomb (sliding) friction F_c of the seals")
    static_friction_n: float = param(60.0, 0.0, 1e6,
                                     doc="static (breakaway) friction F_s >= F_c; 0 with F_c = 0: no dry friction")
    stribeck_velocity_m_s: float = param(5e-3, 0.0, 10.0, lo_open=True,
                                         doc="Stribeck velocity v_s: friction falls from F_s to F_c over it")
    bristle_stiffness_n_m: float = param(2e6, 0.0, 1e12, lo_open=True,
                                         doc="bristle (pre-sliding) stiffness sigma0 of the seal contact")
    bristle_damping_n_s_m: float = param(1.4e4, 0.0, 1e9, doc="bristle damping sigma1")
    viscous_friction_n_s_m: float = param(300.0, 0.0, 1e7, doc="viscous friction sigma2")
    # --- hydraulics (eqs 2-5) ---
    bulk_modulus_pa: float = param(7e8, 0.0, 1e10, lo_open=True, doc="effective bulk modulus beta_e")
    leakage_coefficient_m3_s_pa: float = param(1e-15, 0.0, 1e-8, doc="internal leakage Ct")
    valve_gain_1_m3_s_v_sqrtpa: float = param(3.5e-8, 0.0, 1e-4, lo_open=True, doc="flow gain g1 (port A)")
    valve_gain_2_m3_s_v_sqrtpa: float = param(3.5e-8, 0.0, 1e-4, lo_open=True, doc="flow gain g2 (port B)")
    volume_1_m3: float = param(2.2e-4, 0.0, 1.0, lo_open=True,
                               doc="total control volume of chamber 1 at mid-stroke incl. valve and pipes")
    volume_2_m3: float = param(2.5e-4, 0.0, 1.0, lo_open=True,
                               doc="total control volume of chamber 2 at mid-stroke incl. valve and pipes")
    supply_pressure_pa: float = param(6e6, 0.0, 1e8, lo_open=True, doc="supply pressure Ps (relief valve)")
    return_pressure_pa: float = param(0.0, -1.01325e5, 1e8, doc="return line pressure Pr")
    cavitation_pressure_pa: float = param(0.0, -1.01325e5, 1e8,
                                          doc="lowest chamber pressure (anti-cavitation make-up valves)")
    orifice_laminar_pressure_pa: float = param(5e4, 0.0, 1e7, lo_open=True,
                                               doc="pressure drop below which the orifice law turns linear")
    # --- servo valve (not in the paper: Bosch HRV, 4WRPEH-class) ---
    valve_bandwidth_hz: float = param(100.0, 0.0, 1e4, lo_open=True,
                                      doc="spool natural frequency (= -90 deg phase frequency)")
    valve_damping_ratio: float = param(0.7, 0.0, 10.0, lo_open=True, doc="spool damping ratio")
    valve_spool_limit_v: float = param(10.0, 0.0, 100.0, lo_open=True,
                                       doc="spool travel stop, volt-equivalent (opening saturates here)")
    # --- instruments and DAQ (paper sec. 4: transducers, low-pass filter, 12-bit A/D) ---
    adc_bits: int = param(12, 0, 24, doc="resolution of the A/D board, every channel (0 = ideal converter)")
    signal_lowpass_hz: float = param(250.0, 0.0, 1e5,
                                     doc="corner of the first-order analog low-pass before the A/D, "
                                         "every channel (0 = none)")
    position_range_m: float = param(0.15, 0.0, 10.0, lo_open=True,
                                    doc="position transducer span: the A/D covers [-range, +range)")
    velocity_range_m_s: float = param(0.5, 0.0, 100.0, lo_open=True,
                                      doc="velocity transducer span: the A/D covers [-range, +range)")
    acceleration_range_m_s2: float = param(20.0, 0.0, 1e4, lo_open=True,
                                           doc="accelerometer span: the A/D covers [-range, +range)")
    pressure_full_scale_pa: float = param(1e7, 0.0, 1e9, lo_open=True,
                                          doc="pressure transducer span: the A/D covers [0, full scale)")
    position_noise_std_m: float = param(1e-5, 0.0, 1.0, doc="position transducer and cabling noise std")
    velocity_noise_std_m_s: float = param(5e-4, 0.0, 10.0, doc="velocity transducer and cabling noise std")
    acceleration_noise_std_m_s2: float = param(0.05, 0.0, 100.0, doc="accelerometer and cabling noise std")
    pressure_noise_std_pa: float = param(2e3, 0.0, 1e7, doc="noise std of each pressure transducer")
    seed: int = param(0, 0, 2**63 - 1, unit="1", doc="seed of the transducer-noise generator")
    # --- initial state ---
    initial_position_m: float = param(0.0, -5.0, 5.0, doc="initial piston position (0 = mid-stroke)")
    initial_pressures_equilibrium: bool = param(True, doc="start at the force equilibrium, P1 + P2 = Ps + Pr")
    initial_pressure_1_pa: float = param(3e6, -1.01325e5, 1e8, doc="P1(0) if not initial_pressures_equilibrium")
    initial_pressure_2_pa: float = param(3e6, -1.01325e5, 1e8, doc="P2(0) if not initial_pressures_equilibrium")
    # --- numerics ---
    integrator_max_substep_s: float = param(5e-4, 0.0, 1e-2, lo_open=True, doc="largest RK4 sub-step")

    def __post_init__(self) -> None:
        _params.validate_fields(self)
        check_lugre_parameters(self.coulomb_friction_n, self.static_friction_n)
        a_half = self.piston_area_m2 * self.stroke_m / 2.0
        for name in ("volume_1_m3", "volume_2_m3"):
            v = getattr(self, name)
            if not v > a_half:
                raise ValueError(
                    f"parameter {name!r} = {v!r} out of range: must exceed piston_area_m2*stroke_m/2 = "
                    f"{a_half:.6g} m^3 (the chamber volume at the end stop must stay positive)"
                )
        if not self.return_pressure_pa < self.supply_pressure_pa:
            raise ValueError(
                f"parameter 'return_pressure_pa' = {self.return_pressure_pa!r} out of range: "
                f"must be < supply_pressure_pa = {self.supply_pressure_pa!r}"
            )
        if not self.cavitation_pressure_pa <= self.return_pressure_pa:
            raise ValueError(
                f"parameter 'cavitation_pressure_pa' = {self.cavitation_pressure_pa!r} out of range: "
                f"must be <= return_pressure_pa = {self.return_pressure_pa!r}"
            )
        half_stroke = self.stroke_m / 2.0
        _params.check_within("initial_position_m", self.initial_position_m, "-stroke_m/2", -half_stroke,
                             "stroke_m/2", half_stroke)
        if self.initial_pressures_equilibrium:
            dp = self.equilibrium_pressure_difference_pa()
            if abs(dp) > self.supply_pressure_pa - self.return_pressure_pa:
                raise ValueError(
                    "parameters 'external_force_n'/'initial_position_m': the static load "
                    f"(K*x0 + F_load)/A = {dp:.6g} Pa exceeds Ps - Pr; allowed |K*x0 + F_load| <= "
                    f"{(self.supply_pressure_pa - self.return_pressure_pa) * self.piston_area_m2:.6g} N"
                )
        else:
            for name in ("initial_pressure_1_pa", "initial_pressure_2_pa"):
                p = getattr(self, name)
                if not self.cavitation_pressure_pa <= p <= self.supply_pressure_pa:
                    raise ValueError(
                        f"parameter {name!r} = {p!r} out of range: allowed cavitation_pressure_pa "
                        f"({self.cavitation_pressure_pa:g}) <= {name} <= supply_pressure_pa "
                        f"({self.supply_pressure_pa:g})"
                    )

    def equilibrium_pressure_difference_pa(self) -> float:
        """P1 - P2 that holds the piston at rest at initial_position_m, eq. (1) with a = v = 0, z = 0."""
        return (self.spring_stiffness_n_m * self.initial_position_m + self.external_force_n) / self.piston_area_m2


# ------------------------------------------------------------------ kernels
@kernel
def _opening(c, xs):
    """The spool's effective opening: its position saturated at the travel stop."""
    limit = c[_XS_MAX]
    if xs > limit:
        return limit
    if xs < -limit:
        return -limit
    return xs


@kernel
def _flows(c, p1, p2, xe):
    """(Q1, Q2) of eq. (5) at opening ``xe``: the sign switch s(xe), the regularised sqrt."""
    if xe >= 0.0:
        d1 = c[_PS] - p1
        d2 = p2 - c[_PR]
    else:
        d1 = p1 - c[_PR]
        d2 = c[_PS] - p2
    pl2 = c[_PL2]
    return (c[_G1] * xe * d1 / math.sqrt(math.sqrt(d1 * d1 + pl2)),
            c[_G2] * xe * d2 / math.sqrt(math.sqrt(d2 * d2 + pl2)))


@kernel
def _force_balance(c, x, v, p1, p2, z):
    """(a, friction force, dz/dt): eq. (1) with the LuGre seal friction and the inelastic stop.

    In contact with a stop the outward acceleration is zero (the stop takes the load).
    """
    friction, dz = lugre(v, z, c[_F_C], c[_F_S], c[_V_S], c[_SIGMA0], c[_SIGMA1], c[_SIGMA2])
    a = (c[_A] * (p1 - p2) - c[_K] * x - c[_F_LOAD] - friction) * c[_INV_M]
    if x >= c[_X_MAX]:
        if a > 0.0:
            a = 0.0
    elif x <= -c[_X_MAX]:
        if a < 0.0:
            a = 0.0
    return a, friction, dz


@kernel
def _rhs(c, x, v, p1, p2, z, xe):
    """(dv, dP1, dP2, dz) at one RK4 stage (dx is v); ``xe`` the spool opening there.

    Eq. (1) + friction, eq. (5) flows, eq. (2) continuity with V1 + A x and V2 - A x
    (x held at the stop for the volumes while a stage overshoots it), leakage Ct.
    """
    a, _, dz = _force_balance(c, x, v, p1, p2, z)
    q1, q2 = _flows(c, p1, p2, xe)
    xc = x
    if xc > c[_X_MAX]:
        xc = c[_X_MAX]
    elif xc < -c[_X_MAX]:
        xc = -c[_X_MAX]
    leak = c[_CT] * (p1 - p2)
    av = c[_A] * v
    axc = c[_A] * xc
    dp1 = c[_BE] / (c[_V1] + axc) * (q1 - av - leak)
    dp2 = c[_BE] / (c[_V2] - axc) * (av + leak - q2)
    return a, dp1, dp2, dz


@kernel
def _steeper_edge(p, ps, pr, pl2):
    """The larger slope d(sq)/dd <= 1/sqrt(sqrt(d^2 + pl^2)) of a chamber at ``p``'s two edges (supply, return)."""
    d = ps - p
    steeper = 1.0 / math.sqrt(math.sqrt(d * d + pl2))
    d = p - pr
    f = 1.0 / math.sqrt(math.sqrt(d * d + pl2))
    if f > steeper:
        steeper = f
    return steeper


@kernel
def _hydraulic_rate(c, x, p1, p2, xs_abs):
    """Estimate of the fastest hydraulic eigenvalue magnitude (1/s) for the sub-step choice.

    max of the hydraulic natural frequency sqrt(be A^2 (1/V1 + 1/V2)/m) and the pressure
    flow-gain rates be/Vi (g_i |xs| f_i + Ct), f_i the largest slope of sq over the
    chamber's two edges.
    """
    xmax = c[_X_MAX]
    xc = x
    if xc > xmax:
        xc = xmax
    elif xc < -xmax:
        xc = -xmax
    A = c[_A]
    be = c[_BE]
    pl2 = c[_PL2]
    v1 = c[_V1] + A * xc
    v2 = c[_V2] - A * xc
    lam = math.sqrt(be * A * A * (1.0 / v1 + 1.0 / v2) * c[_INV_M])
    # d(sq)/dd <= 1/sqrt(sqrt(d^2 + pl^2)), worst edge of either spool direction
    f1 = _steeper_edge(p1, c[_PS], c[_PR], pl2)
    f2 = _steeper_edge(p2, c[_PS], c[_PR], pl2)
    xe = xs_abs
    if xe > c[_XS_MAX]:
        xe = c[_XS_MAX]
    rate = be / v1 * (c[_G1] * xe * f1 + c[_CT])
    if rate > lam:
        lam = rate
    rate = be / v2 * (c[_G2] * xe * f2 + c[_CT])
    if rate > lam:
        lam = rate
    return lam


@kernel
def _lag_transition(wn, zeta, h, out, at):
    """Phi(h) = expm(M h), M = [[0, 1], [-wn^2, -2 zeta wn]], into out[at:at + 4] (p11, p12, p21, p22).

    For y'' + 2 zeta wn y' + wn^2 (y - u) = 0 with u held: [y - u, y'](t + h) =
    Phi(h) [y - u, y'](t). The real form of ``integration.second_order_lag_transition``
    (cos/sin below critical damping, cosh/sinh above, exact at zeta = 1):
    Phi = e^(sigma h) [(C - sigma S) I + S M], sigma = -zeta wn, C = cos(wd h),
    S = sin(wd h)/wd. No complex arithmetic, so the compiled form keeps the bits.
    """
    sigma = -zeta * wn
    disc = zeta * zeta - 1.0
    if disc < 0.0:
        wd = wn * math.sqrt(-disc)
        cc = math.cos(wd * h)
        ss = math.sin(wd * h) / wd
    elif disc > 0.0:
        wd = wn * math.sqrt(disc)
        cc = math.cosh(wd * h)
        ss = math.sinh(wd * h) / wd
    else:
        cc = 1.0
        ss = h
    g = math.exp(sigma * h)
    a = cc - sigma * ss
    out[at] = g * a
    out[at + 1] = g * ss
    out[at + 2] = -g * ss * (wn * wn)
    out[at + 3] = g * (a + 2.0 * sigma * ss)


@kernel
def _step(s, c, lag, u, dt):
    """Advance state ``s`` in place over ``dt`` with the command ``u`` held; returns the sub-step count.

    n equal sub-steps of classical RK4 on (x, v, P1, P2, z), n from the stiffness
    estimates at the step's start (the friction's at the speed the piston may reach
    within the step, |v| + |a| dt); the spool exactly at the stage times t, t + h/2,
    t + h; after each sub-step the end-stop clamp and the pressure projections.
    """
    x, v, p1, p2, xs, vs, z = s[_X], s[_V], s[_P1], s[_P2], s[_XS], s[_VS], s[_Z]
    xs_abs = abs(xs)
    if abs(u) > xs_abs:
        xs_abs = abs(u)
    a = _force_balance(c, x, v, p1, p2, z)[0]
    lam_f = lugre_rate(abs(v) + abs(a) * dt, c[_F_C], c[_F_S], c[_V_S], c[_SIGMA0], c[_SIGMA1], c[_SIGMA2],
                       c[_INV_M])
    n = substep_count(dt, c[_H_MAX], _hydraulic_rate(c, x, p1, p2, xs_abs), STIFFNESS_STEP_FACTOR, MAX_SUBSTEPS)
    m = substep_count(dt, c[_H_MAX], lam_f, FRICTION_STEP_FACTOR, MAX_SUBSTEPS)
    if m > n:
        n = m
    h = dt / n
    if lag[_LAG_H] != h:
        _lag_transition(c[_WN], c[_ZETA], 0.5 * h, lag, _LAG_HALF)
        _lag_transition(c[_WN], c[_ZETA], h, lag, _LAG_FULL)
        lag[_LAG_H] = h
    m11, m12 = lag[_LAG_HALF], lag[_LAG_HALF + 1]
    e11, e12, e21, e22 = lag[_LAG_FULL], lag[_LAG_FULL + 1], lag[_LAG_FULL + 2], lag[_LAG_FULL + 3]
    h2 = 0.5 * h
    h6 = h / 6.0
    xmax = c[_X_MAX]
    pmin = c[_P_MIN]
    pmax = c[_PS]
    xe = _opening(c, xs)
    for _ in range(n):
        # spool, exact: its opening at t (xe), t + h/2 and t + h
        e = xs - u
        xe_mid = _opening(c, u + m11 * e + m12 * vs)
        xs_end = u + e11 * e + e12 * vs
        vs = e21 * e + e22 * vs
        xe_end = _opening(c, xs_end)
        # classical RK4 on (x, v, P1, P2, z); each stage's dx is its velocity
        k1v, k1p, k1q, k1z = _rhs(c, x, v, p1, p2, z, xe)
        v2 = v + h2 * k1v
        k2v, k2p, k2q, k2z = _rhs(c, x + h2 * v, v2, p1 + h2 * k1p, p2 + h2 * k1q, z + h2 * k1z, xe_mid)
        v3 = v + h2 * k2v
        k3v, k3p, k3q, k3z = _rhs(c, x + h2 * v2, v3, p1 + h2 * k2p, p2 + h2 * k2q, z + h2 * k2z, xe_mid)
        v4 = v + h * k3v
        k4v, k4p, k4q, k4z = _rhs(c, x + h * v3, v4, p1 + h * k3p, p2 + h * k3q, z + h * k3z, xe_end)
        x += h6 * (v + 2.0 * (v2 + v3) + v4)
        v += h6 * (k1v + 2.0 * (k2v + k3v) + k4v)
        p1 += h6 * (k1p + 2.0 * (k2p + k3p) + k4p)
        p2 += h6 * (k1q + 2.0 * (k2q + k3q) + k4q)
        z += h6 * (k1z + 2.0 * (k2z + k3z) + k4z)
        xs = xs_end
        xe = xe_end
        # inelastic end stops; z keeps its equation (frozen while v = 0)
        x, v = end_stop(x, v, -xmax, xmax)
        # physical pressures: make-up check valves / check valves to supply
        p1, _ = within(p1, pmin, pmax)
        p2, _ = within(p2, pmin, pmax)
    s[_X], s[_V], s[_P1], s[_P2], s[_XS], s[_VS], s[_Z] = x, v, p1, p2, xs, vs, z
    return n


@kernel
def _truth(s, c, out):
    """The true values at the current state into ``out``, in _TRUTH_NAMES order."""
    x, v, p1, p2, z = s[_X], s[_V], s[_P1], s[_P2], s[_Z]
    a, friction, _ = _force_balance(c, x, v, p1, p2, z)
    out[0] = x
    out[1] = v
    out[2] = a
    out[3] = p1
    out[4] = p2
    out[5] = c[_PS]
    out[6] = c[_PR]
    out[7] = s[_XS]
    out[8] = friction
    out[9] = z


# -------------------------------------------------------------------- model
class ValveCylinderModel(PlantModel[ValveCylinderParams]):
    """Valve-controlled double-rod cylinder plant, see the module docstring.

    ``update_parameters(changes)`` (from :class:`RuntimeParameters`) changes parameters
    while running; the state is kept and ``_derive()`` rebuilds the kernel constants
    and reconfigures the instruments (their filters keep their state).
    """

    params_class = ValveCylinderParams
    bench = "valve_cylinder"
    signal_names = ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "ps_pa", "pr_pa")
    truth_names = _TRUTH_NAMES
    command_name = "valve_voltage_V"
    command_limits = (-10.0, 10.0)
    safe_command = 0.0
    #: read only by reset(): refused by update_parameters
    startup_only_parameters = frozenset({
        "seed", "initial_position_m", "initial_pressures_equilibrium", "initial_pressure_1_pa",
        "initial_pressure_2_pa",
    })

    def _derive(self) -> None:
        """Everything computed from self.params outside reset(); the state is not touched."""
        p = self.params
        c = np.zeros(_CONSTANTS_SIZE)
        c[_A] = p.piston_area_m2
        c[_INV_M] = 1.0 / p.mass_kg
        c[_K] = p.spring_stiffness_n_m
        c[_F_LOAD] = p.external_force_n
        c[_F_C] = p.coulomb_friction_n
        c[_F_S] = p.static_friction_n
        c[_V_S] = p.stribeck_velocity_m_s
        c[_SIGMA0] = p.bristle_stiffness_n_m
        c[_SIGMA1] = p.bristle_damping_n_s_m
        c[_SIGMA2] = p.viscous_friction_n_s_m
        c[_BE] = p.bulk_modulus_pa
        c[_CT] = p.leakage_coefficient_m3_s_pa
        c[_G1] = p.valve_gain_1_m3_s_v_sqrtpa
        c[_G2] = p.valve_gain_2_m3_s_v_sqrtpa
        c[_V1] = p.volume_1_m3
        c[_V2] = p.volume_2_m3
        c[_PS] = p.supply_pressure_pa
        c[_PR] = p.return_pressure_pa
        c[_PL2] = p.orifice_laminar_pressure_pa * p.orifice_laminar_pressure_pa
        c[_X_MAX] = p.stroke_m / 2.0
        c[_XS_MAX] = p.valve_spool_limit_v
        c[_P_MIN] = p.cavitation_pressure_pa
        c[_H_MAX] = p.integrator_max_substep_s
        c[_WN] = 2.0 * math.pi * p.valve_bandwidth_hz
        c[_ZETA] = p.valve_damping_ratio
        self._c = c
        self._lag = np.zeros(_LAG_SIZE)  # the spool transition of the new wn, zeta: none yet
        self._configure_instruments(self._transducers())

    def _transducers(self) -> list[Transducer]:
        """The paper's seven channels: transducer noise, the low-pass before the A/D, the 12-bit A/D."""
        p = self.params
        bits, corner = p.adc_bits, p.signal_lowpass_hz
        spans = (
            ("x_m", -p.position_range_m, p.position_range_m, p.position_noise_std_m),
            ("v_m_s", -p.velocity_range_m_s, p.velocity_range_m_s, p.velocity_noise_std_m_s),
            ("a_m_s2", -p.acceleration_range_m_s2, p.acceleration_range_m_s2, p.acceleration_noise_std_m_s2),
            ("p1_pa", 0.0, p.pressure_full_scale_pa, p.pressure_noise_std_pa),
            ("p2_pa", 0.0, p.pressure_full_scale_pa, p.pressure_noise_std_pa),
            ("ps_pa", 0.0, p.pressure_full_scale_pa, p.pressure_noise_std_pa),
            ("pr_pa", 0.0, p.pressure_full_scale_pa, p.pressure_noise_std_pa),
        )
        return [Transducer.adc(name, _TRUTH_NAMES.index(name), low, high, bits, noise_std=std, bandwidth_hz=corner)
                for name, low, high, std in spans]

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Back to the initial state; the instruments' filters reset, their noise re-seeded from params.seed."""
        p = self.params
        x0 = p.initial_position_m
        if p.initial_pressures_equilibrium:
            # Force balance eq. (1) at rest with an undeflected seal (z = 0); P1 + P2 = Ps + Pr
            # is where a critical-centre valve with symmetric centre leakage settles.
            dp = p.equilibrium_pressure_difference_pa()
            pm = 0.5 * (p.supply_pressure_pa + p.return_pressure_pa)
            p1, p2 = pm + 0.5 * dp, pm - 0.5 * dp
        else:
            p1, p2 = p.initial_pressure_1_pa, p.initial_pressure_2_pa
        s = np.zeros(_STATE_SIZE)
        s[_X], s[_P1], s[_P2] = x0, p1, p2
        self._state = s
        self._truth_buffer = np.zeros(len(_TRUTH_NAMES))
        self._u = self.safe_command
        self._reset_clock()
        self.instruments.reset(p.seed)

    # --------------------------------------------------------------- dynamics
    def step(self, command: float, dt_s: float) -> None:
        """Hold ``command`` (clamped to command_limits; NaN -> safe_command) for ``dt_s``."""
        u, dt = self._hold(command, dt_s)
        self._substeps_last = _step(self._state, self._c, self._lag, u, dt)
        self._advance_clock(dt)

    # ---------------------------------------------------------------- outputs
    def truth_values(self) -> np.ndarray:
        """The true values at time_s, ordered as truth_names (a fresh float64 array)."""
        out = np.empty(len(_TRUTH_NAMES))
        _truth(self._state, self._c, out)
        return out

    def measure_values(self) -> list[float]:
        """One DAQ sample as plain floats: ``instruments.sample(truth_values())``.

        Each call is the next 1 ms sample: it draws new transducer noise and advances
        the low-pass filters by one tick (call it once per tick). Per channel: noise,
        the first-order analog low-pass of corner signal_lowpass_hz, then the adc_bits
        converter over the transducer's range (readings beyond it clip to the end codes).
        """
        _truth(self._state, self._c, self._truth_buffer)
        return self.instruments.sample(self._truth_buffer)

    def true_state(self) -> dict[str, float]:
        """Noiseless physical state (tests and analysis): truth_values() by name, and more."""
        s = self._state
        x, xs = float(s[_X]), float(s[_XS])
        q1, q2 = _flows(self._c, float(s[_P1]), float(s[_P2]), _opening(self._c, xs))
        xmax = self.params.stroke_m / 2.0
        state = {"time_s": self._t}
        state.update(zip(_TRUTH_NAMES, self.truth_values().tolist()))
        state.update({
            "spool_rate_V_s": float(s[_VS]),
            "command_V": self._u,
            "q1_m3_s": float(q1),
            "q2_m3_s": float(q2),
            "end_stop_contact": 1.0 if x >= xmax else -1.0 if x <= -xmax else 0.0,
            "substeps_last_step": float(self._substeps_last),
        })
        return state


def benchmark(seconds: float = 2.0, dt_s: float = 1e-3, params: ValveCylinderParams | None = None,
              repeats: int = 3) -> dict[str, float]:
    """Time model.step (and step + measure) at dt_s; prints and returns the figures.

    Command 2 V * cos(pi t): the piston swings +-44 mm around mid-stroke (like the paper's
    0.5 Hz test), reversing once a second. Also times the worst case, the piston pinned at
    an end stop by +10 V (stiff orifice at P1 = Ps). Best of ``repeats`` runs, after a
    warm-up step (the kernels' compilation or cache load is not timed).
    """
    params = params or ValveCylinderParams()
    n = int(round(seconds / dt_s))
    cmds = [2.0 * math.cos(math.pi * k * dt_s) for k in range(n)]
    warm = ValveCylinderModel(params)
    warm.measure_values()
    warm.step(0.0, dt_s)
    t_step, t_both, t_stop = tick_timings(ValveCylinderModel, params, cmds, dt_s, 10.0, repeats)
    out = {**tick_rates(seconds, n, t_step, t_both), "step_at_end_stop_us": 1e6 * t_stop / n}
    print(
        f"valve_cylinder @ dt={dt_s * 1e3:g} ms ({'compiled' if COMPILED else 'pure Python'}): "
        f"step {out['step_us']:.1f} us "
        f"({out['cpu_s_per_simulated_s'] * 1e3:.1f} ms CPU per simulated s, {out['real_time_factor']:.0f}x real time); "
        f"step+measure {out['step_plus_measure_us']:.1f} us ({out['real_time_factor_with_measure']:.0f}x); "
        f"pinned at end stop {out['step_at_end_stop_us']:.1f} us"
    )
    return out


if __name__ == "__main__":  # python -c "from eh_plant_sim.models.valve_cylinder import benchmark; benchmark()"
    benchmark()
