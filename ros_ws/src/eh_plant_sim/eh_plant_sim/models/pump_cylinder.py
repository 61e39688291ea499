"""Pump-controlled closed-circuit cylinder (Wang et al. 2022, Processes 10:1674).

Pure Python (no rclpy). Equation numbers refer to the paper
(``seeds/wang_2022_pump_control_backstepping_deadzone.txt``); the origin of every
number and every interpretation: ``docs/plants/pump_cylinder.md``.

State (5): piston position x (0 = mid-stroke = the paper's working point 82.06 mm),
velocity v, chamber pressures pA, pB (absolute, Pa), motor speed w (rad/s).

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
* Load, eq. (5):  m a = A (pA - pB) - B_c v - K x - d, d the constant load force
  (Table 1's "external disturbance", 4e4 N: the roll and tooling weight).
* End stops at +-stroke/2: perfectly inelastic contact (exact clamp), as in the
  valve-cylinder model. Pressures projected onto [cavitation_pressure_pa,
  relief_pressure_pa] after each sub-step (ideal valves beyond their rating).

Integration. The hydraulic natural frequency is
w_h = sqrt(be A^2 (1/V_A + 1/V_B)/m + K/m) ~ 8.56e3 rad/s at mid-stroke (the
paper's 4 be A^2/(Vt m) for V_A = V_B = Vt/2), 1.3e4 rad/s at the end stops: a
fixed 1 ms explicit step (h w_h ~ 8.6) is unstable. One ``step`` takes n equal
classical-RK4 sub-steps of (x, v, pA, pB), n the smallest with
h <= integrator_max_substep_s and h * lambda <= STIFFNESS_STEP_FACTOR, lambda the
largest local eigenvalue estimate (w_h and the pressure-relaxation rates
be (C_i + C_e + G_m + G_r)/V); the motor speed enters exactly at the RK4 stage
times. Tested against scipy's LSODA at rtol 1e-11 (tests/test_pump_cylinder_model.py);
cost from :func:`benchmark`.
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
from .integration import substep_count
from .sensors import adc_scale

__all__ = ["PumpCylinderParams", "PumpCylinderModel", "dead_zone_rpm", "benchmark", "RPM_TO_RAD_S"]

RPM_TO_RAD_S = 2.0 * math.pi / 60.0
#: RK4 sub-step bound h * lambda_max <= this (9 sub-steps per 1 ms tick at mid-stroke).
#: RK4's stability limit on the imaginary axis is 2.83; at 1.0 its amplitude error on
#: the hydraulic mode is ~1/144 per sub-step (|R(i y)| = 1 - y^6/144 + ...). Measured
#: against scipy (LSODA, rtol 1e-11) on a 1.5 s run through the dead-zone with the
#: make-up valve opening: max position error 0.16 nm, pressure 26 Pa (0.5: 0.01 nm,
#: 1.7 Pa; 2.0: 0.6 nm, 97 Pa), against a 100 nm sensor resolution and a 381 Pa LSB.
STIFFNESS_STEP_FACTOR = 1.0
#: measure() draws its noise in blocks of this many 6-vectors (same sequence per seed).
_NOISE_BLOCK = 256
_ATM_PA = 1.01325e5


def dead_zone_rpm(v_mv: float, br_mv: float, bl_mv: float, mr: float, ml: float) -> float:
    """Eq. (39): dead-zone output (motor speed set-point, r/min) of the command v in mV."""
    if v_mv >= br_mv:
        return mr * (v_mv - br_mv)
    if v_mv <= bl_mv:
        return ml * (v_mv - bl_mv)
    return 0.0


@dataclasses.dataclass(frozen=True)
class PumpCylinderParams:
    """Parameters of the pump-controlled closed-circuit cylinder; a unit in every name.

    Pressures are absolute. Defaults are the preset ``wang2022_rig`` (Table 1 of the
    paper where it gives a value; the rest are stated assumptions, see the docs).
    """

    # --- cylinder and load, eq. (5), Table 1 ---
    piston_area_m2: float = param(0.1134, 0.0, 10.0, lo_open=True, doc="effective piston area A_c (Table 1)")
    stroke_m: float = param(0.006, 0.0, 1.0, lo_open=True,
                            doc="full stroke, end stops at +-stroke/2 (assumption: Vt/2 = 4.0 mm of A_c)")
    mass_kg: float = param(500.0, 0.0, 1e7, lo_open=True, doc="moving mass m_c (Table 1)")
    viscous_damping_n_s_m: float = param(150.0, 0.0, 1e9, doc="viscous damping B_c (Table 1)")
    spring_stiffness_n_m: float = param(9e7, 0.0, 1e12, doc="load stiffness K about mid-stroke (Table 1)")
    load_force_n: float = param(4e4, -1e8, 1e8, doc="constant load d opposing extension (Table 1)")
    # --- hydraulics, eqs (2)-(4), Table 1 ---
    bulk_modulus_pa: float = param(6.5e8, 0.0, 1e10, lo_open=True, doc="effective bulk modulus beta_e (Table 1)")
    chamber_volume_a_m3: float = param(4.575e-4, 0.0, 1.0, lo_open=True,
                                       doc="chamber A volume at mid-stroke incl. lines (Vt/2, Table 1)")
    chamber_volume_b_m3: float = param(4.575e-4, 0.0, 1.0, lo_open=True,
                                       doc="chamber B volume at mid-stroke incl. lines (Vt/2, Table 1)")
    pump_displacement_m3_rev: float = param(8e-6, 0.0, 1e-2, lo_open=True, doc="pump displacement D_p (Table 1)")
    pump_internal_leakage_m3_s_pa: float = param(7e-11, 0.0, 1e-8, doc="pump internal leakage C_ip")
    pump_external_leakage_m3_s_pa: float = param(1e-11, 0.0, 1e-8, doc="pump external leakage C_ep (to the accumulator)")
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
    # --- sensors ---
    position_resolution_m: float = param(1e-7, 0.0, 1e-3, doc="position quantisation step (0 = none)")
    position_noise_std_m: float = param(5e-8, 0.0, 1e-3, doc="position noise std")
    velocity_noise_std_m_s: float = param(2e-6, 0.0, 1.0, doc="velocity (observer) noise std")
    acceleration_noise_std_m_s2: float = param(2e-4, 0.0, 100.0, doc="acceleration (observer) noise std")
    pressure_noise_std_pa: float = param(5e3, 0.0, 1e7, doc="noise std of each pressure channel")
    pressure_adc_bits: int = param(16, 0, 24, doc="A/D bits of the pressure channels (0 = ideal)")
    pressure_full_scale_pa: float = param(2.5e7, 0.0, 1e9, lo_open=True, doc="pressure transducer range 0..FS (absolute)")
    motor_speed_noise_std_rad_s: float = param(0.05, 0.0, 100.0, doc="motor speed (resolver) noise std")
    seed: int = param(0, 0, 2**63 - 1, doc="seed of the sensor-noise generator")
    # --- initial state ---
    initial_position_m: float = param(0.0, -1.0, 1.0, doc="initial piston position (0 = mid-stroke)")
    initial_equilibrium: bool = param(True, doc="start at rest, holding: pA = pB + (K x0 + d)/A, motor at the holding speed")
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
        if abs(self.initial_position_m) > self.stroke_m / 2.0:
            raise ValueError(
                f"parameter 'initial_position_m' = {self.initial_position_m!r} out of range: "
                f"allowed {-self.stroke_m / 2:g} <= initial_position_m <= {self.stroke_m / 2:g} (stroke_m/2)"
            )
        pa0, pb0 = self.initial_pressures_pa()
        for name, p in (("initial_pressure_a_pa", pa0), ("initial_pressure_b_pa", pb0)):
            if not self.cavitation_pressure_pa <= p <= self.relief_pressure_pa - self.relief_override_pa:
                extra = " (from the load at initial_position_m)" if name.endswith("a_pa") and self.initial_equilibrium else ""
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
        return math.sqrt((self.bulk_modulus_pa * A * A * (1.0 / va + 1.0 / vb) + self.spring_stiffness_n_m) / self.mass_kg)

    def initial_pressures_pa(self) -> tuple[float, float]:
        pb = self.initial_pressure_b_pa
        if self.initial_equilibrium:
            return pb + (self.spring_stiffness_n_m * self.initial_position_m + self.load_force_n) / self.piston_area_m2, pb
        return self.initial_pressure_a_pa, pb

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]) -> PumpCylinderParams:
        """Build from a flat mapping; unknown names, wrong types, bad ranges -> ValueError.

        Missing names take their defaults; the reserved key ``preset`` is ignored.
        """
        return _params.from_mapping(cls, mapping)

    def to_mapping(self) -> dict[str, Any]:
        """Flat ``{name: value}`` dict (ROS 2 parameter / JSON friendly)."""
        return _params.to_mapping(self)


class PumpCylinderModel(RuntimeParameters):
    """Pump-controlled closed-circuit cylinder plant, see the module docstring.

    ``update_parameters(changes)`` (from :class:`RuntimeParameters`) changes parameters
    while running; the state is kept and ``_derive()`` recomputes the constants below.
    """

    bench = "pump_cylinder"
    signal_names = ("x_m", "v_m_s", "a_m_s2", "pa_pa", "pb_pa", "motor_speed_rad_s")
    command_name = "motor_command_V"
    command_limits = (-10.0, 10.0)
    safe_command = 0.0  # inside the dead-zone: speed set-point 0, motor stopped
    #: read only by reset(): refused by update_parameters
    startup_only_parameters = frozenset({
        "seed", "initial_position_m", "initial_equilibrium", "initial_pressure_a_pa", "initial_pressure_b_pa",
        "initial_motor_speed_rad_s",
    })

    def __init__(self, params: PumpCylinderParams | None = None) -> None:
        if params is None:
            params = PumpCylinderParams()
        if not isinstance(params, PumpCylinderParams):
            raise TypeError(f"params must be PumpCylinderParams, got {type(params).__name__}")
        self.params = params
        self._derive()
        self.reset()

    def _derive(self) -> None:
        """Everything computed from self.params outside reset(); the state is not touched.

        motor_max_speed_rpm and the dead-zone are read by every step() (the set-point).
        """
        p = self.params
        self._xmax = p.stroke_m / 2.0
        self._tm = p.motor_time_constant_s
        # keyed by the sub-step, depends on motor_time_constant_s: rebuilt
        self._decay_cache: dict[float, tuple[float, float]] = {}
        self._g_relief = p.relief_rated_flow_m3_s / p.relief_override_pa
        self._stds = (
            p.position_noise_std_m, p.velocity_noise_std_m_s, p.acceleration_noise_std_m_s2,
            p.pressure_noise_std_pa, p.pressure_noise_std_pa, p.motor_speed_noise_std_rad_s,
        )
        self._noisy = any(s > 0.0 for s in self._stds)
        self._lam_valves = p.bulk_modulus_pa * (
            p.internal_leakage_m3_s_pa + p.external_leakage_m3_s_pa + p.check_valve_conductance_m3_s_pa + self._g_relief
        )
        self._setpoint_constants = (p.deadzone_right_break_mv, p.deadzone_left_break_mv, p.deadzone_right_slope_rpm_mv,
                                    p.deadzone_left_slope_rpm_mv, p.motor_max_speed_rpm)
        self._constants = self._dynamics_constants()
        # measure(): position quantisation step, pressure A/D (LSB, top code)
        self._sensors = (p.position_resolution_m, *adc_scale(p.pressure_full_scale_pa, p.pressure_adc_bits))
        A = p.piston_area_m2
        self._stiffness_constants = (A, p.chamber_volume_a_m3, p.chamber_volume_b_m3, p.bulk_modulus_pa * A * A,
                                     p.spring_stiffness_n_m, p.mass_kg, self._lam_valves, self._xmax)
        self._rhs = self._make_rhs()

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
        """Back to the initial state; noise generator re-seeded from params.seed."""
        p = self.params
        pa, pb = p.initial_pressures_pa()
        self._x, self._v, self._pa, self._pb = float(p.initial_position_m), 0.0, float(pa), float(pb)
        if p.initial_equilibrium:
            self._w = self.holding_speed_rad_s(self._x, pa, pb)
        else:
            self._w = float(p.initial_motor_speed_rad_s)
        self._u = self.safe_command
        self._w_set = self._w
        self._t = 0.0
        self._t_base, self._dt_run, self._n_run = 0.0, 0.0, 0
        self._substeps_last = 0
        self._rng = np.random.default_rng(p.seed)
        self._noise_buf: list[list[float]] = []
        self._noise_pos = 0

    @property
    def time_s(self) -> float:
        """Simulated time of the current state."""
        return self._t

    def speed_setpoint_rad_s(self, command_v: float) -> float:
        """Dead-zone (39) and set-point saturation: motor speed set-point for a command in volts."""
        br, bl, mr, ml, nmax = self._setpoint_constants
        n = dead_zone_rpm(1000.0 * command_v, br, bl, mr, ml)
        n = nmax if n > nmax else (-nmax if n < -nmax else n)
        return n * RPM_TO_RAD_S

    # --------------------------------------------------------------- dynamics
    def _dynamics_constants(self) -> tuple[float, ...]:
        """The float constants of the right-hand side, shared by ``_make_rhs`` and ``step``."""
        p = self.params
        A = p.piston_area_m2
        dl = p.valve_smoothing_pa
        pacc = p.accumulator_pressure_pa
        return (
            A,
            1.0 / p.mass_kg,                                    # inv_m
            p.spring_stiffness_n_m,                             # K
            p.load_force_n,                                     # d
            p.viscous_damping_n_s_m,                            # Bc
            p.bulk_modulus_pa,                                  # be
            p.chamber_volume_a_m3,                              # Va0
            p.chamber_volume_b_m3,                              # Vb0
            p.pump_displacement_m3_rad,                         # Dp
            p.internal_leakage_m3_s_pa,                         # Ci
            p.external_leakage_m3_s_pa,                         # Ce
            pacc,
            pacc - p.check_valve_cracking_pa,                   # p_mk: make-up valves crack below it
            p.check_valve_conductance_m3_s_pa,                  # Gm
            p.relief_pressure_pa - p.relief_override_pa,        # p_rv: relief valves crack above it
            self._g_relief,                                     # Gr
            dl,
            0.5 * dl,                                           # half_dl
            0.5 / dl,                                           # inv_2dl
            self._xmax,
        )

    def _make_rhs(self):
        """Right-hand side of eqs (2)-(5) + valves as a closure over float constants.

        ``step`` evaluates the same expressions inline at its four RK4 stages (a call per
        stage would cost about a fifth of the step); keep the two in agreement
        (tests/test_inlined_dynamics.py checks them against each other bit for bit).
        """
        (A, inv_m, K, d, Bc, be, Va0, Vb0, Dp, Ci, Ce, pacc, p_mk, Gm, p_rv, Gr, dl, half_dl, inv_2dl,
         xmax) = self._constants

        def rhs(x, v, pa, pb, w):
            # eq. (5): load; inelastic end stop: no outward acceleration in contact
            a = (A * (pa - pb) - Bc * v - K * x - d) * inv_m
            if x >= xmax:
                if a > 0.0:
                    a = 0.0
                xc = xmax
            elif x <= -xmax:
                if a < 0.0:
                    a = 0.0
                xc = -xmax
            else:
                xc = x
            # make-up check valves and relief valves, C1 ramp of width dl
            y = p_mk - pa
            qa = 0.0 if y <= 0.0 else (Gm * (y * y * inv_2dl) if y < dl else Gm * (y - half_dl))
            y = pa - p_rv
            if y > 0.0:
                qa -= Gr * (y * y * inv_2dl) if y < dl else Gr * (y - half_dl)
            y = p_mk - pb
            qb = 0.0 if y <= 0.0 else (Gm * (y * y * inv_2dl) if y < dl else Gm * (y - half_dl))
            y = pb - p_rv
            if y > 0.0:
                qb -= Gr * (y * y * inv_2dl) if y < dl else Gr * (y - half_dl)
            # eqs (2)-(3): pump flow, leakage, piston flow
            qp = Dp * w - A * v - Ci * (pa - pb)
            dpa = be / (Va0 + A * xc) * (qp - Ce * (pa - pacc) + qa)
            dpb = be / (Vb0 - A * xc) * (-qp - Ce * (pb - pacc) + qb)
            return v, a, dpa, dpb

        return rhs

    def _stiffness(self, x: float) -> float:
        """Largest local eigenvalue magnitude estimate (1/s) for the sub-step choice.

        wh = sqrt((be A^2 (1/V_A + 1/V_B) + K)/m) and the valves' be (C_i + C_e + G_m + G_r)/min(V_A, V_B).
        """
        A, Va0, Vb0, be_a2, K, m, lam_valves, xmax = self._stiffness_constants
        xc = -xmax if -xmax > x else x  # min(max(x, -xmax), xmax)
        if xmax < xc:
            xc = xmax
        va = Va0 + A * xc
        vb = Vb0 - A * xc
        wh = math.sqrt((be_a2 * (1.0 / va + 1.0 / vb) + K) / m)
        lam = lam_valves / (vb if vb < va else va)
        return lam if lam > wh else wh

    def _decay(self, h: float) -> tuple[float, float]:
        """(exp(-h/2/T_m), exp(-h/T_m)): exact motor-lag factors at the RK4 stage times."""
        f = self._decay_cache.get(h)
        if f is None:
            f = (math.exp(-0.5 * h / self._tm), math.exp(-h / self._tm))
            if len(self._decay_cache) > 64:
                self._decay_cache.clear()
            self._decay_cache[h] = f
        return f

    def step(self, command: float, dt_s: float) -> None:
        """Hold ``command`` (volts; clamped to command_limits; NaN -> safe_command) for ``dt_s``."""
        dt = float(dt_s)
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"dt_s must be a positive finite number of seconds, got {dt_s!r}")
        u = float(command)
        if u != u:
            u = self.safe_command
        lo, hi = self.command_limits
        u = lo if u < lo else hi if u > hi else u
        self._u = u
        ws = self.speed_setpoint_rad_s(u)
        self._w_set = ws

        x, v, pa, pb, w = self._x, self._v, self._pa, self._pb, self._w
        n = substep_count(dt, self.params.integrator_max_substep_s, self._stiffness(x), STIFFNESS_STEP_FACTOR)
        h = dt / n
        h2 = 0.5 * h
        h6 = h / 6.0
        f_half, f_full = self._decay_cache.get(h) or self._decay(h)
        (A, inv_m, K, d, Bc, be, Va0, Vb0, Dp, Ci, Ce, pacc, p_mk, Gm, p_rv, Gr, dl, half_dl, inv_2dl,
         xmax) = self._constants
        nxmax = -xmax
        pmin = self.params.cavitation_pressure_pa
        pmax = self.params.relief_pressure_pa
        qw = Dp * w
        for _ in range(n):
            # motor speed, exact: at t, t + h/2, t + h
            e = w - ws
            w_mid = ws + f_half * e
            w_end = ws + f_full * e
            # Classical RK4 on (x, v, pA, pB). Each stage is _make_rhs's rhs written out,
            # the same operations in the same order (shared subterms computed once):
            # load eq. (5) with the inelastic end stop, make-up and relief valves (C1
            # ramps of width dl, closed for p_mk <= p <= p_rv), eqs (2)-(3).
            # -- stage 1 at (x, v, pa, pb, w); its velocity k1x is v
            dab = pa - pb
            k1v = (A * dab - Bc * v - K * x - d) * inv_m
            if x >= xmax:
                if k1v > 0.0:
                    k1v = 0.0
                xc = xmax
            elif x <= nxmax:
                if k1v < 0.0:
                    k1v = 0.0
                xc = nxmax
            else:
                xc = x
            if pa >= p_mk:
                qa = 0.0
            else:
                y = p_mk - pa
                qa = Gm * (y * y * inv_2dl) if y < dl else Gm * (y - half_dl)
            if pa > p_rv:
                y = pa - p_rv
                qa -= Gr * (y * y * inv_2dl) if y < dl else Gr * (y - half_dl)
            if pb >= p_mk:
                qb = 0.0
            else:
                y = p_mk - pb
                qb = Gm * (y * y * inv_2dl) if y < dl else Gm * (y - half_dl)
            if pb > p_rv:
                y = pb - p_rv
                qb -= Gr * (y * y * inv_2dl) if y < dl else Gr * (y - half_dl)
            qp = qw - A * v - Ci * dab
            axc = A * xc
            k1a = be / (Va0 + axc) * (qp - Ce * (pa - pacc) + qa)
            k1b = be / (Vb0 - axc) * (-qp - Ce * (pb - pacc) + qb)
            # -- stage 2 at t + h/2 (state + h/2 k1, w_mid); its velocity k2x is vs
            xs = x + h2 * v
            vs = v + h2 * k1v
            pas = pa + h2 * k1a
            pbs = pb + h2 * k1b
            dab = pas - pbs
            k2v = (A * dab - Bc * vs - K * xs - d) * inv_m
            if xs >= xmax:
                if k2v > 0.0:
                    k2v = 0.0
                xc = xmax
            elif xs <= nxmax:
                if k2v < 0.0:
                    k2v = 0.0
                xc = nxmax
            else:
                xc = xs
            if pas >= p_mk:
                qa = 0.0
            else:
                y = p_mk - pas
                qa = Gm * (y * y * inv_2dl) if y < dl else Gm * (y - half_dl)
            if pas > p_rv:
                y = pas - p_rv
                qa -= Gr * (y * y * inv_2dl) if y < dl else Gr * (y - half_dl)
            if pbs >= p_mk:
                qb = 0.0
            else:
                y = p_mk - pbs
                qb = Gm * (y * y * inv_2dl) if y < dl else Gm * (y - half_dl)
            if pbs > p_rv:
                y = pbs - p_rv
                qb -= Gr * (y * y * inv_2dl) if y < dl else Gr * (y - half_dl)
            qw_mid = Dp * w_mid
            qp = qw_mid - A * vs - Ci * dab
            axc = A * xc
            k2x = vs
            k2a = be / (Va0 + axc) * (qp - Ce * (pas - pacc) + qa)
            k2b = be / (Vb0 - axc) * (-qp - Ce * (pbs - pacc) + qb)
            # -- stage 3 at t + h/2 (state + h/2 k2, w_mid)
            xs = x + h2 * k2x
            vs = v + h2 * k2v
            pas = pa + h2 * k2a
            pbs = pb + h2 * k2b
            dab = pas - pbs
            k3v = (A * dab - Bc * vs - K * xs - d) * inv_m
            if xs >= xmax:
                if k3v > 0.0:
                    k3v = 0.0
                xc = xmax
            elif xs <= nxmax:
                if k3v < 0.0:
                    k3v = 0.0
                xc = nxmax
            else:
                xc = xs
            if pas >= p_mk:
                qa = 0.0
            else:
                y = p_mk - pas
                qa = Gm * (y * y * inv_2dl) if y < dl else Gm * (y - half_dl)
            if pas > p_rv:
                y = pas - p_rv
                qa -= Gr * (y * y * inv_2dl) if y < dl else Gr * (y - half_dl)
            if pbs >= p_mk:
                qb = 0.0
            else:
                y = p_mk - pbs
                qb = Gm * (y * y * inv_2dl) if y < dl else Gm * (y - half_dl)
            if pbs > p_rv:
                y = pbs - p_rv
                qb -= Gr * (y * y * inv_2dl) if y < dl else Gr * (y - half_dl)
            qp = qw_mid - A * vs - Ci * dab
            axc = A * xc
            k3x = vs
            k3a = be / (Va0 + axc) * (qp - Ce * (pas - pacc) + qa)
            k3b = be / (Vb0 - axc) * (-qp - Ce * (pbs - pacc) + qb)
            # -- stage 4 at t + h (state + h k3, w_end)
            xs = x + h * k3x
            vs = v + h * k3v
            pas = pa + h * k3a
            pbs = pb + h * k3b
            dab = pas - pbs
            k4v = (A * dab - Bc * vs - K * xs - d) * inv_m
            if xs >= xmax:
                if k4v > 0.0:
                    k4v = 0.0
                xc = xmax
            elif xs <= nxmax:
                if k4v < 0.0:
                    k4v = 0.0
                xc = nxmax
            else:
                xc = xs
            if pas >= p_mk:
                qa = 0.0
            else:
                y = p_mk - pas
                qa = Gm * (y * y * inv_2dl) if y < dl else Gm * (y - half_dl)
            if pas > p_rv:
                y = pas - p_rv
                qa -= Gr * (y * y * inv_2dl) if y < dl else Gr * (y - half_dl)
            if pbs >= p_mk:
                qb = 0.0
            else:
                y = p_mk - pbs
                qb = Gm * (y * y * inv_2dl) if y < dl else Gm * (y - half_dl)
            if pbs > p_rv:
                y = pbs - p_rv
                qb -= Gr * (y * y * inv_2dl) if y < dl else Gr * (y - half_dl)
            qw = Dp * w_end  # also the pump flow of the next sub-step's stage 1
            qp = qw - A * vs - Ci * dab
            axc = A * xc
            k4a = be / (Va0 + axc) * (qp - Ce * (pas - pacc) + qa)
            k4b = be / (Vb0 - axc) * (-qp - Ce * (pbs - pacc) + qb)
            # -- RK4 update
            x += h6 * (v + 2.0 * (k2x + k3x) + vs)
            v += h6 * (k1v + 2.0 * (k2v + k3v) + k4v)
            pa += h6 * (k1a + 2.0 * (k2a + k3a) + k4a)
            pb += h6 * (k1b + 2.0 * (k2b + k3b) + k4b)
            w = w_end
            # inelastic end stops (exact clamp)
            if x > xmax:
                x = xmax
                if v > 0.0:
                    v = 0.0
            elif x < nxmax:
                x = nxmax
                if v < 0.0:
                    v = 0.0
            # ideal limits beyond the valves' rating
            if pa < pmin:
                pa = pmin
            elif pa > pmax:
                pa = pmax
            if pb < pmin:
                pb = pmin
            elif pb > pmax:
                pb = pmax
        self._x, self._v, self._pa, self._pb, self._w = x, v, pa, pb, w
        # time = t_base + k*dt while dt repeats (no round-off drift over long runs)
        if dt == self._dt_run:
            self._n_run += 1
        else:
            self._t_base, self._dt_run, self._n_run = self._t, dt, 1
        self._t = self._t_base + self._n_run * dt
        self._substeps_last = n

    # ---------------------------------------------------------------- outputs
    def _acceleration(self) -> float:
        """The rhs's acceleration at the current state: load eq. (5), none outwards at an end stop."""
        A, inv_m, K, d, Bc = self._constants[:5]
        x = self._x
        a = (A * (self._pa - self._pb) - Bc * self._v - K * x - d) * inv_m
        xmax = self._xmax
        if x >= xmax:
            if a > 0.0:
                a = 0.0
        elif x <= -xmax:
            if a < 0.0:
                a = 0.0
        return a

    def measure(self) -> np.ndarray:
        """Sensor outputs at time_s, ordered as signal_names (noise + quantisation).

        Gaussian noise (seeded) on every channel; position rounded to
        position_resolution_m; the two pressure channels through a unipolar
        pressure_adc_bits converter over [0, pressure_full_scale_pa). v and a stand
        for the outputs of a state observer (the paper's rig measures position only).
        Each call draws new noise.
        """
        return np.array(self.measure_values(), dtype=np.float64)

    def measure_values(self) -> list[float]:
        """:meth:`measure` as a list of plain floats (the same values, no array built)."""
        x, v, a, pa, pb, w = self._x, self._v, self._acceleration(), self._pa, self._pb, self._w
        if self._noisy:
            if self._noise_pos >= len(self._noise_buf):  # draw in blocks: cheaper per call
                self._noise_buf = self._rng.standard_normal((_NOISE_BLOCK, 6)).tolist()
                self._noise_pos = 0
            z = self._noise_buf[self._noise_pos]
            self._noise_pos += 1
            s = self._stds
            x += s[0] * z[0]
            v += s[1] * z[1]
            a += s[2] * z[2]
            pa += s[3] * z[3]
            pb += s[4] * z[4]
            w += s[5] * z[5]
        # sensors.quantise and sensors.adc_convert, inline
        step, lsb, top = self._sensors
        if step > 0.0:
            x = math.floor(x / step + 0.5) * step
        if top:
            code = math.floor(pa / lsb + 0.5)
            pa = (0 if code < 0 else top if code > top else code) * lsb
            code = math.floor(pb / lsb + 0.5)
            pb = (0 if code < 0 else top if code > top else code) * lsb
        return [x, v, a, pa, pb, w]

    def valve_flows_m3_s(self) -> dict[str, float]:
        """Make-up (into the chamber) and relief (out of it) flows at the current state."""
        p = self.params
        dl = p.valve_smoothing_pa

        def ramp(y: float) -> float:
            return 0.0 if y <= 0.0 else (y * y / (2.0 * dl) if y < dl else y - dl / 2.0)

        p_mk = p.accumulator_pressure_pa - p.check_valve_cracking_pa
        p_rv = p.relief_pressure_pa - p.relief_override_pa
        gm, gr = p.check_valve_conductance_m3_s_pa, self._g_relief
        return {
            "makeup_a_m3_s": gm * ramp(p_mk - self._pa),
            "makeup_b_m3_s": gm * ramp(p_mk - self._pb),
            "relief_a_m3_s": gr * ramp(self._pa - p_rv),
            "relief_b_m3_s": gr * ramp(self._pb - p_rv),
        }

    def true_state(self) -> dict[str, float]:
        """Noiseless physical state (tests and analysis)."""
        p = self.params
        x = self._x
        contact = 1.0 if x >= self._xmax else -1.0 if x <= -self._xmax else 0.0
        return {
            "time_s": self._t,
            "x_m": x,
            "v_m_s": self._v,
            "a_m_s2": self._acceleration(),
            "pa_pa": self._pa,
            "pb_pa": self._pb,
            "load_pressure_pa": self._pa - self._pb,
            "motor_speed_rad_s": self._w,
            "motor_setpoint_rad_s": self._w_set,
            "command_V": self._u,
            "pump_flow_m3_s": p.pump_displacement_m3_rad * self._w,
            **self.valve_flows_m3_s(),
            "end_stop_contact": contact,
            "substeps_last_step": float(self._substeps_last),
        }


def benchmark(seconds: float = 2.0, dt_s: float = 1e-3, params: PumpCylinderParams | None = None,
              repeats: int = 3) -> dict[str, float]:
    """Time model.step (and step + measure) at dt_s; prints and returns the figures.

    Command 1.8 V + 0.5 V sin(2 pi t) (holding speed ~ 240 r/min plus a +-70 r/min swing,
    the piston moves ~+-0.1 mm about mid-stroke), and full speed: +10 V for the whole
    run (the piston runs up until Table 1's leakage stalls it at ~2 MPa load pressure).
    Baseline in the same run: ValveCylinderModel.step at the same dt. Best of ``repeats``.
    """
    params = params or PumpCylinderParams()
    n = int(round(seconds / dt_s))
    cmds = [1.8 + 0.5 * math.sin(2.0 * math.pi * k * dt_s) for k in range(n)]

    def timed(fn) -> float:
        best = math.inf
        for _ in range(repeats):
            model = PumpCylinderModel(params)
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
            model.step(10.0, dt_s)

    def run_baseline(_model):
        # baseline in the same run: the valve-cylinder plant (RK4, ~2 sub-steps) on its own test command
        valve = ValveCylinderModel()
        for k in range(n):
            valve.step(2.0 * math.cos(math.pi * k * dt_s), dt_s)

    from .valve_cylinder import ValveCylinderModel

    probe = PumpCylinderModel(params)
    probe.step(cmds[0], dt_s)
    substeps = probe.true_state()["substeps_last_step"]
    t_step, t_both, t_stop = timed(run_step), timed(run_both), timed(run_stop)
    t_base = timed(run_baseline)
    out = {
        "substeps_per_step": substeps,
        "step_us": 1e6 * t_step / n,
        "step_plus_measure_us": 1e6 * t_both / n,
        "step_full_speed_us": 1e6 * t_stop / n,
        "cpu_s_per_simulated_s": t_step / seconds,
        "real_time_factor": seconds / t_step,
        "real_time_factor_with_measure": seconds / t_both,
        "baseline_valve_cylinder_step_us": 1e6 * t_base / n,
    }
    print(
        f"pump_cylinder @ dt={dt_s * 1e3:g} ms: {substeps:.0f} RK4 sub-steps per step, step {out['step_us']:.1f} us "
        f"({out['cpu_s_per_simulated_s'] * 1e3:.1f} ms CPU per simulated s, {out['real_time_factor']:.0f}x real time); "
        f"step+measure {out['step_plus_measure_us']:.1f} us ({out['real_time_factor_with_measure']:.0f}x); "
        f"full speed (+10 V) {out['step_full_speed_us']:.1f} us\n"
        f"  baseline, same run: valve_cylinder step {out['baseline_valve_cylinder_step_us']:.1f} us "
        f"(pump/valve = {t_step / t_base:.2f})"
    )
    return out


if __name__ == "__main__":  # python -m eh_plant_sim.models.pump_cylinder
    benchmark()
