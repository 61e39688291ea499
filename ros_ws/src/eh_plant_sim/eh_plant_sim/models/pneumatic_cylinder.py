"""Pneumatic servo cylinder with a 5/3 proportional valve (Huang & Tsai 2008, WCICA 2008).

Pure Python (no rclpy). Equation numbers refer to the paper
(``shared/seeds/huang_tsai_2008_fat_amssc_pneumatic.txt``); the full documentation
with the origin of every number is ``docs/plants/pneumatic_cylinder.md``.

The rig of the paper (sec. IV): Festo MPYE-5-1/8-HF-010-B proportional directional
control valve (0-10 V, closed centre near 5 V) and a double-acting single-rod cylinder
DNC-40-1000-PPV-A (A1 = 1.2566e-3 m^2, A2 = 1.0556e-3 m^2, stroke 1 m), supply
regulated at PS = 6e5 Pa, Mitutoyo AT115-1000 linear encoder (5 um), a water tank as
payload growing from 12 kg to 18 kg at 0.5 kg/s, homing with P1(0) = Patm,
P2(0) = PS, x(0) = 0 (piston retracted against its end stop).

State (6): piston position x (0 = retracted end stop, +x extends the rod), velocity v,
chamber pressures P1 (cap side, area A1), P2 (rod side, A2), spool position s and its
rate (s normalised: -1 .. +1, +1 = fully open supply -> chamber 1 and chamber 2 ->
exhaust). **Pressures are absolute** inside the model and on the signals ``p1_pa``,
``p2_pa``. The paper's PS = 6e5 Pa is read as the *gauge* setting of the supply
regulator (regulators and Festo ratings are gauge), i.e. 7.01325e5 Pa absolute.

Physics (richer than the paper's eq. (1) design model, which lumps everything into
f2, g2, f3, g3):

* Force balance, eq. (1) second line ``y2' = f2 + g2*y3`` with g2 = 1/M(t),
  y3 = P1*A1 - P2*A2 written with absolute pressures (the rod cross-section sees
  the atmosphere)::

      M(t) a = P1 A1 - P2 A2 - Patm (A1 - A2) - F_f(v) - M'(t) v - M(t) g sin(incl)

  M(t) = piston/rod mass + payload(t); payload(t) = 12 kg + 0.5 kg/s (t - t_fill),
  clipped to [12, 18] kg; the thrust term M'(t) v is the momentum the water (poured
  in at rest) takes from the carriage. Friction: Stribeck + Coulomb + viscous,
  regularised at zero velocity::

      F_f = [Fc + (Fs - Fc) exp(-(v/vs)^2)] tanh(v/v_eps) + b v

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
  cylinder). Pressures are projected onto [pressure_floor_pa, PS] after each
  sub-step: an ideal relief. With an open supply edge the flow law keeps a chamber
  within a few hundred Pa of PS anyway (the air flows back into the supply); a closed
  valve trapping a fast piston could compress it further. ``true_state()`` counts the
  projections in ``pressure_clamps``.

Integration: classical RK4 on (x, v, P1, P2) in equal sub-steps, the spool exact at the
stage times, M(t) at the stage times; the sub-step satisfies h <= integrator_max_substep_s,
h*lambda_p <= 1 and h*lambda_f <= 2, lambda_p an upper estimate of the fastest pressure
or pneumatic-spring eigenvalue (orifice relaxation with the laminar slope), lambda_f the
friction slope (dissipative; RK4 is stable to 2.785). Plain floats inside ``step``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from .. import params as _params
from ..params import param
from .base import RuntimeParameters
from .integration import second_order_lag_transition, substep_count
from .sensors import adc_scale, quantise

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
#: RK4 step-size bound h * lambda_max <= this (stability limit 2.785 on the real axis).
STIFFNESS_STEP_FACTOR = 1.0
#: The friction mode (its slope Fs/v_eps/M near v = 0) is dissipative: h * lambda_f <= 2,
#: inside RK4's real-axis stability limit; the pressure modes keep h * lambda <= 1.
FRICTION_STEP_FACTOR = 2.0
#: Zero-velocity band (in units of the friction smoothing velocity) where the friction
#: slope Fs/v_eps limits the sub-step.
FRICTION_BAND_WIDTH = 3.0
_NOISE_BLOCK = 256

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
class PneumaticCylinderParams:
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
    # --- friction (not in the paper's figures: d(t) of eq. 1) ---
    coulomb_friction_n: float = param(30.0, 0.0, 1e5, doc="Coulomb (sliding) friction Fc")
    static_friction_n: float = param(40.0, 0.0, 1e5, doc="static (breakaway) friction Fs >= Fc")
    stribeck_velocity_m_s: float = param(0.02, 0.0, 10.0, lo_open=True, doc="Stribeck velocity vs")
    viscous_friction_n_s_m: float = param(60.0, 0.0, 1e6, doc="viscous friction b")
    friction_smoothing_velocity_m_s: float = param(1e-3, 0.0, 1.0, lo_open=True,
                                                   doc="tanh regularisation v_eps of the sign of v")
    # --- air and boundary pressures ---
    supply_pressure_gauge_pa: float = param(6.0e5, 0.0, 5e6, lo_open=True,
                                            doc="supply regulator setting PS (gauge)")
    atmospheric_pressure_pa: float = param(101325.0, 1e3, 2e5, doc="atmosphere Patm (absolute): exhaust")
    supply_temperature_k: float = param(293.15, 150.0, 500.0, doc="air temperature T (supply and chambers)")
    heat_capacity_ratio: float = param(1.4, 1.0, 2.0, lo_open=True, doc="k = cp/cv of air")
    gas_constant_j_kg_k: float = param(287.05, 1.0, 1e4, doc="specific gas constant R of air")
    polytropic_index: float = param(1.4, 1.0, 2.0, doc="n of the chamber law (n = k adiabatic, 1 isothermal)")
    # --- valve MPYE-5-1/8-HF-010-B ---
    valve_nominal_flow_l_min: float = param(700.0, 0.0, 1e5, lo_open=True,
                                            doc="standard nominal flow qnN (l/min ANR, 6 -> 5 bar gauge)")
    critical_pressure_ratio: float = param(0.528, 0.0, 0.99, doc="critical pressure ratio b of the edges")
    laminar_pressure_ratio: float = param(0.995, 0.5, 0.99999, hi_open=True,
                                          doc="r above which the edge flow turns linear in (1 - r)")
    valve_null_voltage_v: float = param(5.0, 0.0, 10.0, doc="input of the closed centre (s = 0)")
    valve_underlap: float = param(0.005, 0.0, 0.5, doc="underlap d as a fraction of full opening (centre leak)")
    valve_bandwidth_hz: float = param(100.0, 0.0, 1e4, lo_open=True, doc="spool natural frequency")
    valve_damping_ratio: float = param(0.7, 0.0, 10.0, lo_open=True, doc="spool damping ratio")
    # --- sensors ---
    position_resolution_m: float = param(5e-6, 0.0, 1.0, doc="encoder resolution (0 = none)")
    velocity_filter_hz: float = param(0.0, 0.0, 1e5,
                                      doc="first-order low-pass of the encoder difference (0 = raw)")
    acceleration_noise_std_m_s2: float = param(0.05, 0.0, 1e3, doc="noise std of the a_m_s2 record channel")
    pressure_noise_std_pa: float = param(300.0, 0.0, 1e6, doc="noise std of the pressure record channels")
    pressure_adc_bits: int = param(12, 0, 24, doc="A/D bits of the pressure channels (0 = ideal)")
    pressure_full_scale_pa: float = param(1.0e6, 0.0, 1e8, lo_open=True,
                                          doc="absolute pressure transducer range 0..FS")
    seed: int = param(0, 0, 2**63 - 1, doc="seed of the sensor-noise generator")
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
        if self.static_friction_n < self.coulomb_friction_n:
            raise ValueError(
                f"parameter 'static_friction_n' = {self.static_friction_n!r} out of range: must be >= "
                f"coulomb_friction_n = {self.coulomb_friction_n!r}"
            )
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

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]) -> PneumaticCylinderParams:
        """Build from a flat mapping; unknown names, wrong types, bad ranges -> ValueError."""
        return _params.from_mapping(cls, mapping)

    def to_mapping(self) -> dict[str, Any]:
        """Flat ``{name: value}`` dict (ROS 2 parameter / JSON friendly)."""
        return _params.to_mapping(self)


class PneumaticCylinderModel(RuntimeParameters):
    """Pneumatic cylinder with a 5/3 proportional valve and a filling payload; see the module docstring.

    ``update_parameters(changes)`` (from :class:`RuntimeParameters`) changes parameters
    while running; the state is kept and ``_derive()`` recomputes the constants below.
    """

    bench = "pneumatic_cylinder"
    signal_names = ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "payload_kg")
    command_name = "valve_voltage_V"
    command_limits = (0.0, 10.0)
    #: read only by reset(): refused by update_parameters. position_resolution_m too: the
    #: encoder count _xq is state in that unit, a new resolution would fake one velocity sample.
    startup_only_parameters = frozenset({
        "seed", "initial_position_m", "initial_pressure_1_gauge_pa", "initial_pressure_2_gauge_pa",
        "initial_valve_voltage_v", "position_resolution_m",
    })

    def __init__(self, params: PneumaticCylinderParams | None = None) -> None:
        if params is None:
            params = PneumaticCylinderParams()
        if not isinstance(params, PneumaticCylinderParams):
            raise TypeError(f"params must be PneumaticCylinderParams, got {type(params).__name__}")
        params.check_initial_state()
        self.params = params
        self._derive()
        self.reset()

    def _derive(self) -> None:
        """Everything computed from self.params outside reset(); the state is not touched."""
        p = self.params
        #: the watchdog's command: the valve's closed centre
        self.safe_command = p.valve_null_voltage_v
        self._wn = 2.0 * math.pi * p.valve_bandwidth_hz
        self._zeta = p.valve_damping_ratio
        self._phi_cache: dict[float, tuple[float, ...]] = {}
        self._ps = p.supply_pressure_pa
        self._pa = p.atmospheric_pressure_pa
        self._L = p.stroke_m
        self._flux = p.effective_area_m2() * p.choked_flux_coefficient()  # Ke, kg/(s Pa)
        self._m_end = self._fill_end_time()
        self._rod_mass = p.piston_rod_mass_kg
        self._payload_constants = (p.payload_initial_kg, p.payload_final_kg, p.payload_fill_rate_kg_s,
                                   p.payload_fill_start_s)
        #: the step's inline M(t) = m_base + rate * clip(t - t_fill, 0, t_end - t_fill)
        self._fill_constants = (p.piston_rod_mass_kg + p.payload_initial_kg, p.payload_fill_rate_kg_s,
                                p.payload_fill_start_s, self._m_end)
        t = (p.laminar_pressure_ratio - p.critical_pressure_ratio) / (1.0 - p.critical_pressure_ratio)
        #: slope |d phi/d r| in the laminar region: the steepest anywhere (bounds the stiffness)
        self._lam_slope = math.sqrt(1.0 - t * t) / (1.0 - p.laminar_pressure_ratio)
        self._nrt = p.polytropic_index * p.gas_constant_j_kg_k * p.supply_temperature_k
        self._v_band = FRICTION_BAND_WIDTH * p.friction_smoothing_velocity_m_s
        self._fric_slope = p.static_friction_n / p.friction_smoothing_velocity_m_s + p.viscous_friction_n_s_m
        self._fric_slope_out = p.viscous_friction_n_s_m + 2.0 * (p.static_friction_n - p.coulomb_friction_n) / (
            p.stribeck_velocity_m_s
        )
        # (dt, alpha) of the velocity low-pass: keyed by dt, depends on velocity_filter_hz
        self._alpha_cache: tuple[float, float] = (0.0, 1.0)
        self._noisy = p.acceleration_noise_std_m_s2 > 0.0 or p.pressure_noise_std_pa > 0.0
        self._underlap = (p.valve_underlap, 1.0 / (1.0 + p.valve_underlap))
        self._constants = c = self._dynamics_constants()
        self._load_constants = (c[0], c[1], c[2], c[6], c[7], c[8], c[9], c[10], c[11], c[5])
        A1, A2 = p.piston_area_1_m2, p.piston_area_2_m2
        self._stiffness_constants = (
            A1, A2, p.dead_volume_1_m3, p.dead_volume_2_m3, self._L, 2.0 * p.valve_underlap, 1.0 + p.valve_underlap,
            self._nrt * self._flux * self._lam_slope, p.polytropic_index, A1**2, A2**2,
        )
        # step() and measure(): encoder step, pressure A/D (LSB, top code)
        self._sensors = (p.position_resolution_m, *adc_scale(p.pressure_full_scale_pa, p.pressure_adc_bits))
        self._rhs, self._rhs_open = self._make_rhs()

    def _fill_end_time(self) -> float:
        p = self.params
        if p.payload_fill_rate_kg_s <= 0.0:
            return p.payload_fill_start_s
        return p.payload_fill_start_s + (p.payload_final_kg - p.payload_initial_kg) / p.payload_fill_rate_kg_s

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Back to the initial (homing) state; noise generator re-seeded from params.seed."""
        p = self.params
        self._x = float(p.initial_position_m)
        self._v = 0.0
        # within [floor, PS]: equal to the parameters at start-up (checked on construction);
        # after a run-time supply drop, the homing P2(0) = PS is the supply now
        self._p1 = min(p.initial_pressure_1_gauge_pa + self._pa, self._ps)
        self._p2 = min(p.initial_pressure_2_gauge_pa + self._pa, self._ps)
        self._s = self._spool_target(p.initial_valve_voltage_v)
        self._sd = 0.0
        self._u = p.initial_valve_voltage_v
        self._t = 0.0
        self._t_base, self._dt_run, self._n_run = 0.0, 0.0, 0
        self._a_last = 0.0
        self._substeps_last = 0
        self._clamps = 0
        self._xq = quantise(self._x, p.position_resolution_m)
        self._v_meas = 0.0
        self._rng = np.random.default_rng(p.seed)
        self._noise_buf: list[list[float]] = []
        self._noise_pos = 0

    @property
    def time_s(self) -> float:
        """Simulated time of the current state."""
        return self._t

    def _spool_target(self, u: float) -> float:
        """Normalised spool position the valve settles at for input u (V), unclipped."""
        return (u - self.params.valve_null_voltage_v) / VALVE_HALF_RANGE_V

    def _payload(self, t: float) -> float:
        """``params.payload_kg(t)`` from the constants of ``_derive``."""
        m0, m1, rate, t_fill = self._payload_constants
        if rate <= 0.0 or t <= t_fill:
            return m0
        m = m0 + rate * (t - t_fill)
        return m if m < m1 else m1  # min(m1, m)

    def _mass(self, t: float) -> tuple[float, float]:
        """(moving mass M(t), dM/dt) at time t."""
        rate = self._payload_constants[2]
        if rate <= 0.0 or t < self._payload_constants[3] or t >= self._m_end:
            return self._rod_mass + self._payload(t), 0.0
        return self._rod_mass + self._payload(t), rate

    # --------------------------------------------------------------- dynamics
    def _dynamics_constants(self) -> tuple[Any, ...]:
        """The float constants of the right-hand side (plus the polytropic index n)."""
        p = self.params
        A1, A2 = p.piston_area_1_m2, p.piston_area_2_m2
        b = p.critical_pressure_ratio
        rl = p.laminar_pressure_ratio
        inv_1b = 1.0 / (1.0 - b)
        tl = (rl - b) * inv_1b
        return (
            A1, A2,
            (A1 - A2) * p.atmospheric_pressure_pa,                          # Ar_pa
            p.dead_volume_1_m3, p.dead_volume_2_m3, p.stroke_m,             # V01, V02, L
            p.coulomb_friction_n,                                           # Fc
            p.static_friction_n - p.coulomb_friction_n,                     # dF = Fs - Fc
            1.0 / p.stribeck_velocity_m_s,                                  # inv_vs
            1.0 / p.friction_smoothing_velocity_m_s,                        # inv_ve
            p.viscous_friction_n_s_m,                                       # bv
            STANDARD_GRAVITY_M_S2 * math.sin(p.inclination_rad),            # gsin
            self._ps, self._pa,                                             # Ps, Pa
            b, rl, inv_1b,
            math.sqrt(1.0 - tl * tl) / (1.0 - rl),                          # phil_slope
            self._nrt * self._flux,                                         # nrt * Ke
            p.polytropic_index,                                             # n
        )

    def _make_rhs(self):
        """Right-hand side of the force balance and the two chamber laws (plain-float closures).

        Returns ``(rhs, rhs_open)``: ``rhs(x, v, p1, p2, s, m, mdot)`` at spool position s,
        ``rhs_open(x, v, p1, p2, oa, ob, m, mdot)`` with the edge openings of
        :meth:`_openings` already taken from s (``step`` takes them once per spool
        position, and its four stages see three).
        """
        (A1, A2, Ar_pa, V01, V02, L, Fc, dF, inv_vs, inv_ve, bv, gsin, Ps, Pa, b, rl, inv_1b, phil_slope,
         nrt_ke, n) = self._constants
        sqrt, exp, tanh = math.sqrt, math.exp, math.tanh
        openings = self._openings

        # Each edge's mass flow is Ke * o * pu * phi(pd/pu) of the module docstring (ISO 6358 /
        # the paper's gamma), pu the higher of its two pressures (a back-flow if that is the
        # downstream side), written out per edge: pu phi(pd/pu) = pu (choked, r <= b),
        # pu sqrt(1 - ((r - b)/(1 - b))^2) (r <= r_lam), phil_slope (pu - pd) (laminar).
        def rhs_open(x, v, p1, p2, oa, ob, m, mdot):
            m1 = 0.0
            m2 = 0.0
            if oa > 0.0:
                # supply -> 1
                forward = Ps >= p1
                if forward:
                    pu, pd = Ps, p1
                else:
                    pu, pd = p1, Ps
                r = pd / pu
                if r <= b:
                    f = pu
                elif r <= rl:
                    t = (r - b) * inv_1b
                    f = pu * sqrt(1.0 - t * t)
                else:
                    f = phil_slope * (pu - pd)
                m1 += oa * (f if forward else -f)
                # 2 -> exhaust
                forward = p2 >= Pa
                if forward:
                    pu, pd = p2, Pa
                else:
                    pu, pd = Pa, p2
                r = pd / pu
                if r <= b:
                    f = pu
                elif r <= rl:
                    t = (r - b) * inv_1b
                    f = pu * sqrt(1.0 - t * t)
                else:
                    f = phil_slope * (pu - pd)
                m2 -= oa * (f if forward else -f)
            if ob > 0.0:
                # 1 -> exhaust
                forward = p1 >= Pa
                if forward:
                    pu, pd = p1, Pa
                else:
                    pu, pd = Pa, p1
                r = pd / pu
                if r <= b:
                    f = pu
                elif r <= rl:
                    t = (r - b) * inv_1b
                    f = pu * sqrt(1.0 - t * t)
                else:
                    f = phil_slope * (pu - pd)
                m1 -= ob * (f if forward else -f)
                # supply -> 2
                forward = Ps >= p2
                if forward:
                    pu, pd = Ps, p2
                else:
                    pu, pd = p2, Ps
                r = pd / pu
                if r <= b:
                    f = pu
                elif r <= rl:
                    t = (r - b) * inv_1b
                    f = pu * sqrt(1.0 - t * t)
                else:
                    f = phil_slope * (pu - pd)
                m2 += ob * (f if forward else -f)
            # force balance (eq. 1, second line) with friction, payload thrust, gravity
            ff = (Fc + dF * exp(-(v * inv_vs) ** 2)) * tanh(v * inv_ve) + bv * v
            a = (p1 * A1 - p2 * A2 - Ar_pa - ff - mdot * v) / m - gsin
            if x <= 0.0:
                xc = 0.0
                if a < 0.0:
                    a = 0.0
            elif x >= L:
                xc = L
                if a > 0.0:
                    a = 0.0
            else:
                xc = x
            # chamber laws: dPi/dt = n R T/Vi mdot_i - n Pi/Vi dVi/dt
            V1 = V01 + A1 * xc
            V2 = V02 + A2 * (L - xc)
            dp1 = (nrt_ke * m1 - n * p1 * A1 * v) / V1
            dp2 = (nrt_ke * m2 + n * p2 * A2 * v) / V2
            return v, a, dp1, dp2

        def rhs(x, v, p1, p2, s, m, mdot):
            oa, ob = openings(s)
            return rhs_open(x, v, p1, p2, oa, ob, m, mdot)

        return rhs, rhs_open

    def _openings(self, s: float) -> tuple[float, float]:
        """Openings (o_a, o_b) of the valve edges at spool position s, each <= 1 (an edge with o <= 0 is shut).

        o_a: supply -> 1 and 2 -> exhaust, (s + d)/(1 + d); o_b: 1 -> exhaust and supply -> 2,
        (d - s)/(1 + d); s saturated at +-1, d the underlap.
        """
        d, inv_1d = self._underlap
        if s > 1.0:
            s = 1.0
        elif s < -1.0:
            s = -1.0
        oa = (s + d) * inv_1d
        ob = (d - s) * inv_1d
        return (1.0 if oa > 1.0 else oa), (1.0 if ob > 1.0 else ob)

    def _stiffness(self, x: float, v: float, p1: float, p2: float, m: float, s_abs_max: float,
                   dt: float) -> tuple[float, float]:
        """Upper estimates (1/s) of the fastest local eigenvalues: (pressure/pneumatic-spring modes, friction mode)."""
        A1, A2, V01, V02, L, two_d, one_d, g_lam, n, A1_sq, A2_sq = self._stiffness_constants
        xc = 0.0 if 0.0 > x else x  # min(max(x, 0.0), L)
        if L < xc:
            xc = L
        V1 = V01 + A1 * xc
        V2 = V02 + A2 * (L - xc)
        # both edges of a chamber at most fully open together: o_a + o_b <= 1 + 2d/(1+d) < 2
        open_sum = ((1.0 if 1.0 < s_abs_max else s_abs_max) + two_d) / one_d + 1e-12
        open_sum = open_sum if open_sum < 2.0 else 2.0
        g = g_lam * open_sum
        lam_p = g / (V2 if V2 < V1 else V1)
        k_pn = n * (p1 * A1_sq / V1 + p2 * A2_sq / V2)
        lam_m = math.sqrt(k_pn / m)
        if abs(v) < self._v_band + abs(self._a_last) * dt:
            lam_f = self._fric_slope / m
        else:
            lam_f = self._fric_slope_out / m
        return (lam_m if lam_m > lam_p else lam_p), lam_f

    def _phi(self, h: float) -> tuple[float, ...]:
        phi = self._phi_cache.get(h)
        if phi is None:
            phi = second_order_lag_transition(self._wn, self._zeta, h / 2.0) + second_order_lag_transition(
                self._wn, self._zeta, h
            )
            if len(self._phi_cache) > 64:
                self._phi_cache.clear()
            self._phi_cache[h] = phi
        return phi

    def step(self, command: float, dt_s: float) -> None:
        """Hold ``command`` (V; clamped to command_limits; NaN -> safe_command) for ``dt_s``."""
        dt = float(dt_s)
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"dt_s must be a positive finite number of seconds, got {dt_s!r}")
        u = float(command)
        if u != u:
            u = self.safe_command
        lo, hi = self.command_limits
        u = lo if u < lo else hi if u > hi else u
        self._u = u
        st = self._spool_target(u)

        x, v, p1, p2, s, sd = self._x, self._v, self._p1, self._p2, self._s, self._sd
        t0 = self._t
        m0, _ = self._mass(t0)
        s_abs, st_abs = abs(s), abs(st)
        lam_p, lam_f = self._stiffness(x, v, p1, p2, m0, st_abs if st_abs > s_abs else s_abs, dt)
        n = substep_count(dt, self.params.integrator_max_substep_s, lam_p, STIFFNESS_STEP_FACTOR)
        n_f = substep_count(dt, dt, lam_f, FRICTION_STEP_FACTOR)
        if n_f > n:
            n = n_f
        h = dt / n
        h2 = 0.5 * h
        h6 = h / 6.0
        m11, m12, _m21, _m22, e11, e12, e21, e22 = self._phi_cache.get(h) or self._phi(h)
        rhs = self._rhs_open
        # moving mass M(t) = m_base + rate * clip(t - t_fill, 0, t_end - t_fill), inline (3 per sub-step)
        m_base, rate, t_fill, t_full = self._fill_constants
        filling = rate > 0.0 and t0 + dt > t_fill and t0 < t_full
        L = self._L
        pmin = self.params.pressure_floor_pa
        pmax = self._ps
        clamps = 0
        a_last = self._a_last
        # edge openings (_openings, inline) of the sub-step's start; then of its end, for the next one
        d, inv_1d = self._underlap
        sc = 1.0 if s > 1.0 else (-1.0 if s < -1.0 else s)
        oa = (sc + d) * inv_1d
        ob = (d - sc) * inv_1d
        if oa > 1.0:
            oa = 1.0
        if ob > 1.0:
            ob = 1.0
        for i in range(n):
            if filling:
                ta = t0 + i * h
                tb, tc = ta + h2, ta + h
                ma = m_base + rate * ((t_full if t_full < ta else ta) - t_fill if ta > t_fill else 0.0)
                mb = m_base + rate * ((t_full if t_full < tb else tb) - t_fill if tb > t_fill else 0.0)
                mc = m_base + rate * ((t_full if t_full < tc else tc) - t_fill if tc > t_fill else 0.0)
                mda = rate if t_fill <= ta < t_full else 0.0
                mdb = rate if t_fill <= tb < t_full else 0.0
                mdc = rate if t_fill <= tc < t_full else 0.0
            else:
                ma = mb = mc = m0
                mda = mdb = mdc = 0.0
            # spool, exact: at t, t + h/2, t + h
            e = s - st
            s_mid = st + m11 * e + m12 * sd
            s_end = st + e11 * e + e12 * sd
            sd_end = e21 * e + e22 * sd
            k1x, k1v, k1p, k1q = rhs(x, v, p1, p2, oa, ob, ma, mda)
            sc = 1.0 if s_mid > 1.0 else (-1.0 if s_mid < -1.0 else s_mid)
            oa = (sc + d) * inv_1d
            ob = (d - sc) * inv_1d
            if oa > 1.0:
                oa = 1.0
            if ob > 1.0:
                ob = 1.0
            k2x, k2v, k2p, k2q = rhs(x + h2 * k1x, v + h2 * k1v, p1 + h2 * k1p, p2 + h2 * k1q, oa, ob, mb, mdb)
            k3x, k3v, k3p, k3q = rhs(x + h2 * k2x, v + h2 * k2v, p1 + h2 * k2p, p2 + h2 * k2q, oa, ob, mb, mdb)
            sc = 1.0 if s_end > 1.0 else (-1.0 if s_end < -1.0 else s_end)
            oa = (sc + d) * inv_1d
            ob = (d - sc) * inv_1d
            if oa > 1.0:
                oa = 1.0
            if ob > 1.0:
                ob = 1.0
            k4x, k4v, k4p, k4q = rhs(x + h * k3x, v + h * k3v, p1 + h * k3p, p2 + h * k3q, oa, ob, mc, mdc)
            x += h6 * (k1x + 2.0 * (k2x + k3x) + k4x)
            v += h6 * (k1v + 2.0 * (k2v + k3v) + k4v)
            p1 += h6 * (k1p + 2.0 * (k2p + k3p) + k4p)
            p2 += h6 * (k1q + 2.0 * (k2q + k3q) + k4q)
            s, sd = s_end, sd_end
            a_last = k4v
            # inelastic end stops (exact clamp)
            if x < 0.0:
                x = 0.0
                if v < 0.0:
                    v = 0.0
            elif x > L:
                x = L
                if v > 0.0:
                    v = 0.0
            # physical pressures: within [floor, PS]
            if p1 < pmin:
                p1 = pmin
                clamps += 1
            elif p1 > pmax:
                p1 = pmax
                clamps += 1
            if p2 < pmin:
                p2 = pmin
                clamps += 1
            elif p2 > pmax:
                p2 = pmax
                clamps += 1
        self._x, self._v, self._p1, self._p2, self._s, self._sd = x, v, p1, p2, s, sd
        self._a_last = a_last
        self._clamps += clamps
        if dt == self._dt_run:
            self._n_run += 1
        else:
            self._t_base, self._dt_run, self._n_run = self._t, dt, 1
        self._t = self._t_base + self._n_run * dt
        self._substeps_last = n
        # encoder: count the new position, velocity from the count difference over the step
        step = self._sensors[0]
        xq = math.floor(x / step + 0.5) * step if step > 0.0 else x  # sensors.quantise
        v_raw = (xq - self._xq) / dt
        self._xq = xq
        if self.params.velocity_filter_hz > 0.0:
            if self._alpha_cache[0] != dt:
                self._alpha_cache = (dt, 1.0 - math.exp(-2.0 * math.pi * self.params.velocity_filter_hz * dt))
            self._v_meas += self._alpha_cache[1] * (v_raw - self._v_meas)
        else:
            self._v_meas = v_raw

    # ---------------------------------------------------------------- outputs
    def _acceleration(self) -> float:
        """The rhs's acceleration at the current state (force balance, none outwards at an end stop)."""
        A1, A2, Ar_pa, Fc, dF, inv_vs, inv_ve, bv, gsin, L = self._load_constants
        m, mdot = self._mass(self._t)
        x, v = self._x, self._v
        ff = (Fc + dF * math.exp(-(v * inv_vs) ** 2)) * math.tanh(v * inv_ve) + bv * v
        a = (self._p1 * A1 - self._p2 * A2 - Ar_pa - ff - mdot * v) / m - gsin
        if x <= 0.0:
            if a < 0.0:
                a = 0.0
        elif x >= L:
            if a > 0.0:
                a = 0.0
        return a

    def measure(self) -> np.ndarray:
        """Sensor outputs at time_s, ordered as signal_names.

        x_m: encoder count times position_resolution_m (no noise: a digital encoder);
        v_m_s: difference of the last two counts over the last step, optionally low-passed
        (``velocity_filter_hz``), what the rig's computer gets from the encoder;
        a_m_s2: force-balance acceleration + noise (a record channel, no sensor on the rig);
        p1_pa, p2_pa: absolute, noise then a unipolar A/D over [0, pressure_full_scale_pa)
        (record channels: the paper's rig has no pressure sensors); payload_kg: the true
        payload (the record of the tank's filling).
        """
        return np.array(self.measure_values(), dtype=np.float64)

    def measure_values(self) -> list[float]:
        """:meth:`measure` as a list of plain floats (the same values, no array built)."""
        p = self.params
        a = self._acceleration()
        p1, p2 = self._p1, self._p2
        if self._noisy:
            if self._noise_pos >= len(self._noise_buf):
                self._noise_buf = self._rng.standard_normal((_NOISE_BLOCK, 3)).tolist()
                self._noise_pos = 0
            z = self._noise_buf[self._noise_pos]
            self._noise_pos += 1
            a += p.acceleration_noise_std_m_s2 * z[0]
            p1 += p.pressure_noise_std_pa * z[1]
            p2 += p.pressure_noise_std_pa * z[2]
        _, lsb, top = self._sensors
        if top:  # sensors.adc_convert, inline
            code = math.floor(p1 / lsb + 0.5)
            p1 = (0 if code < 0 else top if code > top else code) * lsb
            code = math.floor(p2 / lsb + 0.5)
            p2 = (0 if code < 0 else top if code > top else code) * lsb
        return [self._xq, self._v_meas, a, p1, p2, self._payload(self._t)]

    def chamber_volumes_m3(self) -> tuple[float, float]:
        """(V1, V2) at the current position."""
        p = self.params
        x = min(max(self._x, 0.0), self._L)
        return p.dead_volume_1_m3 + p.piston_area_1_m2 * x, p.dead_volume_2_m3 + p.piston_area_2_m2 * (self._L - x)

    def mass_flows_kg_s(self) -> tuple[float, float]:
        """Net mass flows (into chamber 1, into chamber 2) at the current state."""
        p = self.params
        m, mdot = self._mass(self._t)
        v1, v2 = self.chamber_volumes_m3()
        _, _, dp1, dp2 = self._rhs(self._x, self._v, self._p1, self._p2, self._s, m, mdot)
        x = self._x
        vel = 0.0 if (x <= 0.0 and self._v < 0.0) or (x >= self._L and self._v > 0.0) else self._v
        n = p.polytropic_index
        return ((dp1 * v1 + n * self._p1 * p.piston_area_1_m2 * vel) / self._nrt,
                (dp2 * v2 - n * self._p2 * p.piston_area_2_m2 * vel) / self._nrt)

    def true_state(self) -> dict[str, float]:
        """Noiseless physical state (tests and analysis); pressures absolute."""
        p = self.params
        x, v, p1, p2 = self._x, self._v, self._p1, self._p2
        v1, v2 = self.chamber_volumes_m3()
        m, _ = self._mass(self._t)
        rt = p.gas_constant_j_kg_k * p.supply_temperature_k
        q1, q2 = self.mass_flows_kg_s()
        s = min(max(self._s, -1.0), 1.0)
        contact = -1.0 if x <= 0.0 else 1.0 if x >= self._L else 0.0
        fric = (p.coulomb_friction_n + (p.static_friction_n - p.coulomb_friction_n)
                * math.exp(-(v / p.stribeck_velocity_m_s) ** 2)) * math.tanh(v / p.friction_smoothing_velocity_m_s)
        return {
            "time_s": self._t,
            "x_m": x,
            "v_m_s": v,
            "a_m_s2": self._acceleration(),
            "p1_pa": p1,
            "p2_pa": p2,
            "ps_pa": self._ps,
            "patm_pa": self._pa,
            "force_n": p1 * p.piston_area_1_m2 - p2 * p.piston_area_2_m2 - self._pa * (p.piston_area_1_m2 - p.piston_area_2_m2),
            "y3_n": p1 * p.piston_area_1_m2 - p2 * p.piston_area_2_m2,
            "volume_1_m3": v1,
            "volume_2_m3": v2,
            "air_mass_1_kg": p1 * v1 / rt,
            "air_mass_2_kg": p2 * v2 / rt,
            "mass_flow_1_kg_s": q1,
            "mass_flow_2_kg_s": q2,
            "moving_mass_kg": m,
            "payload_kg": p.payload_kg(self._t),
            "spool": self._s,
            "spool_opening": s,
            "spool_rate_1_s": self._sd,
            "command_V": self._u,
            "friction_force_n": fric + p.viscous_friction_n_s_m * v,
            "end_stop_contact": contact,
            "pressure_clamps": float(self._clamps),
            "substeps_last_step": float(self._substeps_last),
        }


def benchmark(seconds: float = 5.0, dt_s: float = 1e-3, params: PneumaticCylinderParams | None = None,
              repeats: int = 3) -> dict[str, float]:
    """Time model.step (and step + measure) at dt_s; prints and returns the figures.

    Command 5 V + 0.4 V sin(2 pi 0.5 t) from the homing state: the piston leaves the stop,
    travels and reverses, and spends time near zero velocity (the friction band). Also
    times the worst case, the valve fully open with the piston pinned at x = 0 (small
    chamber, laminar edge). Best of ``repeats`` runs.
    """
    params = params or PneumaticCylinderParams()
    n = int(round(seconds / dt_s))
    cmds = [5.0 + 0.4 * math.sin(math.pi * k * dt_s) for k in range(n)]

    def timed(fn) -> float:
        best = math.inf
        for _ in range(repeats):
            model = PneumaticCylinderModel(params)
            t0 = time.perf_counter()
            fn(model)
            best = min(best, time.perf_counter() - t0)
        return best

    def run_step(model):
        for u in cmds:
            model.step(u, dt_s)

    def run_both(model):
        for u in cmds:
            model.measure()
            model.step(u, dt_s)

    def run_stop(model):
        for _ in range(n):
            model.step(0.0, dt_s)

    t_step, t_both, t_stop = timed(run_step), timed(run_both), timed(run_stop)
    out = {
        "step_us": 1e6 * t_step / n,
        "step_plus_measure_us": 1e6 * t_both / n,
        "step_at_end_stop_us": 1e6 * t_stop / n,
        "cpu_s_per_simulated_s": t_step / seconds,
        "real_time_factor": seconds / t_step,
        "real_time_factor_with_measure": seconds / t_both,
    }
    print(
        f"pneumatic_cylinder @ dt={dt_s * 1e3:g} ms: step {out['step_us']:.1f} us "
        f"({out['real_time_factor']:.0f}x real time); step+measure {out['step_plus_measure_us']:.1f} us "
        f"({out['real_time_factor_with_measure']:.0f}x); valve open, pinned at x = 0: "
        f"{out['step_at_end_stop_us']:.1f} us"
    )
    return out


if __name__ == "__main__":  # python -m eh_plant_sim.models.pneumatic_cylinder
    benchmark()
