"""Valve-controlled double-rod cylinder (Guan & Pan 2008, Control Eng. Practice 16:1275).

Pure Python (no rclpy). Equation numbers refer to the paper
(``shared/seeds/guan_pan_2008_adaptive_sliding_valve_hydraulic.txt``);
full documentation with the origin of every number: ``docs/plants/valve_cylinder.md``.

State (6): piston position x, velocity v, chamber pressures P1, P2 (gauge, Pa),
spool position xs and its rate (both in volt-equivalent: xs = u in steady state).

Physics, richer than the controller's design model (eqs 6-10):

* Force balance, eq. (1) with the paper's lumped Fl(t) split into a constant load
  force, Coulomb friction (smoothed, tanh) and viscous friction::

      m*a = (P1 - P2)*A - K*x - F_load - F_c*tanh(v/v_c) - b*v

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
* Pressures stay physical: projected onto [cavitation_pressure_pa, Ps] after each
  sub-step (ideal anti-cavitation make-up check valves from return, ideal check
  valves to the supply line).

Integration: fixed, equal sub-steps of classical RK4 for (x, v, P1, P2) inside one
``step``; the spool enters exactly at the RK4 stage times. The sub-step is the largest
that satisfies ``h <= integrator_max_substep_s`` and ``h * lambda <= 1``, where
lambda estimates the fastest local eigenvalue (hydraulic natural frequency, pressure
flow-gain of the orifices incl. the laminar region, friction slope); the bound is
quartered while |v| is near the tanh band of the Coulomb term. Plain float
arithmetic (no numpy inside the step) for speed: ~10 us per 1 ms step (see
``benchmark``).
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
from .sensors import adc_scale

__all__ = ["ValveCylinderParams", "ValveCylinderModel", "benchmark"]

#: Cylinder 40 mm bore / 22 mm rod / 300 mm stroke (paper sec. 4).
_PISTON_AREA_M2 = math.pi / 4.0 * (0.040**2 - 0.022**2)  # 8.7650e-4 m^2

#: RK4 step-size bound h * lambda_max <= this (stability limit is 2.785 on the real axis).
STIFFNESS_STEP_FACTOR = 1.0
#: While |v| is within FRICTION_BAND_WIDTH * v_c (+ |a| dt) the sub-step bound is
#: integrator_max_substep_s * FRICTION_BAND_SUBSTEP_RATIO: the smoothed Coulomb term
#: swings by 2*F_c there and dominates the RK4 error otherwise.
FRICTION_BAND_WIDTH = 3.0
FRICTION_BAND_SUBSTEP_RATIO = 0.25
#: measure() draws its noise in blocks of this many 7-vectors (same sequence per seed).
_NOISE_BLOCK = 256


@dataclasses.dataclass(frozen=True)
class ValveCylinderParams:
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
    coulomb_friction_n: float = param(40.0, 0.0, 1e6, doc="Coulomb friction F_c (part of Fl)")
    coulomb_velocity_scale_m_s: float = param(1e-3, 0.0, 1.0, lo_open=True,
                                              doc="tanh smoothing velocity v_c of the Coulomb term")
    viscous_friction_n_s_m: float = param(300.0, 0.0, 1e7, doc="viscous friction b (part of Fl)")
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
    # --- sensors (paper sec. 4: 12-bit A/D) ---
    position_resolution_m: float = param(1e-6, 0.0, 1.0, doc="position quantisation step (0 = none)")
    position_noise_std_m: float = param(1e-6, 0.0, 1.0, doc="position noise std")
    velocity_noise_std_m_s: float = param(5e-4, 0.0, 10.0, doc="velocity noise std")
    acceleration_noise_std_m_s2: float = param(1e-2, 0.0, 100.0, doc="acceleration noise std")
    pressure_noise_std_pa: float = param(2e3, 0.0, 1e7, doc="noise std of each pressure channel")
    pressure_adc_bits: int = param(12, 0, 24, doc="A/D bits of the pressure channels (0 = ideal)")
    pressure_full_scale_pa: float = param(1e7, 0.0, 1e9, lo_open=True, doc="pressure transducer range 0..FS")
    seed: int = param(0, 0, 2**63 - 1, doc="seed of the sensor-noise generator")
    # --- initial state ---
    initial_position_m: float = param(0.0, -5.0, 5.0, doc="initial piston position (0 = mid-stroke)")
    initial_pressures_equilibrium: bool = param(True, doc="start at the force equilibrium, P1 + P2 = Ps + Pr")
    initial_pressure_1_pa: float = param(3e6, -1.01325e5, 1e8, doc="P1(0) if not initial_pressures_equilibrium")
    initial_pressure_2_pa: float = param(3e6, -1.01325e5, 1e8, doc="P2(0) if not initial_pressures_equilibrium")
    # --- numerics ---
    integrator_max_substep_s: float = param(5e-4, 0.0, 1e-2, lo_open=True, doc="largest RK4 sub-step")

    def __post_init__(self) -> None:
        _params.validate_fields(self)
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
        if abs(self.initial_position_m) > self.stroke_m / 2.0:
            raise ValueError(
                f"parameter 'initial_position_m' = {self.initial_position_m!r} out of range: "
                f"allowed {-self.stroke_m / 2:g} <= initial_position_m <= {self.stroke_m / 2:g} (stroke_m/2)"
            )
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
        """P1 - P2 that holds the piston at rest at initial_position_m, eq. (1) with a = v = 0."""
        return (self.spring_stiffness_n_m * self.initial_position_m + self.external_force_n) / self.piston_area_m2

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]) -> ValveCylinderParams:
        """Build from a flat mapping; unknown names, wrong types, bad ranges -> ValueError.

        Missing names take their defaults; the reserved key ``preset`` is ignored.
        """
        return _params.from_mapping(cls, mapping)

    def to_mapping(self) -> dict[str, Any]:
        """Flat ``{name: value}`` dict (ROS 2 parameter / JSON friendly)."""
        return _params.to_mapping(self)


class ValveCylinderModel(RuntimeParameters):
    """Valve-controlled double-rod cylinder plant, see the module docstring.

    ``update_parameters(changes)`` (from :class:`RuntimeParameters`) changes parameters
    while running; the state is kept and ``_derive()`` recomputes the constants below.
    """

    bench = "valve_cylinder"
    signal_names = ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "ps_pa", "pr_pa")
    command_name = "valve_voltage_V"
    command_limits = (-10.0, 10.0)
    safe_command = 0.0
    #: read only by reset(): refused by update_parameters
    startup_only_parameters = frozenset({
        "seed", "initial_position_m", "initial_pressures_equilibrium", "initial_pressure_1_pa",
        "initial_pressure_2_pa",
    })

    def __init__(self, params: ValveCylinderParams | None = None) -> None:
        if params is None:
            params = ValveCylinderParams()
        if not isinstance(params, ValveCylinderParams):
            raise TypeError(f"params must be ValveCylinderParams, got {type(params).__name__}")
        self.params = params
        self._derive()
        self.reset()

    def _derive(self) -> None:
        """Everything computed from self.params outside reset(); the state is not touched."""
        p = self.params
        self._wn = 2.0 * math.pi * p.valve_bandwidth_hz
        self._zeta = p.valve_damping_ratio
        self._xmax = p.stroke_m / 2.0
        self._pl2 = p.orifice_laminar_pressure_pa**2
        self._phi_cache: dict[float, tuple[float, ...]] = {}
        # Constant part of the stiffness estimate: friction slope (F_c/v_c + b)/m.
        lam_fric = (p.coulomb_friction_n / p.coulomb_velocity_scale_m_s + p.viscous_friction_n_s_m) / p.mass_kg
        self._stds = (
            p.position_noise_std_m, p.velocity_noise_std_m_s, p.acceleration_noise_std_m_s2,
            p.pressure_noise_std_pa, p.pressure_noise_std_pa, p.pressure_noise_std_pa, p.pressure_noise_std_pa,
        )
        self._v_band = FRICTION_BAND_WIDTH * p.coulomb_velocity_scale_m_s if p.coulomb_friction_n > 0.0 else -1.0
        self._noisy = any(s > 0.0 for s in self._stds)
        self._constants = self._dynamics_constants()
        A = p.piston_area_m2
        be = p.bulk_modulus_pa
        self._stiffness_constants = (
            A, p.volume_1_m3, p.volume_2_m3, be, be * A * A, p.mass_kg, self._pl2, p.supply_pressure_pa,
            p.return_pressure_pa, p.valve_spool_limit_v, p.leakage_coefficient_m3_s_pa,
            p.valve_gain_1_m3_s_v_sqrtpa, p.valve_gain_2_m3_s_v_sqrtpa, lam_fric, self._xmax,
        )
        # measure(): position quantisation step, pressure A/D (LSB, top code), Ps, Pr
        self._sensors = (p.position_resolution_m, *adc_scale(p.pressure_full_scale_pa, p.pressure_adc_bits),
                         p.supply_pressure_pa, p.return_pressure_pa)
        self._rhs = self._make_rhs()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Back to the initial state; noise generator re-seeded from params.seed."""
        p = self.params
        x0 = p.initial_position_m
        if p.initial_pressures_equilibrium:
            # Force balance eq. (1) at rest; P1 + P2 = Ps + Pr is where a critical-centre
            # valve with symmetric centre leakage settles.
            dp = p.equilibrium_pressure_difference_pa()
            pm = 0.5 * (p.supply_pressure_pa + p.return_pressure_pa)
            p1, p2 = pm + 0.5 * dp, pm - 0.5 * dp
        else:
            p1, p2 = p.initial_pressure_1_pa, p.initial_pressure_2_pa
        self._x, self._v, self._p1, self._p2 = float(x0), 0.0, float(p1), float(p2)
        self._xs, self._vs = 0.0, 0.0
        self._a_last = 0.0
        self._u = self.safe_command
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

    # --------------------------------------------------------------- dynamics
    def _dynamics_constants(self) -> tuple[float, ...]:
        """The float constants of the right-hand side, shared by ``_make_rhs`` and ``step``."""
        p = self.params
        return (
            p.piston_area_m2,                       # A
            1.0 / p.mass_kg,                        # inv_m
            p.spring_stiffness_n_m,                 # K
            p.external_force_n,                     # Fl
            p.coulomb_friction_n,                   # Fc
            1.0 / p.coulomb_velocity_scale_m_s,     # inv_vc
            p.viscous_friction_n_s_m,               # b
            p.bulk_modulus_pa,                      # be
            p.leakage_coefficient_m3_s_pa,          # Ct
            p.valve_gain_1_m3_s_v_sqrtpa,           # g1
            p.valve_gain_2_m3_s_v_sqrtpa,           # g2
            p.volume_1_m3,                          # V1
            p.volume_2_m3,                          # V2
            p.supply_pressure_pa,                   # Ps
            p.return_pressure_pa,                   # Pr
            self._pl2,                              # pl2
            self._xmax,                             # xmax
            p.valve_spool_limit_v,                  # xsl
        )

    def _make_rhs(self):
        """Build the right-hand side of eqs (1),(2),(5) as a closure over float constants.

        ``step`` evaluates the same expressions inline at its four RK4 stages (a call per
        stage costs a fifth of the step); keep the two in agreement
        (tests/test_inlined_dynamics.py checks them against each other bit for bit).
        """
        A, inv_m, K, Fl, Fc, inv_vc, b, be, Ct, g1, g2, V1, V2, Ps, Pr, pl2, xmax, xsl = self._constants
        sqrt = math.sqrt
        tanh = math.tanh

        def rhs(x, v, p1, p2, xs):
            # spool opening, saturated at the travel stop
            if xs > xsl:
                xs = xsl
            elif xs < -xsl:
                xs = -xsl
            # eq. (5) with sign switch s(xs), regularised signed sqrt sq(d) = d/(d^2+pl^2)^(1/4)
            if xs >= 0.0:
                d1 = Ps - p1
                d2 = p2 - Pr
            else:
                d1 = p1 - Pr
                d2 = Ps - p2
            q1 = g1 * xs * d1 / sqrt(sqrt(d1 * d1 + pl2))
            q2 = g2 * xs * d2 / sqrt(sqrt(d2 * d2 + pl2))
            # eq. (1) + friction; inelastic end stop: no outward acceleration in contact
            a = (A * (p1 - p2) - K * x - Fl - Fc * tanh(v * inv_vc) - b * v) * inv_m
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
            # eq. (2): continuity with V1 + A x and V2 - A x, internal leakage Ct
            leak = Ct * (p1 - p2)
            dp1 = be / (V1 + A * xc) * (q1 - A * v - leak)
            dp2 = be / (V2 - A * xc) * (A * v + leak - q2)
            return v, a, dp1, dp2

        return rhs

    def _stiffness(self, x: float, p1: float, p2: float, xs_abs: float) -> float:
        """Estimate of the fastest local eigenvalue magnitude (1/s) for the sub-step choice.

        max of the hydraulic natural frequency sqrt(be A^2 (1/V1 + 1/V2)/m), the pressure
        flow-gain rates be/Vi (g_i |xs| f_i + Ct) and the friction slope.
        """
        A, V1, V2, be, be_a2, m, pl2, Ps, Pr, xsl, Ct, g1, g2, lam, xmax = self._stiffness_constants
        sqrt = math.sqrt
        xc = -xmax if -xmax > x else x  # min(max(x, -xmax), xmax)
        if xmax < xc:
            xc = xmax
        V1x = V1 + A * xc
        V2x = V2 - A * xc
        lam_h = sqrt(be_a2 * (1.0 / V1x + 1.0 / V2x) / m)
        # d(sq)/dd <= 1/sqrt(sqrt(d^2 + pl^2)); worst orifice of either spool direction
        f1 = 1.0 / sqrt(sqrt((Ps - p1) ** 2 + pl2))
        f = 1.0 / sqrt(sqrt((p1 - Pr) ** 2 + pl2))
        if f > f1:
            f1 = f
        f2 = 1.0 / sqrt(sqrt((Ps - p2) ** 2 + pl2))
        f = 1.0 / sqrt(sqrt((p2 - Pr) ** 2 + pl2))
        if f > f2:
            f2 = f
        xe = xsl if xsl < xs_abs else xs_abs
        lam_p1 = be / V1x * (g1 * xe * f1 + Ct)
        lam_p2 = be / V2x * (g2 * xe * f2 + Ct)
        # max(lam_h, lam_p1, lam_p2, lam_fric), as the builtin compares them
        if lam_p1 > lam_h:
            lam_h = lam_p1
        if lam_p2 > lam_h:
            lam_h = lam_p2
        return lam if lam > lam_h else lam_h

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
        """Hold ``command`` (clamped to command_limits; NaN -> safe_command) for ``dt_s``."""
        dt = float(dt_s)
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"dt_s must be a positive finite number of seconds, got {dt_s!r}")
        u = float(command)
        if u != u:
            u = self.safe_command
        lo, hi = self.command_limits
        u = lo if u < lo else hi if u > hi else u
        self._u = u

        x, v, p1, p2, xs, vs = self._x, self._v, self._p1, self._p2, self._xs, self._vs
        h_max = self.params.integrator_max_substep_s
        if abs(v) < self._v_band + abs(self._a_last) * dt:
            # velocity in or reaching the tanh band of the Coulomb term within this step:
            # the friction force changes by 2*F_c over a few v_c; resolve it finer
            h_max *= FRICTION_BAND_SUBSTEP_RATIO
        xs_abs = abs(xs)
        u_abs = abs(u)
        n = substep_count(dt, h_max, self._stiffness(x, p1, p2, u_abs if u_abs > xs_abs else xs_abs),
                          STIFFNESS_STEP_FACTOR)
        h = dt / n
        h2 = 0.5 * h
        h6 = h / 6.0
        m11, m12, _m21, _m22, e11, e12, e21, e22 = self._phi_cache.get(h) or self._phi(h)
        A, inv_m, K, Fl, Fc, inv_vc, b, be, Ct, g1, g2, V1, V2, Ps, Pr, pl2, xmax, xsl = self._constants
        nxmax = -xmax
        nxsl = -xsl
        sqrt = math.sqrt
        tanh = math.tanh
        pmin = self.params.cavitation_pressure_pa
        pmax = self.params.supply_pressure_pa
        # orifice terms of the spool position at the sub-step's start: opening saturated at
        # the travel stop, its sign s(xs) and g_i * xs of eq. (5)
        xe = xsl if xs > xsl else (nxsl if xs < nxsl else xs)
        positive = xe >= 0.0
        gx1 = g1 * xe
        gx2 = g2 * xe
        for _ in range(n):
            # spool, exact: at t, t + h/2, t + h
            e = xs - u
            xs_mid = u + m11 * e + m12 * vs
            xs_end = u + e11 * e + e12 * vs
            vs_end = e21 * e + e22 * vs
            # Classical RK4 on (x, v, P1, P2). Each stage is _make_rhs's rhs written out,
            # the same operations in the same order (shared subterms computed once):
            # orifice flows eq. (5), force balance eq. (1) with the inelastic end stop,
            # continuity eq. (2).
            # -- stage 1 at (x, v, p1, p2, xs); its velocity k1x is v
            if positive:
                d1 = Ps - p1
                d2 = p2 - Pr
            else:
                d1 = p1 - Pr
                d2 = Ps - p2
            q1 = gx1 * d1 / sqrt(sqrt(d1 * d1 + pl2))
            q2 = gx2 * d2 / sqrt(sqrt(d2 * d2 + pl2))
            dp = p1 - p2
            k1v = (A * dp - K * x - Fl - Fc * tanh(v * inv_vc) - b * v) * inv_m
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
            leak = Ct * dp
            av = A * v
            axc = A * xc
            k1p = be / (V1 + axc) * (q1 - av - leak)
            k1q = be / (V2 - axc) * (av + leak - q2)
            # orifice terms at xs_mid (stages 2 and 3)
            xe = xsl if xs_mid > xsl else (nxsl if xs_mid < nxsl else xs_mid)
            positive = xe >= 0.0
            gx1 = g1 * xe
            gx2 = g2 * xe
            # -- stage 2 at t + h/2 (state + h/2 k1, xs_mid); its velocity k2x is vm
            xm = x + h2 * v
            vm = v + h2 * k1v
            p1m = p1 + h2 * k1p
            p2m = p2 + h2 * k1q
            if positive:
                d1 = Ps - p1m
                d2 = p2m - Pr
            else:
                d1 = p1m - Pr
                d2 = Ps - p2m
            q1 = gx1 * d1 / sqrt(sqrt(d1 * d1 + pl2))
            q2 = gx2 * d2 / sqrt(sqrt(d2 * d2 + pl2))
            dp = p1m - p2m
            k2v = (A * dp - K * xm - Fl - Fc * tanh(vm * inv_vc) - b * vm) * inv_m
            if xm >= xmax:
                if k2v > 0.0:
                    k2v = 0.0
                xc = xmax
            elif xm <= nxmax:
                if k2v < 0.0:
                    k2v = 0.0
                xc = nxmax
            else:
                xc = xm
            leak = Ct * dp
            av = A * vm
            axc = A * xc
            k2x = vm
            k2p = be / (V1 + axc) * (q1 - av - leak)
            k2q = be / (V2 - axc) * (av + leak - q2)
            # -- stage 3 at t + h/2 (state + h/2 k2, xs_mid)
            xm = x + h2 * k2x
            vm = v + h2 * k2v
            p1m = p1 + h2 * k2p
            p2m = p2 + h2 * k2q
            if positive:
                d1 = Ps - p1m
                d2 = p2m - Pr
            else:
                d1 = p1m - Pr
                d2 = Ps - p2m
            q1 = gx1 * d1 / sqrt(sqrt(d1 * d1 + pl2))
            q2 = gx2 * d2 / sqrt(sqrt(d2 * d2 + pl2))
            dp = p1m - p2m
            k3v = (A * dp - K * xm - Fl - Fc * tanh(vm * inv_vc) - b * vm) * inv_m
            if xm >= xmax:
                if k3v > 0.0:
                    k3v = 0.0
                xc = xmax
            elif xm <= nxmax:
                if k3v < 0.0:
                    k3v = 0.0
                xc = nxmax
            else:
                xc = xm
            leak = Ct * dp
            av = A * vm
            axc = A * xc
            k3x = vm
            k3p = be / (V1 + axc) * (q1 - av - leak)
            k3q = be / (V2 - axc) * (av + leak - q2)
            # orifice terms at xs_end (stage 4, and stage 1 of the next sub-step)
            xe = xsl if xs_end > xsl else (nxsl if xs_end < nxsl else xs_end)
            positive = xe >= 0.0
            gx1 = g1 * xe
            gx2 = g2 * xe
            # -- stage 4 at t + h (state + h k3, xs_end)
            xm = x + h * k3x
            vm = v + h * k3v
            p1m = p1 + h * k3p
            p2m = p2 + h * k3q
            if positive:
                d1 = Ps - p1m
                d2 = p2m - Pr
            else:
                d1 = p1m - Pr
                d2 = Ps - p2m
            q1 = gx1 * d1 / sqrt(sqrt(d1 * d1 + pl2))
            q2 = gx2 * d2 / sqrt(sqrt(d2 * d2 + pl2))
            dp = p1m - p2m
            k4v = (A * dp - K * xm - Fl - Fc * tanh(vm * inv_vc) - b * vm) * inv_m
            if xm >= xmax:
                if k4v > 0.0:
                    k4v = 0.0
                xc = xmax
            elif xm <= nxmax:
                if k4v < 0.0:
                    k4v = 0.0
                xc = nxmax
            else:
                xc = xm
            leak = Ct * dp
            av = A * vm
            axc = A * xc
            k4p = be / (V1 + axc) * (q1 - av - leak)
            k4q = be / (V2 - axc) * (av + leak - q2)
            # -- RK4 update
            x += h6 * (v + 2.0 * (k2x + k3x) + vm)
            v += h6 * (k1v + 2.0 * (k2v + k3v) + k4v)
            p1 += h6 * (k1p + 2.0 * (k2p + k3p) + k4p)
            p2 += h6 * (k1q + 2.0 * (k2q + k3q) + k4q)
            xs, vs = xs_end, vs_end
            a_last = k4v
            # inelastic end stops (exact clamp)
            if x > xmax:
                x = xmax
                if v > 0.0:
                    v = 0.0
            elif x < nxmax:
                x = nxmax
                if v < 0.0:
                    v = 0.0
            # physical pressures: make-up check valves / check valves to supply
            if p1 < pmin:
                p1 = pmin
            elif p1 > pmax:
                p1 = pmax
            if p2 < pmin:
                p2 = pmin
            elif p2 > pmax:
                p2 = pmax
        self._x, self._v, self._p1, self._p2, self._xs, self._vs = x, v, p1, p2, xs, vs
        self._a_last = a_last
        # time = t_base + k*dt while dt repeats (no round-off drift over long runs)
        if dt == self._dt_run:
            self._n_run += 1
        else:
            self._t_base, self._dt_run, self._n_run = self._t, dt, 1
        self._t = self._t_base + self._n_run * dt
        self._substeps_last = n

    # ---------------------------------------------------------------- outputs
    def _acceleration(self) -> float:
        """Acceleration from the force balance eq. (1) + friction at the current state (the rhs's)."""
        A, inv_m, K, Fl, Fc, inv_vc, b = self._constants[:7]
        x, v = self._x, self._v
        a = (A * (self._p1 - self._p2) - K * x - Fl - Fc * math.tanh(v * inv_vc) - b * v) * inv_m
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

        Noise (Gaussian, seeded) is added before quantisation; position is rounded to
        position_resolution_m; the four pressure channels go through a unipolar
        pressure_adc_bits converter over [0, pressure_full_scale_pa). Each call draws
        new noise.
        """
        return np.array(self.measure_values(), dtype=np.float64)

    def measure_values(self) -> list[float]:
        """:meth:`measure` as a list of plain floats (the same values, no array built)."""
        x, v, a, p1, p2 = self._x, self._v, self._acceleration(), self._p1, self._p2
        step, lsb, top, ps, pr = self._sensors
        if self._noisy:
            if self._noise_pos >= len(self._noise_buf):  # draw in blocks: cheaper per call
                self._noise_buf = self._rng.standard_normal((_NOISE_BLOCK, 7)).tolist()
                self._noise_pos = 0
            z = self._noise_buf[self._noise_pos]
            self._noise_pos += 1
            s = self._stds
            x += s[0] * z[0]
            v += s[1] * z[1]
            a += s[2] * z[2]
            p1 += s[3] * z[3]
            p2 += s[4] * z[4]
            ps += s[5] * z[5]
            pr += s[6] * z[6]
        # sensors.quantise and sensors.adc_convert, inline
        if step > 0.0:
            x = math.floor(x / step + 0.5) * step
        if top:
            floor = math.floor
            code = floor(p1 / lsb + 0.5)
            p1 = (0 if code < 0 else top if code > top else code) * lsb
            code = floor(p2 / lsb + 0.5)
            p2 = (0 if code < 0 else top if code > top else code) * lsb
            code = floor(ps / lsb + 0.5)
            ps = (0 if code < 0 else top if code > top else code) * lsb
            code = floor(pr / lsb + 0.5)
            pr = (0 if code < 0 else top if code > top else code) * lsb
        return [x, v, a, p1, p2, ps, pr]

    def true_state(self) -> dict[str, float]:
        """Noiseless physical state (tests and analysis)."""
        p = self.params
        x, v, p1, p2, xs = self._x, self._v, self._p1, self._p2, self._xs
        xe = min(max(xs, -p.valve_spool_limit_v), p.valve_spool_limit_v)
        pl2 = self._pl2
        if xe >= 0.0:
            d1, d2 = p.supply_pressure_pa - p1, p2 - p.return_pressure_pa
        else:
            d1, d2 = p1 - p.return_pressure_pa, p.supply_pressure_pa - p2
        q1 = p.valve_gain_1_m3_s_v_sqrtpa * xe * d1 / math.sqrt(math.sqrt(d1 * d1 + pl2))
        q2 = p.valve_gain_2_m3_s_v_sqrtpa * xe * d2 / math.sqrt(math.sqrt(d2 * d2 + pl2))
        contact = 1.0 if x >= self._xmax else -1.0 if x <= -self._xmax else 0.0
        return {
            "time_s": self._t,
            "x_m": x,
            "v_m_s": v,
            "a_m_s2": self._acceleration(),
            "p1_pa": p1,
            "p2_pa": p2,
            "ps_pa": p.supply_pressure_pa,
            "pr_pa": p.return_pressure_pa,
            "spool_V": xs,
            "spool_rate_V_s": self._vs,
            "command_V": self._u,
            "q1_m3_s": q1,
            "q2_m3_s": q2,
            "friction_force_n": p.coulomb_friction_n * math.tanh(v / p.coulomb_velocity_scale_m_s)
            + p.viscous_friction_n_s_m * v,
            "end_stop_contact": contact,
            "substeps_last_step": float(self._substeps_last),
        }


def benchmark(seconds: float = 2.0, dt_s: float = 1e-3, params: ValveCylinderParams | None = None,
              repeats: int = 3) -> dict[str, float]:
    """Time model.step (and step + measure) at dt_s; prints and returns the figures.

    Command 2 V * cos(pi t): the piston swings +-44 mm around mid-stroke (like the paper's
    0.5 Hz test), reversing once a second. Also times the worst case, the piston pinned at
    an end stop by +10 V (stiff orifice at P1 = Ps). Best of ``repeats`` runs.
    """
    params = params or ValveCylinderParams()
    n = int(round(seconds / dt_s))
    cmds = [2.0 * math.cos(math.pi * k * dt_s) for k in range(n)]

    def timed(fn) -> float:
        best = math.inf
        for _ in range(repeats):
            model = ValveCylinderModel(params)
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
        f"valve_cylinder @ dt={dt_s * 1e3:g} ms: step {out['step_us']:.1f} us "
        f"({out['cpu_s_per_simulated_s'] * 1e3:.1f} ms CPU per simulated s, {out['real_time_factor']:.0f}x real time); "
        f"step+measure {out['step_plus_measure_us']:.1f} us ({out['real_time_factor_with_measure']:.0f}x); "
        f"pinned at end stop {out['step_at_end_stop_us']:.1f} us"
    )
    return out


if __name__ == "__main__":  # python -c "from eh_plant_sim.models.valve_cylinder import benchmark; benchmark()"
    benchmark()
