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

"""Pneumatic servo cylinder with a 5/3 proportional valve (Huang & Tsai 2008, WCICA 2008).

Pure Python (no rclpy); the physics of a step is a compiled kernel (``eh_msgs_util.jit``).
Equation numbers refer to the paper (``shared/seeds/huang_tsai_2008_fat_amssc_pneumatic.txt``);
the full documentation with the origin of every number is ``docs/plants/pneumatic_cylinder.md``.

The rig of the paper (sec. IV): Festo MPYE-5-1/8-HF-010-B proportional directional
control valve (0-10 V, closed centre near 5 V) and a double-acting single-rod cylinder
DNC-40-1000-PPV-A (A1 = 1.2566e-3 m^2, A2 = 1.0556e-3 m^2, stroke 1 m), supply
regulated at PS = 6e5 Pa, Mitutoyo AT115-1000 linear encoder (5 um) read by a PCL-711B
card in a 1 ms interrupt routine, a water tank as payload growing from 12 kg to 18 kg at
0.5 kg/s, homing with P1(0) = Patm, P2(0) = PS, x(0) = 0 (piston retracted against its
end stop).

State (7): piston position x (0 = retracted end stop, +x extends the rod), velocity v,
chamber pressures P1 (cap side, area A1), P2 (rod side, A2), the seal's bristle
deflection z, spool position s and its rate (s normalised: -1 .. +1, +1 = fully open
supply -> chamber 1 and chamber 2 -> exhaust). **Pressures are absolute** inside the
model and on the signals ``p1_pa``, ``p2_pa``. The paper's PS = 6e5 Pa is read as the
*gauge* setting of the supply regulator (regulators and Festo ratings are gauge), i.e.
7.01325e5 Pa absolute.

Physics (richer than the paper's eq. (1) design model, which lumps everything into
f2, g2, f3, g3):

* Force balance, eq. (1) second line ``y2' = f2 + g2*y3`` with g2 = 1/M(t),
  y3 = P1*A1 - P2*A2 written with absolute pressures (the rod cross-section sees
  the atmosphere)::

      M(t) a = P1 A1 - P2 A2 - Patm (A1 - A2) - F_f - M'(t) v - M(t) g sin(incl)

  M(t) = piston/rod mass + payload(t); payload(t) = 12 kg + 0.5 kg/s (t - t_fill),
  clipped to [12, 18] kg; the thrust term M'(t) v is the momentum the water (poured
  in at rest) takes from the carriage.
* Seal friction F_f (the paper's d(t)): the LuGre model (``models.friction``), with
  stiction, pre-sliding and the Stribeck curve g(v) = Fc + (Fs - Fc) exp(-(v/vs)^2)::

      dz/dt = v - sigma0 |v| z / g(v),    F_f = sigma0 z + sigma1 dz/dt + sigma2 v

  Initial state z = 0: the seal at rest and relaxed, so at t = 0 the friction force is
  zero and a net force first deflects the seal (pre-sliding, stiffness sigma0: Fc/sigma0
  = 20 um, Fs/sigma0 = 27 um at breakaway) before the piston slides. Any (x, v = 0, z)
  with the net force balanced by sigma0 z, |sigma0 z| <= Fs, is an equilibrium: the
  piston sticks where it stopped.
* Chamber pressures, the adiabatic/polytropic filling law the paper's f3, g3 are
  derived from (MODELS.md sec. 2; Richer & Hurmuzlu 2000, the paper's ref. [3])::

      dPi/dt = n R T / Vi * mdot_i - n Pi / Vi * dVi/dt
      V1 = V01 + A1 x,   V2 = V02 + A2 (L - x)

  n = ``polytropic_index`` (the paper: n = k, adiabatic), R, T = supply temperature.
* Orifice mass flow of each valve edge (supply -> chamber, chamber -> exhaust), the
  paper's gamma factors (the unnumbered definitions after eq. (1)) in the ISO 6358
  form with the critical pressure ratio b as a parameter::

      mdot = Ke * o_e * Pu * phi(Pd/Pu),   Ke = Cd Ao_max sqrt(k/(R T)) (2/(k+1))^((k+1)/(2(k-1)))
      phi(r) = 1                               r <= b          (choked: the paper's 0.58)
             = sqrt(1 - ((r - b)/(1 - b))^2)   b < r <= r_lam  (unchoked)
             = phi(r_lam) (1 - r)/(1 - r_lam)  r > r_lam       (laminar, finite slope at r -> 1)

  With b = 0.528 = (2/(k+1))^(k/(k-1)) this equals the paper's gamma_ib/gamma_ie
  divided by its choked value 0.58 to within 0.6 % over the whole range (tested);
  the flow direction follows the pressure difference (upstream = higher pressure), so
  a chamber above supply or below atmosphere back-flows instead of producing NaN.
  Cd Ao_max is derived from the valve's standard nominal flow (700 l/min for the
  MPYE-5-1/8-HF, ANR, 6 -> 5 bar gauge).
* Valve: spool s follows the normalised command (u - u_null)/5 V through a second-order
  lag (natural frequency ``valve_bandwidth_hz``, damping ``valve_damping_ratio``),
  integrated exactly; the openings of the four edges, with a symmetric underlap d
  (centre leakage, a closed-centre valve at d = 0)::

      supply->1, 2->exhaust:  o = clip((s + d)/(1 + d), 0, 1)
      1->exhaust, supply->2:  o = clip((d - s)/(1 + d), 0, 1)

  the paper's "opening area proportional to the valve command up to Ao_max".
* End stops at x = 0 and x = L: perfectly inelastic, exact clamp (as the valve
  cylinder). In contact the stop holds the piston (v = 0, no outward acceleration), so
  the seal does not slide on the barrel: dz/dt = v - ... = 0 and z keeps the
  deflection it had at the impact; the stop carries its elastic force with the rest of
  the net force. When the net force pulls the piston off the stop, the seal first
  springs back (pre-sliding) and then breaks away at Fs, as anywhere on the stroke.
  Pressures are projected onto [pressure_floor_pa, PS] after each sub-step: an ideal
  relief. With an open supply edge the flow law keeps a chamber within a few hundred
  Pa of PS anyway (the air flows back into the supply); a closed valve trapping a fast
  piston could compress it further. ``true_state()`` counts the projections in
  ``pressure_clamps``.

Integration (kernel ``_step``): classical RK4 on (x, v, P1, P2, z) in equal sub-steps,
one right-hand side (``_rhs``) for the four stages, the spool exact at the stage times,
M(t) at the stage times; the sub-step satisfies h <= integrator_max_substep_s,
h*lambda_p <= 1 and h*lambda_f <= 2, lambda_p an upper estimate of the fastest pressure
or pneumatic-spring eigenvalue (orifice relaxation with the laminar slope), lambda_f
the friction's (``friction.lugre_rate``: the bristle relaxation sigma0 |v|/Fc, which
sets up to 24 sub-steps per 1 ms tick at the move's 0.94 m/s peak, its pre-sliding
oscillation and damping; dissipative, RK4 is stable to 2.785).

Instruments (``instruments.DataAcquisition``, built from the parameters): the encoder
counts x; the DAQ derives v by the backward difference of the counts over the 1 ms tick
and a by the difference of that v (record only); the pressure channels are record-only
transducers through the card's 12-bit A/D (the rig has no pressure sensors and no law
reads them); payload_kg passes the true payload (the bench's record of the tank). The DAQ
samples once per bench tick (``base.DAQ_SAMPLE_PERIOD_S``): the paper's 1 ms interrupt service
routine.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from eh_msgs_util.jit import kernel
from eh_msgs_util import params as _params
from eh_msgs_util.params import param

from ..instruments import DerivedChannel, Transducer
from .base import PlantModel, PlantParameters
from .friction import check_lugre_parameters, lugre, lugre_rate
from .integration import end_stop, substep_count, within
from .timing import tick_rates, tick_timings

__all__ = [
    "PneumaticCylinderParams",
    "PneumaticCylinderModel",
    "flow_function",
    "paper_gamma",
    "benchmark",
    "STANDARD_GRAVITY_M_S2",
    "ANR_DENSITY_KG_M3",
]

#: Standard gravity, for an inclined cylinder (inclination_rad != 0).
STANDARD_GRAVITY_M_S2 = 9.80665
#: Density of air at the ANR reference conditions of ISO 8778 (20 degC, 100 kPa, 65 % RH):
#: the volume unit of "standard nominal flow" (l/min ANR) that Festo and ISO 6358 use.
ANR_DENSITY_KG_M3 = 1.185
#: Rating point of the standard nominal flow (Festo qnN): 6 bar gauge in, 5 bar gauge out.
NOMINAL_FLOW_INLET_GAUGE_PA = 6.0e5
NOMINAL_FLOW_OUTLET_GAUGE_PA = 5.0e5
#: Half range of the valve input around its null: 0 V and 10 V are the fully open ends.
VALVE_HALF_RANGE_V = 5.0
#: RK4 step-size bound h * lambda_p <= this for the pressure and pneumatic-spring modes.
STIFFNESS_STEP_FACTOR = 1.0
#: The friction modes are dissipative: h * lambda_f <= 2, inside RK4's real-axis
#: stability limit 2.785.
FRICTION_STEP_FACTOR = 2.0
#: Upper bound of the sub-step count of one step.
MAX_SUBSTEPS = 100000

# DNC-40-1000 (paper sec. IV): bore 40 mm -> A1; rod 16 mm -> A2 = pi/4 (0.040^2 - 0.016^2).
_A1_M2 = 1.2566e-3
_A2_M2 = 1.0556e-3
# Dead volume of each chamber: 5 mm of cylinder length (end cap, cushioning) plus
# 0.5 m of 6 mm bore tube between valve and cylinder (pi/4 0.006^2 0.5 = 1.4137e-5 m^3).
_TUBE_M3 = math.pi / 4.0 * 0.006**2 * 0.5
_V01_M3 = _A1_M2 * 0.005 + _TUBE_M3
_V02_M3 = _A2_M2 * 0.005 + _TUBE_M3
# Moving mass of the cylinder itself: piston 0.23 kg + 1 m of 16 mm steel rod (7850 kg/m^3).
_PISTON_ROD_KG = 0.23 + math.pi / 4.0 * 0.016**2 * 1.0 * 7850.0

# State vector (float64), updated in place by _step.
_X, _V, _P1, _P2, _Z, _S, _SD, _A_LAST, _CLAMPS = range(9)
_N_STATE = 9  # _A_LAST: last stage's acceleration (sub-step choice); _CLAMPS: pressure projections

# Constants of the kernels (float64 vector, built by _derive from the parameters).
(_A1, _A2, _AR_PA, _V01, _V02, _L, _GSIN,
 _ROD_KG, _M0_KG, _M1_KG, _FILL_RATE, _T_FILL, _T_FULL,
 _FC, _FS, _VS, _SIGMA0, _SIGMA1, _SIGMA2,
 _PS, _PA, _B, _R_LAM, _NRT_KE, _N_POLY, _G_LAM,
 _D, _INV_1D, _WN, _ZETA, _P_MIN, _H_MAX) = range(32)
_N_CONST = 32

# Truth vector (truth_names order).
_T_X, _T_V, _T_A, _T_P1, _T_P2, _T_PAYLOAD, _T_SPOOL, _T_FRICTION, _T_Z = range(9)
_N_TRUTH = 9


@kernel
def flow_function(r: float, b: float, r_lam: float) -> float:
    """phi(r) of the module docstring: normalised mass flux at pressure ratio r = Pd/Pu in [0, 1]."""
    if r <= b:
        return 1.0
    if r <= r_lam:
        t = (r - b) / (1.0 - b)
        return math.sqrt(1.0 - t * t)
    t = (r_lam - b) / (1.0 - b)
    return math.sqrt(1.0 - t * t) * (1.0 - r) / (1.0 - r_lam)


def paper_gamma(r: float, k: float = 1.4) -> float:
    """The paper's gamma_ib / gamma_ie (after eq. 1) at r = Pd/Pu: isentropic nozzle flux.

    sqrt(2/(k-1)) sqrt(r^(2/k) - r^((k+1)/k)) unchoked, (2/(k+1))^((k+1)/(2(k-1))) (= 0.58 for
    k = 1.4) choked, i.e. for r <= (2/(k+1))^(k/(k-1)) = 0.528. For comparison with
    :func:`flow_function` (tests, docs); the model uses the ISO 6358 form.
    """
    crit = (2.0 / (k + 1.0)) ** (k / (k - 1.0))
    if r <= crit:
        return (2.0 / (k + 1.0)) ** ((k + 1.0) / (2.0 * (k - 1.0)))
    return math.sqrt(2.0 / (k - 1.0)) * math.sqrt(max(r ** (2.0 / k) - r ** ((k + 1.0) / k), 0.0))


@dataclasses.dataclass(frozen=True)
class PneumaticCylinderParams(PlantParameters):
    """Parameters of the pneumatic cylinder bench; a unit in every name.

    Pressures: ``*_gauge_pa`` relative to the atmosphere, everything else absolute.
    """

    # --- cylinder DNC-40-1000 (paper sec. IV) ---
    piston_area_1_m2: float = param(_A1_M2, 0.0, 1.0, lo_open=True, doc="cap-side piston area A1 (40 mm bore)")
    piston_area_2_m2: float = param(_A2_M2, 0.0, 1.0, lo_open=True, doc="rod-side annulus area A2 (16 mm rod)")
    stroke_m: float = param(1.0, 0.0, 10.0, lo_open=True, doc="stroke L; end stops at x = 0 and x = L")
    dead_volume_1_m3: float = param(_V01_M3, 0.0, 1.0, lo_open=True,
                                    doc="chamber 1 volume at x = 0 (cylinder end + valve tube)")
    dead_volume_2_m3: float = param(_V02_M3, 0.0, 1.0, lo_open=True,
                                    doc="chamber 2 volume at x = L (cylinder end + valve tube)")
    inclination_rad: float = param(0.0, -math.pi / 2, math.pi / 2,
                                   doc="stroke axis above horizontal (0: horizontal, pi/2: rod lifts)")
    # --- payload: the filling water tank (paper sec. IV) ---
    piston_rod_mass_kg: float = param(_PISTON_ROD_KG, 0.0, 1e4, doc="moving mass of piston and rod")
    payload_initial_kg: float = param(12.0, 0.0, 1e4, lo_open=True, doc="payload before filling")
    payload_final_kg: float = param(18.0, 0.0, 1e4, lo_open=True, doc="payload when the tank is full")
    payload_fill_rate_kg_s: float = param(0.5, 0.0, 1e3, doc="inflow rate of the tank (0: constant payload)")
    payload_fill_start_s: float = param(0.0, 0.0, 1e6, doc="time the filling starts")
    # --- seal friction, LuGre (not in the paper's figures: d(t) of eq. 1) ---
    coulomb_friction_n: float = param(30.0, 0.0, 1e5, doc="Coulomb (sliding) friction F_c of the seals")
    static_friction_n: float = param(40.0, 0.0, 1e5, doc="static (breakaway) friction F_s >= F_c")
    stribeck_velocity_m_s: float = param(0.02, 0.0, 10.0, lo_open=True,
                                         doc="Stribeck velocity v_s: g(v) falls from F_s to F_c")
    bristle_stiffness_n_m: float = param(1.5e6, 0.0, 1e10, lo_open=True,
                                         doc="LuGre sigma0: seal stiffness in pre-sliding (F_c/sigma0 = its travel)")
    bristle_damping_n_s_m: float = param(4.6e3, 0.0, 1e8, doc="LuGre sigma1: damping of the bristle deflection rate")
    viscous_friction_n_s_m: float = param(60.0, 0.0, 1e6, doc="LuGre sigma2: viscous friction")
    # --- air and boundary pressures ---
    supply_pressure_gauge_pa: float = param(6.0e5, 0.0, 5e6, lo_open=True,
                                            doc="supply regulator setting PS (gauge)")
    atmospheric_pressure_pa: float = param(101325.0, 1e3, 2e5, doc="atmosphere Patm (absolute): exhaust")
    supply_temperature_k: float = param(293.15, 150.0, 500.0, doc="air temperature T (supply and chambers)")
    heat_capacity_ratio: float = param(1.4, 1.0, 2.0, lo_open=True, doc="k = cp/cv of air")
    gas_constant_j_kg_k: float = param(287.05, 1.0, 1e4, doc="specific gas constant R of air")
    polytropic_index: float = param(1.4, 1.0, 2.0, unit="1", doc="n of the chamber law (n = k adiabatic, 1 isothermal)")
    # --- valve MPYE-5-1/8-HF-010-B ---
    valve_nominal_flow_l_min: float = param(700.0, 0.0, 1e5, lo_open=True,
                                            doc="standard nominal flow qnN (l/min ANR, 6 -> 5 bar gauge)")
    critical_pressure_ratio: float = param(0.528, 0.0, 0.99, doc="critical pressure ratio b of the edges")
    laminar_pressure_ratio: float = param(0.995, 0.5, 0.99999, hi_open=True,
                                          doc="r above which the edge flow turns linear in (1 - r)")
    valve_null_voltage_v: float = param(5.0, 0.0, 10.0, doc="input of the closed centre (s = 0)")
    valve_underlap: float = param(0.005, 0.0, 0.5, unit="1",
                                  doc="underlap d as a fraction of full opening (centre leak)")
    valve_bandwidth_hz: float = param(100.0, 0.0, 1e4, lo_open=True, doc="spool natural frequency")
    valve_damping_ratio: float = param(0.7, 0.0, 10.0, lo_open=True, doc="spool damping ratio")
    # --- instruments: encoder, the DAQ's derived channels, record-only pressure channels ---
    position_resolution_m: float = param(5e-6, 0.0, 1.0, doc="linear encoder count (0 = ideal, no quantisation)")
    velocity_filter_hz: float = param(0.0, 0.0, 1e5, doc="DAQ: corner of the first-order low-pass on the "
                                      "backward difference of the counts, v_m_s (0 = the raw difference)")
    acceleration_filter_hz: float = param(0.0, 0.0, 1e5, doc="DAQ: corner of the first-order low-pass on the "
                                          "backward difference of v_m_s, a_m_s2 (0 = raw; a record channel)")
    pressure_noise_std_pa: float = param(300.0, 0.0, 1e6, doc="noise std of the p1_pa, p2_pa record transducers")
    pressure_adc_bits: int = param(12, 0, 24, doc="A/D bits of the pressure channels (0 = ideal)")
    pressure_full_scale_pa: float = param(1.0e6, 0.0, 1e8, lo_open=True,
                                          doc="absolute pressure transducer range 0..FS (the A/D span)")
    seed: int = param(0, 0, 2**63 - 1, unit="1", doc="seed of the transducer-noise generator")
    # --- initial state: homing (paper sec. IV) ---
    initial_position_m: float = param(0.0, 0.0, 10.0, doc="x(0), 0 = retracted end stop")
    initial_pressure_1_gauge_pa: float = param(0.0, -1e5, 5e6, doc="P1(0) gauge (homing: atmosphere)")
    initial_pressure_2_gauge_pa: float = param(6.0e5, -1e5, 5e6, doc="P2(0) gauge (homing: supply)")
    initial_valve_voltage_v: float = param(0.0, 0.0, 10.0, doc="spool position at t = 0 (homing: 0 V)")
    # --- numerics ---
    pressure_floor_pa: float = param(1.0e3, 0.0, 1e5, lo_open=True, doc="lowest absolute chamber pressure")
    integrator_max_substep_s: float = param(5e-4, 0.0, 1e-2, lo_open=True, doc="largest RK4 sub-step")

    def __post_init__(self) -> None:
        _params.validate_fields(self)
        if self.piston_area_2_m2 > self.piston_area_1_m2:
            raise ValueError(
                f"parameter 'piston_area_2_m2' = {self.piston_area_2_m2!r} out of range: must be <= "
                f"piston_area_1_m2 = {self.piston_area_1_m2!r} (the rod takes area from chamber 2)"
            )
        check_lugre_parameters(self.coulomb_friction_n, self.static_friction_n)
        if self.payload_final_kg < self.payload_initial_kg:
            raise ValueError(
                f"parameter 'payload_final_kg' = {self.payload_final_kg!r} out of range: must be >= "
                f"payload_initial_kg = {self.payload_initial_kg!r} (the tank fills)"
            )
        if not self.critical_pressure_ratio < self.laminar_pressure_ratio:
            raise ValueError(
                f"parameter 'laminar_pressure_ratio' = {self.laminar_pressure_ratio!r} out of range: must be > "
                f"critical_pressure_ratio = {self.critical_pressure_ratio!r}"
            )
        if self.initial_position_m > self.stroke_m:
            raise ValueError(
                f"parameter 'initial_position_m' = {self.initial_position_m!r} out of range: allowed "
                f"0 <= initial_position_m <= stroke_m = {self.stroke_m:g}"
            )
        # The initial pressures against the supply and the floor: checked by
        # check_initial_state() when a model is built, not here, so that a run-time
        # supply drop below the (homing) P2(0) = PS is not refused (docs/faults.md).

    def check_initial_state(self) -> None:
        """Start-up only: ValueError if P1(0) or P2(0) lies outside [pressure floor, supply].

        Called by :class:`PneumaticCylinderModel` on construction. Not part of
        ``__post_init__``: a change while running (``update_parameters``, a scenario's
        ``set`` event) validates the merged parameters again, and a supply below the
        initial pressure is a sensible change there (the initial state is long gone).
        """
        ps = self.supply_pressure_gauge_pa
        floor_g = self.pressure_floor_pa - self.atmospheric_pressure_pa
        for name in ("initial_pressure_1_gauge_pa", "initial_pressure_2_gauge_pa"):
            p = getattr(self, name)
            if not floor_g <= p <= ps:
                raise ValueError(
                    f"parameter {name!r} = {p!r} out of range: allowed pressure_floor_pa - "
                    f"atmospheric_pressure_pa ({floor_g:g}) <= {name} <= supply_pressure_gauge_pa ({ps:g})"
                )

    # ------------------------------------------------------------ derived values
    @property
    def supply_pressure_pa(self) -> float:
        """Absolute supply pressure PS + Patm."""
        return self.supply_pressure_gauge_pa + self.atmospheric_pressure_pa

    def choked_flux_coefficient(self) -> float:
        """sqrt(k/(R T)) (2/(k+1))^((k+1)/(2(k-1))) in s/m: choked mass flux per (area * Pu)."""
        k, R, T = self.heat_capacity_ratio, self.gas_constant_j_kg_k, self.supply_temperature_k
        return math.sqrt(k / (R * T)) * (2.0 / (k + 1.0)) ** ((k + 1.0) / (2.0 * (k - 1.0)))

    def effective_area_m2(self) -> float:
        """Cd*Ao_max of one fully open edge, from the standard nominal flow (ANR, 6 -> 5 bar gauge)."""
        pa = self.atmospheric_pressure_pa
        pu = NOMINAL_FLOW_INLET_GAUGE_PA + pa
        pd = NOMINAL_FLOW_OUTLET_GAUGE_PA + pa
        mdot = self.valve_nominal_flow_l_min / 60000.0 * ANR_DENSITY_KG_M3
        phi = flow_function(pd / pu, self.critical_pressure_ratio, self.laminar_pressure_ratio)
        return mdot / (self.choked_flux_coefficient() * pu * phi)

    def payload_kg(self, t_s: float) -> float:
        """Payload M_p(t): the tank fills at payload_fill_rate_kg_s from payload_fill_start_s."""
        m0, m1, rate = self.payload_initial_kg, self.payload_final_kg, self.payload_fill_rate_kg_s
        if rate <= 0.0 or t_s <= self.payload_fill_start_s:
            return m0
        return min(m1, m0 + rate * (t_s - self.payload_fill_start_s))


# ------------------------------------------------------------------ kernels
@kernel
def _edge_flow(p_from: float, p_to: float, b: float, r_lam: float) -> float:
    """Mass flow of one fully open edge from p_from to p_to, divided by Ke: Pu phi(Pd/Pu), signed.

    Upstream is the higher pressure: a negative value is a back-flow (to p_from).
    """
    if p_from >= p_to:
        return p_from * flow_function(p_to / p_from, b, r_lam)
    return -(p_to * flow_function(p_from / p_to, b, r_lam))


@kernel
def _openings(s: float, d: float, inv_1d: float) -> tuple[float, float]:
    """Openings (o_a, o_b) of the valve edges at spool position s, each <= 1 (an edge with o <= 0 is shut).

    o_a: supply -> 1 and 2 -> exhaust, (s + d)/(1 + d); o_b: 1 -> exhaust and supply -> 2,
    (d - s)/(1 + d); s saturated at +-1, d the underlap.
    """
    sc = 1.0 if s > 1.0 else (-1.0 if s < -1.0 else s)
    oa = (sc + d) * inv_1d
    ob = (d - sc) * inv_1d
    return (1.0 if oa > 1.0 else oa), (1.0 if ob > 1.0 else ob)


@kernel
def _mass_flows(p1: float, p2: float, oa: float, ob: float, c: np.ndarray) -> tuple[float, float]:
    """Net mass flows into chambers 1 and 2, divided by Ke (the four edges of the 5/3 valve)."""
    ps, pa, b, r_lam = c[_PS], c[_PA], c[_B], c[_R_LAM]
    q1 = 0.0
    q2 = 0.0
    if oa > 0.0:
        q1 += oa * _edge_flow(ps, p1, b, r_lam)  # supply -> 1
        q2 -= oa * _edge_flow(p2, pa, b, r_lam)  # 2 -> exhaust
    if ob > 0.0:
        q1 -= ob * _edge_flow(p1, pa, b, r_lam)  # 1 -> exhaust
        q2 += ob * _edge_flow(ps, p2, b, r_lam)  # supply -> 2
    return q1, q2


@kernel
def _payload(t: float, c: np.ndarray) -> tuple[float, float]:
    """(payload M_p(t), dM_p/dt): the tank fills at the fill rate from t_fill up to the final mass."""
    rate, t_fill = c[_FILL_RATE], c[_T_FILL]
    if rate <= 0.0 or t <= t_fill:
        m = c[_M0_KG]
    else:
        m = c[_M0_KG] + rate * (t - t_fill)
        if m > c[_M1_KG]:
            m = c[_M1_KG]
    return m, (rate if rate > 0.0 and t_fill <= t < c[_T_FULL] else 0.0)


@kernel
def _force_balance(x: float, v: float, p1: float, p2: float, z: float, m: float, mdot: float,
                   c: np.ndarray) -> tuple[float, float, float]:
    """(acceleration, seal friction force, dz/dt): eq. (1) second line with LuGre friction.

    M a = P1 A1 - P2 A2 - Patm (A1 - A2) - F_f - M' v - M g sin(incl); at an end stop no
    outward acceleration (the stop holds the piston).
    """
    f, dz = lugre(v, z, c[_FC], c[_FS], c[_VS], c[_SIGMA0], c[_SIGMA1], c[_SIGMA2])
    a = (p1 * c[_A1] - p2 * c[_A2] - c[_AR_PA] - f - mdot * v) / m - c[_GSIN]
    if x <= 0.0:
        if a < 0.0:
            a = 0.0
    elif x >= c[_L]:
        if a > 0.0:
            a = 0.0
    return a, f, dz


@kernel
def _rhs(x: float, v: float, p1: float, p2: float, z: float, oa: float, ob: float, m: float, mdot: float,
         c: np.ndarray) -> tuple[float, float, float, float, float]:
    """d/dt (x, v, P1, P2, z) at edge openings (oa, ob), moving mass m and its rate mdot."""
    a, _f, dz = _force_balance(x, v, p1, p2, z, m, mdot, c)
    q1, q2 = _mass_flows(p1, p2, oa, ob, c)
    L = c[_L]
    xc = 0.0 if x < 0.0 else (L if x > L else x)
    n = c[_N_POLY]
    # chamber laws: dPi/dt = n R T/Vi mdot_i - n Pi/Vi dVi/dt
    dp1 = (c[_NRT_KE] * q1 - n * p1 * c[_A1] * v) / (c[_V01] + c[_A1] * xc)
    dp2 = (c[_NRT_KE] * q2 + n * p2 * c[_A2] * v) / (c[_V02] + c[_A2] * (L - xc))
    return v, a, dp1, dp2, dz


@kernel
def _pressure_rate(x: float, p1: float, p2: float, m: float, s_abs: float, c: np.ndarray) -> float:
    """Upper estimate (1/s) of the fastest pressure or pneumatic-spring eigenvalue, spool up to |s_abs|.

    The orifice relaxation n R T Ke (open edges) phi'max / min(V1, V2), phi'max the laminar
    slope (the steepest anywhere), and the pneumatic-spring frequency sqrt(n (P1 A1^2/V1 +
    P2 A2^2/V2)/M).
    """
    L, A1, A2, d = c[_L], c[_A1], c[_A2], c[_D]
    xc = 0.0 if x < 0.0 else (L if x > L else x)
    V1 = c[_V01] + A1 * xc
    V2 = c[_V02] + A2 * (L - xc)
    # both edges of a chamber at most fully open together: o_a + o_b <= 1 + 2d/(1+d) < 2
    open_sum = ((1.0 if 1.0 < s_abs else s_abs) + 2.0 * d) * c[_INV_1D] + 1e-12
    open_sum = open_sum if open_sum < 2.0 else 2.0
    lam_p = c[_G_LAM] * open_sum / (V2 if V2 < V1 else V1)
    lam_m = math.sqrt(c[_N_POLY] * (p1 * A1 * A1 / V1 + p2 * A2 * A2 / V2) / m)
    return lam_m if lam_m > lam_p else lam_p


@kernel
def _lag_transition(wn: float, zeta: float, h: float) -> tuple[float, float, float, float]:
    """Phi(h) = expm(M h), M = [[0, 1], [-wn^2, -2 zeta wn]]: the spool's exact update over h.

    For s'' + 2 zeta wn s' + wn^2 (s - u) = 0 with u held, e = s - u: [e, s'](t + h) =
    Phi(h) [e, s'](t). The closed form of ``integration.second_order_lag_transition`` in real
    arithmetic: Phi = exp(-zeta wn h) [(C + zeta wn S) I + S M], C, S = cos(w h), sin(w h)/w
    with w = wn sqrt(1 - zeta^2) (cosh, sinh for zeta > 1; 1, h at the critical limit).
    """
    q = zeta * zeta - 1.0
    w = wn * math.sqrt(-q if q < 0.0 else q)
    if w * h < 1e-8:
        cw, sw = 1.0, h
    elif q < 0.0:
        cw, sw = math.cos(w * h), math.sin(w * h) / w
    else:
        cw, sw = math.cosh(w * h), math.sinh(w * h) / w
    decay = zeta * wn
    g = math.exp(-decay * h)
    a = cw + decay * sw
    return g * a, g * sw, -g * sw * (wn * wn), g * (a - 2.0 * decay * sw)


@kernel
def _step(y: np.ndarray, c: np.ndarray, target: float, t0: float, dt: float) -> int:
    """One tick: hold the spool target over dt; ``y`` updated in place; returns the sub-step count.

    Classical RK4 on (x, v, P1, P2, z) in n equal sub-steps, the spool exact at the stage
    times (t, t + h/2, t + h), M(t) at the stage times; after each sub-step the inelastic
    end stops and the pressure bounds [floor, PS].
    """
    x, v, p1, p2, z, s, sd = y[_X], y[_V], y[_P1], y[_P2], y[_Z], y[_S], y[_SD]
    m0 = c[_ROD_KG] + _payload(t0, c)[0]
    # sub-step count: h <= h_max, h lambda_p <= 1, h lambda_f <= 2 (v allowed to grow by |a| dt)
    s_abs = abs(s) if abs(s) > abs(target) else abs(target)
    lam_p = _pressure_rate(x, p1, p2, m0, s_abs, c)
    lam_f = lugre_rate(abs(v) + abs(y[_A_LAST]) * dt, c[_FC], c[_FS], c[_VS], c[_SIGMA0], c[_SIGMA1],
                       c[_SIGMA2], 1.0 / m0)
    n = substep_count(dt, c[_H_MAX], lam_p, STIFFNESS_STEP_FACTOR, MAX_SUBSTEPS)
    m = substep_count(dt, c[_H_MAX], lam_f, FRICTION_STEP_FACTOR, MAX_SUBSTEPS)
    if m > n:
        n = m
    h = dt / n
    h2 = 0.5 * h
    h6 = h / 6.0
    m11, m12, _m21, _m22 = _lag_transition(c[_WN], c[_ZETA], h2)
    e11, e12, e21, e22 = _lag_transition(c[_WN], c[_ZETA], h)
    d, inv_1d = c[_D], c[_INV_1D]
    L, pmin, pmax, rod = c[_L], c[_P_MIN], c[_PS], c[_ROD_KG]
    clamps = 0
    a_last = y[_A_LAST]
    oa, ob = _openings(s, d, inv_1d)
    for i in range(n):
        ta = t0 + i * h
        mpa, mda = _payload(ta, c)
        mpb, mdb = _payload(ta + h2, c)
        mpc, mdc = _payload(ta + h, c)
        ma, mb, mc = rod + mpa, rod + mpb, rod + mpc
        # spool, exact: at t + h/2 and t + h
        e = s - target
        s_mid = target + m11 * e + m12 * sd
        s_end = target + e11 * e + e12 * sd
        sd_end = e21 * e + e22 * sd
        k1x, k1v, k1p, k1q, k1z = _rhs(x, v, p1, p2, z, oa, ob, ma, mda, c)
        oa, ob = _openings(s_mid, d, inv_1d)
        k2x, k2v, k2p, k2q, k2z = _rhs(x + h2 * k1x, v + h2 * k1v, p1 + h2 * k1p, p2 + h2 * k1q, z + h2 * k1z,
                                       oa, ob, mb, mdb, c)
        k3x, k3v, k3p, k3q, k3z = _rhs(x + h2 * k2x, v + h2 * k2v, p1 + h2 * k2p, p2 + h2 * k2q, z + h2 * k2z,
                                       oa, ob, mb, mdb, c)
        oa, ob = _openings(s_end, d, inv_1d)
        k4x, k4v, k4p, k4q, k4z = _rhs(x + h * k3x, v + h * k3v, p1 + h * k3p, p2 + h * k3q, z + h * k3z,
                                       oa, ob, mc, mdc, c)
        x += h6 * (k1x + 2.0 * (k2x + k3x) + k4x)
        v += h6 * (k1v + 2.0 * (k2v + k3v) + k4v)
        p1 += h6 * (k1p + 2.0 * (k2p + k3p) + k4p)
        p2 += h6 * (k1q + 2.0 * (k2q + k3q) + k4q)
        z += h6 * (k1z + 2.0 * (k2z + k3z) + k4z)
        s, sd = s_end, sd_end
        a_last = k4v
        # inelastic end stops (exact clamp); z is kept: the held piston does not slide
        x, v = end_stop(x, v, 0.0, L)
        # physical pressures: within [floor, PS]
        p1, out1 = within(p1, pmin, pmax)
        p2, out2 = within(p2, pmin, pmax)
        clamps += out1 + out2
    y[_X], y[_V], y[_P1], y[_P2], y[_Z], y[_S], y[_SD] = x, v, p1, p2, z, s, sd
    y[_A_LAST] = a_last
    y[_CLAMPS] += clamps
    return n


@kernel
def _truth(y: np.ndarray, c: np.ndarray, t: float, out: np.ndarray) -> None:
    """The truth vector (truth_names order) at state ``y`` and time ``t`` into ``out``."""
    mp, mdot = _payload(t, c)
    a, f, _dz = _force_balance(y[_X], y[_V], y[_P1], y[_P2], y[_Z], c[_ROD_KG] + mp, mdot, c)
    s = y[_S]
    out[_T_X] = y[_X]
    out[_T_V] = y[_V]
    out[_T_A] = a
    out[_T_P1] = y[_P1]
    out[_T_P2] = y[_P2]
    out[_T_PAYLOAD] = mp
    out[_T_SPOOL] = 1.0 if s > 1.0 else (-1.0 if s < -1.0 else s)
    out[_T_FRICTION] = f
    out[_T_Z] = y[_Z]


class PneumaticCylinderModel(PlantModel[PneumaticCylinderParams]):
    """Pneumatic cylinder with a 5/3 proportional valve and a filling payload; see the module docstring.

    ``update_parameters(changes)`` (from :class:`RuntimeParameters`) changes parameters
    while running; the state is kept, ``_derive()`` rebuilds the kernel constants and
    reconfigures the instruments (the DAQ keeps its filter state).
    """

    params_class = PneumaticCylinderParams
    bench = "pneumatic_cylinder"
    signal_names = ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "payload_kg")
    #: noiseless physical quantities (``truth_values()``): the measured ones first, then the
    #: spool position (normalised, clipped to its travel), the seal friction force (the
    #: LuGre F_f on the piston, + opposes extension) and the bristle deflection z
    truth_names = ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "payload_kg", "spool_opening",
                   "friction_force_n", "bristle_deflection_m")
    command_name = "valve_voltage_V"
    command_limits = (0.0, 10.0)
    #: read only by reset(): refused by update_parameters. position_resolution_m too: another
    #: encoder is another rig, and the DAQ's last count (its velocity's memory) is in the old unit.
    startup_only_parameters = frozenset({
        "seed", "initial_position_m", "initial_pressure_1_gauge_pa", "initial_pressure_2_gauge_pa",
        "initial_valve_voltage_v", "position_resolution_m",
    })

    def _derive(self) -> None:
        """Everything computed from self.params outside reset(); the state is not touched."""
        p = self.params
        #: the watchdog's command: the valve's closed centre
        self.safe_command = p.valve_null_voltage_v
        self._ps = p.supply_pressure_pa
        self._pa = p.atmospheric_pressure_pa
        self._L = p.stroke_m
        self._ke = p.effective_area_m2() * p.choked_flux_coefficient()  # Ke, kg/(s Pa)
        nrt = p.polytropic_index * p.gas_constant_j_kg_k * p.supply_temperature_k
        b, r_lam = p.critical_pressure_ratio, p.laminar_pressure_ratio
        t_lam = (r_lam - b) / (1.0 - b)
        A1, A2 = p.piston_area_1_m2, p.piston_area_2_m2
        c = np.zeros(_N_CONST)
        c[_A1], c[_A2] = A1, A2
        c[_AR_PA] = (A1 - A2) * p.atmospheric_pressure_pa  # the rod cross-section sees the atmosphere
        c[_V01], c[_V02], c[_L] = p.dead_volume_1_m3, p.dead_volume_2_m3, p.stroke_m
        c[_GSIN] = STANDARD_GRAVITY_M_S2 * math.sin(p.inclination_rad)
        c[_ROD_KG], c[_M0_KG], c[_M1_KG] = p.piston_rod_mass_kg, p.payload_initial_kg, p.payload_final_kg
        c[_FILL_RATE], c[_T_FILL], c[_T_FULL] = p.payload_fill_rate_kg_s, p.payload_fill_start_s, self._fill_end_time()
        c[_FC], c[_FS], c[_VS] = p.coulomb_friction_n, p.static_friction_n, p.stribeck_velocity_m_s
        c[_SIGMA0], c[_SIGMA1], c[_SIGMA2] = p.bristle_stiffness_n_m, p.bristle_damping_n_s_m, p.viscous_friction_n_s_m
        c[_PS], c[_PA], c[_B], c[_R_LAM] = self._ps, self._pa, b, r_lam
        c[_NRT_KE], c[_N_POLY] = nrt * self._ke, p.polytropic_index
        # n R T Ke times the laminar slope |d phi/d r| (the steepest anywhere): bounds the stiffness
        c[_G_LAM] = nrt * self._ke * math.sqrt(1.0 - t_lam * t_lam) / (1.0 - r_lam)
        c[_D], c[_INV_1D] = p.valve_underlap, 1.0 / (1.0 + p.valve_underlap)
        c[_WN], c[_ZETA] = 2.0 * math.pi * p.valve_bandwidth_hz, p.valve_damping_ratio
        c[_P_MIN], c[_H_MAX] = p.pressure_floor_pa, p.integrator_max_substep_s
        self._c = c
        self._configure_instruments(*self._instrument_channels())

    def _instrument_channels(self) -> tuple[list[Transducer], list[DerivedChannel]]:
        """The rig's measurement chain (paper sec. IV), from the parameters."""
        p = self.params
        index = self.truth_names.index
        transducers = [
            # MITUTOYO AT115-1000 linear encoder: counts of 5 um, no noise
            Transducer.encoder("x_m", index("x_m"), p.position_resolution_m),
            # record-only pressure transducers, 0..10 bar absolute, through the PCL-711B's 12-bit A/D
            Transducer.adc("p1_pa", index("p1_pa"), 0.0, p.pressure_full_scale_pa, p.pressure_adc_bits,
                           noise_std=p.pressure_noise_std_pa),
            Transducer.adc("p2_pa", index("p2_pa"), 0.0, p.pressure_full_scale_pa, p.pressure_adc_bits,
                           noise_std=p.pressure_noise_std_pa),
            # the tank's mass as it is: the record of the paper's varying payload, no sensor
            Transducer("payload_kg", index("payload_kg")),
        ]
        derived = [
            # the DAQ's velocity: backward difference of the counts over the tick (+ optional low-pass)
            DerivedChannel("v_m_s", "x_m", "difference", 1, p.velocity_filter_hz),
            # and the difference of that velocity (a record channel: the law reads x and v)
            DerivedChannel("a_m_s2", "v_m_s", "difference", 2, p.acceleration_filter_hz),
        ]
        return transducers, derived

    def _fill_end_time(self) -> float:
        p = self.params
        if p.payload_fill_rate_kg_s <= 0.0:
            return p.payload_fill_start_s
        return p.payload_fill_start_s + (p.payload_final_kg - p.payload_initial_kg) / p.payload_fill_rate_kg_s

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Back to the initial (homing) state, seal relaxed (z = 0); DAQ re-seeded from params.seed."""
        p = self.params
        y = np.zeros(_N_STATE)
        y[_X] = float(p.initial_position_m)
        # within [floor, PS]: equal to the parameters at start-up (checked on construction);
        # after a run-time supply drop, the homing P2(0) = PS is the supply now
        y[_P1] = min(p.initial_pressure_1_gauge_pa + self._pa, self._ps)
        y[_P2] = min(p.initial_pressure_2_gauge_pa + self._pa, self._ps)
        y[_S] = self._spool_target(p.initial_valve_voltage_v)
        self._y = y
        self._u = p.initial_valve_voltage_v
        self._reset_clock()
        self.instruments.reset(p.seed)

    def _spool_target(self, u: float) -> float:
        """Normalised spool position the valve settles at for input u (V), unclipped."""
        return (u - self.params.valve_null_voltage_v) / VALVE_HALF_RANGE_V

    def step(self, command: float, dt_s: float) -> None:
        """Hold ``command`` (V; clamped to command_limits; NaN -> safe_command) for ``dt_s``."""
        u, dt = self._hold(command, dt_s)
        self._substeps_last = _step(self._y, self._c, self._spool_target(u), self._t, dt)
        self._advance_clock(dt)

    # ---------------------------------------------------------------- outputs
    def truth_values(self) -> np.ndarray:
        """The true physical quantities at time_s, in ``truth_names`` order (a fresh array)."""
        out = np.empty(_N_TRUTH)
        _truth(self._y, self._c, self._t, out)
        return out

    def measure_values(self) -> list[float]:
        """One DAQ sample (``signal_names`` order, plain floats): advances the DAQ's filters by a tick.

        x_m: encoder count times position_resolution_m (no noise: a digital encoder);
        v_m_s: backward difference of the counts since the last sample over the 1 ms tick,
        optionally low-passed (``velocity_filter_hz``), what the rig's computer gets;
        a_m_s2: the difference of that velocity (``acceleration_filter_hz``; a record
        channel, no law reads it); p1_pa, p2_pa: absolute, transducer noise then a
        unipolar A/D over [0, pressure_full_scale_pa) (record channels: the paper's rig
        has no pressure sensors); payload_kg: the true payload (the record of the tank's
        filling). The node and the in-process loop call it once per tick.
        """
        return self.instruments.sample(self.truth_values())

    def chamber_volumes_m3(self) -> tuple[float, float]:
        """(V1, V2) at the current position."""
        p = self.params
        x = min(max(float(self._y[_X]), 0.0), self._L)
        return p.dead_volume_1_m3 + p.piston_area_1_m2 * x, p.dead_volume_2_m3 + p.piston_area_2_m2 * (self._L - x)

    def mass_flows_kg_s(self) -> tuple[float, float]:
        """Net mass flows (into chamber 1, into chamber 2) at the current state."""
        c = self._c
        oa, ob = _openings(float(self._y[_S]), c[_D], c[_INV_1D])
        q1, q2 = _mass_flows(float(self._y[_P1]), float(self._y[_P2]), oa, ob, c)
        return self._ke * q1, self._ke * q2

    def true_state(self) -> dict[str, float]:
        """Noiseless physical state (tests and analysis); pressures absolute."""
        p = self.params
        truth = dict(zip(self.truth_names, self.truth_values().tolist()))
        x, p1, p2 = truth["x_m"], truth["p1_pa"], truth["p2_pa"]
        v1, v2 = self.chamber_volumes_m3()
        rt = p.gas_constant_j_kg_k * p.supply_temperature_k
        q1, q2 = self.mass_flows_kg_s()
        return {
            "time_s": self._t,
            "x_m": x,
            "v_m_s": truth["v_m_s"],
            "a_m_s2": truth["a_m_s2"],
            "p1_pa": p1,
            "p2_pa": p2,
            "ps_pa": self._ps,
            "patm_pa": self._pa,
            "force_n": (p1 * p.piston_area_1_m2 - p2 * p.piston_area_2_m2
                        - self._pa * (p.piston_area_1_m2 - p.piston_area_2_m2)),
            "y3_n": p1 * p.piston_area_1_m2 - p2 * p.piston_area_2_m2,
            "volume_1_m3": v1,
            "volume_2_m3": v2,
            "air_mass_1_kg": p1 * v1 / rt,
            "air_mass_2_kg": p2 * v2 / rt,
            "mass_flow_1_kg_s": q1,
            "mass_flow_2_kg_s": q2,
            "moving_mass_kg": p.piston_rod_mass_kg + truth["payload_kg"],
            "payload_kg": truth["payload_kg"],
            "spool": float(self._y[_S]),
            "spool_opening": truth["spool_opening"],
            "spool_rate_1_s": float(self._y[_SD]),
            "command_V": self._u,
            "friction_force_n": truth["friction_force_n"],
            "bristle_deflection_m": truth["bristle_deflection_m"],
            "end_stop_contact": -1.0 if x <= 0.0 else 1.0 if x >= self._L else 0.0,
            "pressure_clamps": float(self._y[_CLAMPS]),
            "substeps_last_step": float(self._substeps_last),
        }


def benchmark(seconds: float = 5.0, dt_s: float = 1e-3, params: PneumaticCylinderParams | None = None,
              repeats: int = 3) -> dict[str, float]:
    """Time model.step (and step + measure) at dt_s; prints and returns the figures.

    Command 5 V + 0.4 V sin(2 pi 0.5 t) from the homing state: the piston leaves the stop,
    travels and reverses, and spends time near zero velocity (stick-slip). Also times the
    worst case of the pressure modes, the valve fully open with the piston pinned at x = 0
    (small chamber, laminar edge). Best of ``repeats`` runs, after one warm-up step (the
    kernels' compilation or cache load is not timed; ``first_step_s`` is).
    """
    params = params or PneumaticCylinderParams()
    n = int(round(seconds / dt_s))
    cmds = [5.0 + 0.4 * math.sin(math.pi * k * dt_s) for k in range(n)]
    t0 = time.perf_counter()
    warm = PneumaticCylinderModel(params)
    warm.step(5.0, dt_s)
    warm.measure()
    first_step_s = time.perf_counter() - t0
    counted = PneumaticCylinderModel(params)  # the sub-steps of the commanded run (untimed)
    substeps = 0
    for u in cmds:
        counted.step(u, dt_s)
        substeps += counted._substeps_last
    t_step, t_both, t_stop = tick_timings(PneumaticCylinderModel, params, cmds, dt_s, 0.0, repeats)
    out = {
        **tick_rates(seconds, n, t_step, t_both),
        "step_at_end_stop_us": 1e6 * t_stop / n,
        "substeps_per_step": substeps / n,
        "first_step_s": first_step_s,
    }
    print(
        f"pneumatic_cylinder @ dt={dt_s * 1e3:g} ms: step {out['step_us']:.2f} us "
        f"({out['real_time_factor']:.0f}x real time, {out['substeps_per_step']:.2f} sub-steps per step); "
        f"step+measure {out['step_plus_measure_us']:.2f} us ({out['real_time_factor_with_measure']:.0f}x); "
        f"valve open, pinned at x = 0: {out['step_at_end_stop_us']:.2f} us; "
        f"first step (compile or cache load) {out['first_step_s']:.2f} s"
    )
    return out


if __name__ == "__main__":  # python -m eh_plant_sim.models.pneumatic_cylinder
    benchmark()
