"""Adaptive backstepping sliding mode control with a smooth dead-zone inverse (Wang et al. 2022).

Wang, Chen, Liu, Yan, Zhang, Liu, Liu, Ai: "Research on Position Control of an
Electro-Hydraulic Servo Closed Pump Control System", Processes 10 (2022) 1674,
sec. 4, as the series controller of its Fig. 4: the adaptive backstepping sliding
mode law (eqs 11-37) computes the actuator input u_d, the smooth dead-zone inverse
(eqs 40-46) maps it to the command v sent to the servo drive.
Full documentation: docs/controllers/wang2022_absmc_dz.md.

Design model (eqs 8-10)
-----------------------
States x1 = x, x2 = dx/dt, x3 = d2x/dt2; input u_c = the pump speed n_p (the paper:
"n_p = u_c"), here in r/min::

    dx3/dt = th1 x1 + th2 x2 + th3 x3 + th4 u_c + d^                              (10)
    th1 = -4 be Ct K/(Vt m),  th2 = -(4 be A^2 + 4 be Ct B + Vt K)/(Vt m),
    th3 = -(4 be Ct m + Vt B)/(Vt m),  th4 = 4 be A Dp/(Vt m),
    d^  = -4 be Ct d/(Vt m) - (dd/dt)/m                                            (9)

with the signs of MODELS.md sec. 3 (th1..th3 < 0, th4 > 0); Dp per r/min here.
The law estimates tau1 = th1/th4, tau2 = th2/th4, tau3 = th3/th4, tau4 = d^/th4,
tau5 = 1/th4 (below eq. 29); with d constant they are::

    tau1 = -Ct K/(A Dp),  tau2 = -(A/Dp + Ct B/(A Dp) + Vt K/(4 be A Dp)),
    tau3 = -(Ct m/(A Dp) + Vt B/(4 be A Dp)),  tau4 = -Ct d/(A Dp),  tau5 = Vt m/(4 be A Dp).

Control law (one tick, plain floats)
------------------------------------
    e1 = x1 - x1d                                                                  (11)
    x2d = dx1d - k1 e1,  e2 = x2 - x2d                                             (16), (13)
    dx2d = ddx1d - k1 (x2 - dx1d)                                                  (18)
    x3d = -k2 e2 - e1 - k1 x2 + ddx1d + k1 dx1d,  e3 = x3 - x3d                    (24), (23)
    dx3d = -k2 (x3 - dx2d) - (x2 - dx1d) - k1 x3 + dddx1d + k1 ddx1d               (d/dt of 24)
    s = c1 e1 + c2 e2 + e3                                                         (26)
    u_c = -k3 s - c1 tau5^ (x2 - dx1d) - c2 tau5^ (x3 - dx2d)
          - tau1^ x1 - tau2^ x2 - tau3^ x3 - tau4^ + tau5^ dx3d                     (33)
    dtau1^/dt = s x1/g1, dtau2^/dt = s x2/g2, dtau3^/dt = s x3/g3, dtau4^/dt = s/g4,
    dtau5^/dt = [s c1 (x2 - dx1d) + s c2 (x3 - dx2d) - s dx3d]/g5                  (35)

Stability (37): c1, c2, k1, k2, k3 > 0 and the leading principal minors of Q (36)
positive; the third is det Q = k1 k2 k3 + k1 k3 c2 - (k1 + k3 c1^2)/4 (the minus
sign is lost in the text extraction; re-derived). Checked at construction:
:class:`ValueError` if violated. Q mixes units (V of eq. 31 adds m^2 and m^2/s^2),
so (37) holds for the units used here: SI, u_c in r/min.

Dead-zone inverse (40)-(46), with the estimated dead-zone of eq. (39)::

    v = (u_d + mr br)/mr phi_r(u_d) + (u_d + ml bl)/ml phi_l(u_d)                  (40), (46)
    phi_r(u) = e^{u/e0}/(e^{u/e0} + e^{-u/e0}) = (1 + tanh(u/e0))/2,  phi_l = 1 - phi_r   (41)

u_d = u_c in r/min, br, bl in mV, mr, ml in (r/min)/mV (the bench's interpretation
of the paper's numbers, docs/plants/pump_cylinder.md); v in mV, sent in volts.

Safeguards not in the paper: the estimates are projected onto boxes derived from
explicit ranges of the physical parameters (the discrete projection of
``projection.projected_step``), adaptation is frozen while the command is clipped
(unless ``adapt_when_saturated``), and the command is clipped to +-command_limit_v.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from .base import ControlLaw, ReferenceSample, fields_mapping, known_fields
from .projection import check_bounds

__all__ = [
    "Wang2022Params",
    "Wang2022AbsmcDzLaw",
    "ESTIMATE_NAMES",
    "derive_tau",
    "derive_tau_bounds",
    "stability_minors",
    "dead_zone_inverse_mv",
]

ESTIMATE_NAMES = ("tau1", "tau2", "tau3", "tau4", "tau5")
_PHYSICAL = ("A", "m", "B", "K", "Ct", "be", "Vt", "Dp", "d")


def _f(**meta):
    return meta


@dataclass(frozen=True)
class Wang2022Params:
    """Configuration of :class:`Wang2022AbsmcDzLaw`: nominal model, ranges, gains, dead-zone estimate.

    Nominal physical parameters are Table 1 of the paper (initial estimates); each
    has a range ``[lo, hi]`` from which the projection boxes of tau1..tau5 follow
    (corner evaluation, exact: every tau is monotone in every parameter). Gains
    carry their units in the name (SI, u_c in r/min). Build with :meth:`from_mapping`.
    """

    # --- nominal design model, Table 1 ----------------------------------------------
    piston_area_m2: float = field(default=0.1134, metadata=_f(pos=True, doc="A_c"))
    mass_kg: float = field(default=500.0, metadata=_f(pos=True, doc="m_c"))
    viscous_damping_n_s_m: float = field(default=150.0, metadata=_f(nonneg=True, doc="B_c"))
    spring_stiffness_n_m: float = field(default=9e7, metadata=_f(nonneg=True, doc="K"))
    total_leakage_m3_s_pa: float = field(default=9e-11, metadata=_f(nonneg=True, doc="Ct"))
    bulk_modulus_pa: float = field(default=6.5e8, metadata=_f(pos=True, doc="beta_e"))
    total_volume_m3: float = field(default=9.15e-4, metadata=_f(pos=True, doc="Vt"))
    pump_displacement_m3_rev: float = field(default=8e-6, metadata=_f(pos=True, doc="D_p"))
    load_force_n: float = field(default=4e4, metadata=_f(doc="d (constant)"))
    # --- uncertainty ranges -> projection boxes -------------------------------------
    mass_range_kg: tuple = field(default=(400.0, 600.0), metadata=_f(range_of="mass_kg"))
    viscous_damping_range_n_s_m: tuple = field(default=(0.0, 1000.0), metadata=_f(range_of="viscous_damping_n_s_m"))
    spring_stiffness_range_n_m: tuple = field(default=(6e7, 1.2e8), metadata=_f(range_of="spring_stiffness_n_m"))
    total_leakage_range_m3_s_pa: tuple = field(default=(4.5e-11, 1.8e-10), metadata=_f(range_of="total_leakage_m3_s_pa"))
    bulk_modulus_range_pa: tuple = field(default=(4.5e8, 8.5e8), metadata=_f(range_of="bulk_modulus_pa"))
    total_volume_range_m3: tuple = field(default=(7.5e-4, 1.1e-3), metadata=_f(range_of="total_volume_m3"))
    pump_displacement_range_m3_rev: tuple = field(
        default=(5.6e-6, 1.04e-5), metadata=_f(range_of="pump_displacement_m3_rev"))
    load_force_range_n: tuple = field(default=(0.0, 8e4), metadata=_f(range_of="load_force_n", signed=True))
    # --- backstepping and sliding gains, eqs (16), (24), (26), (33) -----------------
    k1_per_s: float = field(default=30.0, metadata=_f(pos=True, doc="k1 of x2d (16)"))
    k2_per_s: float = field(default=20.0, metadata=_f(pos=True, doc="k2 of x3d (24)"))
    c1_per_s2: float = field(default=40.0, metadata=_f(pos=True, doc="c1 of the sliding surface (26)"))
    c2_per_s: float = field(default=20.0, metadata=_f(pos=True, doc="c2 of the sliding surface (26)"))
    k3_rpm_s2_per_m: float = field(default=1.0, metadata=_f(pos=True, doc="k3 of (33), r/min per m/s^2"))
    # --- adaptation (35): dtau_i/dt = s * regressor_i / gamma_i ---------------------
    adaptation: bool = field(default=True, metadata=_f(doc="false: estimates stay at their nominal values"))
    gamma: tuple = field(default=(1e-12, 1e-9, 1e-5, 1e-6, 1e-3), metadata=_f(size=5, pos=True, doc="gamma1..5 of (35)"))
    adapt_when_saturated: bool = field(default=False, metadata=_f(doc="keep adapting while the command is clipped"))
    # --- smooth dead-zone inverse (40)-(46), estimate of the dead-zone (39) ---------
    dead_zone_inverse: bool = field(default=True, metadata=_f(doc="false: v = u_d / mean slope (no breakpoints)"))
    dz_right_break_mv: float = field(default=27.92, metadata=_f(nonneg=True, doc="b_r^ (mV)"))
    dz_left_break_mv: float = field(default=-47.31, metadata=_f(nonpos=True, doc="b_l^ (mV)"))
    dz_right_slope_rpm_mv: float = field(default=0.1364, metadata=_f(pos=True, doc="m_r^ ((r/min)/mV)"))
    dz_left_slope_rpm_mv: float = field(default=0.142, metadata=_f(pos=True, doc="m_l^ ((r/min)/mV)"))
    e0_rpm: float = field(default=5.0, metadata=_f(pos=True, doc="e0 of phi_r, phi_l (41), r/min"))
    # --- output ------------------------------------------------------------------------
    command_limit_v: float = field(default=10.0, metadata=_f(pos=True, doc="|v| clip (servo drive input range)"))

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, _check(f.name, getattr(self, f.name), f.default, f.metadata))
        for f in dataclasses.fields(self):
            nominal_name = f.metadata.get("range_of")
            if nominal_name:
                lo, hi = getattr(self, f.name)
                nominal = getattr(self, nominal_name)
                if not lo <= nominal <= hi:
                    raise ValueError(
                        f"parameter {nominal_name!r} = {nominal!r} lies outside its range {f.name!r} = [{lo!r}, {hi!r}]"
                    )
        minors = stability_minors(self.k1_per_s, self.k2_per_s, self.k3_rpm_s2_per_m, self.c1_per_s2, self.c2_per_s)
        if not all(m > 0.0 for m in minors):
            raise ValueError(
                "gains violate the stability conditions (37) of Wang et al. 2022: the leading principal minors of Q "
                f"(36) must be > 0, got M1 = {minors[0]:.6g}, M2 = k1 k2 + k1 k3 c2^2 + k2 k3 c1^2 = {minors[1]:.6g}, "
                f"M3 = k1 k2 k3 + k1 k3 c2 - (k1 + k3 c1^2)/4 = {minors[2]:.6g} "
                f"(k1={self.k1_per_s:g}, k2={self.k2_per_s:g}, k3={self.k3_rpm_s2_per_m:g}, "
                f"c1={self.c1_per_s2:g}, c2={self.c2_per_s:g}); lower c1 or raise k1, k2, c2"
            )

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]) -> "Wang2022Params":
        return cls(**known_fields(cls, mapping))

    def to_mapping(self) -> dict[str, Any]:
        return fields_mapping(self)

    def replace(self, **changes: Any) -> "Wang2022Params":
        return dataclasses.replace(self, **changes)

    def physical_nominal(self) -> dict[str, float]:
        return {
            "A": self.piston_area_m2, "m": self.mass_kg, "B": self.viscous_damping_n_s_m,
            "K": self.spring_stiffness_n_m, "Ct": self.total_leakage_m3_s_pa, "be": self.bulk_modulus_pa,
            "Vt": self.total_volume_m3, "Dp": self.pump_displacement_m3_rev, "d": self.load_force_n,
        }

    def physical_ranges(self) -> dict[str, tuple[float, float]]:
        A = self.piston_area_m2
        return {
            "A": (A, A), "m": self.mass_range_kg, "B": self.viscous_damping_range_n_s_m,
            "K": self.spring_stiffness_range_n_m, "Ct": self.total_leakage_range_m3_s_pa,
            "be": self.bulk_modulus_range_pa, "Vt": self.total_volume_range_m3,
            "Dp": self.pump_displacement_range_m3_rev, "d": self.load_force_range_n,
        }


def _check(name: str, value: Any, default: Any, meta: Mapping[str, Any]) -> Any:
    """Type and range check of one field (int -> float promotion, list -> tuple)."""
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ValueError(f"parameter {name!r}: expected true/false, got {type(value).__name__} {value!r}")
        return value
    if isinstance(default, tuple):
        size = meta.get("size", 2)
        if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__len__") or len(value) != size:
            raise ValueError(f"parameter {name!r}: expected a list of {size} numbers, got {value!r}")
        items = tuple(_number(f"{name}[{i}]", v) for i, v in enumerate(value))
        if "range_of" in meta:
            lo, hi = items
            if lo > hi:
                raise ValueError(f"parameter {name!r}: lower bound {lo!r} > upper bound {hi!r}")
            if not meta.get("signed") and lo < 0.0:
                raise ValueError(f"parameter {name!r}: bounds must be >= 0, got {list(items)!r}")
        if meta.get("pos") and any(v <= 0.0 for v in items):
            raise ValueError(f"parameter {name!r}: every entry must be > 0, got {list(items)!r}")
        return items
    value = _number(name, value)
    if meta.get("pos") and value <= 0.0:
        raise ValueError(f"parameter {name!r} = {value!r} out of range: must be > 0")
    if meta.get("nonneg") and value < 0.0:
        raise ValueError(f"parameter {name!r} = {value!r} out of range: must be >= 0")
    if meta.get("nonpos") and value > 0.0:
        raise ValueError(f"parameter {name!r} = {value!r} out of range: must be <= 0")
    return value


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"parameter {name!r}: expected a number, got {type(value).__name__} {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"parameter {name!r}: must be finite, got {value!r}")
    return value


def stability_minors(k1: float, k2: float, k3: float, c1: float, c2: float) -> tuple[float, float, float]:
    """Leading principal minors of Q (36); all > 0 (with c1, c2 > 0) is condition (37)."""
    if min(k1, k2, k3, c1, c2) <= 0.0:
        return (min(k1, k2, k3, c1, c2), 0.0, 0.0)
    m1 = k1 + k3 * c1 * c1
    m2 = k1 * k2 + k1 * k3 * c2 * c2 + k2 * k3 * c1 * c1
    m3 = k1 * k2 * k3 + k1 * k3 * c2 - (k1 + k3 * c1 * c1) / 4.0
    return (m1, m2, m3)


def derive_tau(A: float, m: float, B: float, K: float, Ct: float, be: float, Vt: float, Dp: float,
               d: float) -> dict[str, float]:
    """tau1..tau5 (below eq. 29) from physical parameters; u_c in r/min (Dp in m^3/rev)."""
    dp = Dp / 60.0  # m^3/s per r/min
    four_be = 4.0 * be
    return {
        "tau1": -Ct * K / (A * dp),
        "tau2": -(four_be * A * A + four_be * Ct * B + Vt * K) / (four_be * A * dp),
        "tau3": -(four_be * Ct * m + Vt * B) / (four_be * A * dp),
        "tau4": -Ct * d / (A * dp),
        "tau5": Vt * m / (four_be * A * dp),
    }


def derive_theta(A: float, m: float, B: float, K: float, Ct: float, be: float, Vt: float, Dp: float,
                 d: float) -> dict[str, float]:
    """theta1..theta4 and d^ of eq. (9) (constant d); theta4 per r/min."""
    dp = Dp / 60.0
    vm = Vt * m
    four_be = 4.0 * be
    return {
        "theta1": -four_be * Ct * K / vm,
        "theta2": -(four_be * A * A + four_be * Ct * B + Vt * K) / vm,
        "theta3": -(four_be * Ct * m + Vt * B) / vm,
        "theta4": four_be * A * dp / vm,
        "d_hat": -four_be * Ct * d / vm,
    }


def derive_tau_bounds(ranges: Mapping[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
    """Min/max of every tau over all corners of the physical box (exact: each tau is monotone)."""
    lo = {n: math.inf for n in ESTIMATE_NAMES}
    hi = {n: -math.inf for n in ESTIMATE_NAMES}
    for corner in itertools.product(*(sorted(set(ranges[k])) for k in _PHYSICAL)):
        for n, v in derive_tau(*corner).items():
            lo[n] = min(lo[n], v)
            hi[n] = max(hi[n], v)
    return {n: check_bounds(n, lo[n], hi[n]) for n in ESTIMATE_NAMES}


def dead_zone_inverse_mv(ud_rpm: float, br_mv: float, bl_mv: float, mr: float, ml: float, e0_rpm: float) -> float:
    """Smooth dead-zone inverse (40)/(46) with phi_r, phi_l of (41): command in mV for u_d in r/min."""
    phi_r = 0.5 * (1.0 + math.tanh(ud_rpm / e0_rpm))
    return (ud_rpm / mr + br_mv) * phi_r + (ud_rpm / ml + bl_mv) * (1.0 - phi_r)


class Wang2022AbsmcDzLaw(ControlLaw):
    """Series controller of Wang et al. 2022 (Fig. 4): ABSMC (33), (35) then the dead-zone inverse (46).

    ``update`` reads x, v, a measured at t_k and returns the drive command (V) held
    over [t_k, t_k + dt]. Estimates of tick k give u_k; then the adaptation (35)
    takes one explicit Euler step, projected onto the boxes.
    """

    name = "wang2022_absmc_dz"
    required_signals = ("x_m", "v_m_s", "a_m_s2")
    command_name = "motor_command_V"
    command_limits = (-10.0, 10.0)

    def __init__(self, params: Wang2022Params | None = None) -> None:
        if params is None:
            params = Wang2022Params()
        if not isinstance(params, Wang2022Params):
            raise TypeError(f"params must be Wang2022Params, got {type(params).__name__}")
        self.params = params
        p = params
        self.command_limits = (-p.command_limit_v, p.command_limit_v)
        self._nominal = derive_tau(**p.physical_nominal())
        self._bounds = derive_tau_bounds(p.physical_ranges())
        self._lo = [self._bounds[n][0] for n in ESTIMATE_NAMES]
        self._hi = [self._bounds[n][1] for n in ESTIMATE_NAMES]
        self._rates = [1.0 / g for g in p.gamma]
        self._mean_slope = 0.5 * (p.dz_right_slope_rpm_mv + p.dz_left_slope_rpm_mv)
        self.reset()

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]) -> "Wang2022AbsmcDzLaw":
        return cls(Wang2022Params.from_mapping(mapping))

    def config_mapping(self) -> dict[str, Any]:
        return self.params.to_mapping()

    def reset(self) -> None:
        self._tau = [self._nominal[n] for n in ESTIMATE_NAMES]
        self.last_s = 0.0
        self.last_ud_rpm = 0.0

    def estimates(self) -> dict[str, float]:
        return dict(zip(ESTIMATE_NAMES, self._tau))

    def estimate_values(self) -> tuple[float, ...]:
        return tuple(self._tau)

    def estimate_bounds(self) -> dict[str, tuple[float, float]]:
        return dict(self._bounds)

    def nominal_estimates(self) -> dict[str, float]:
        return dict(self._nominal)

    def update(self, t_s: float, signals: Mapping[str, float], ref: ReferenceSample, dt_s: float) -> float:
        try:
            x1 = float(signals["x_m"])
            x2 = float(signals["v_m_s"])
            x3 = float(signals["a_m_s2"])
        except (KeyError, TypeError, ValueError):
            raise self._signal_error(signals) from None
        if not (math.isfinite(x1) and math.isfinite(x2) and math.isfinite(x3)):
            raise self._signal_error(signals)
        p = self.params
        k1, k2, k3, c1, c2 = p.k1_per_s, p.k2_per_s, p.k3_rpm_s2_per_m, p.c1_per_s2, p.c2_per_s
        xd, xd1, xd2, xd3 = ref.xd, ref.xd_dot, ref.xd_ddot, ref.xd_dddot

        e1 = x1 - xd                                   # (11)
        de1 = x2 - xd1                                 # (12)
        e2 = x2 - (xd1 - k1 * e1)                      # (13), (16)
        dx2d = xd2 - k1 * de1                          # (18)
        e3 = x3 - (dx2d - k2 * e2 - e1)                # (23), (24)
        de2 = x3 - dx2d                                # (19)
        dx3d = -k2 * de2 - de1 - k1 * x3 + xd3 + k1 * xd2
        s = c1 * e1 + c2 * e2 + e3                     # (26)
        w5 = c1 * de1 + c2 * de2 - dx3d                # regressor of tau5
        t1, t2, t3, t4, t5 = self._tau
        ud = -k3 * s - t5 * w5 - t1 * x1 - t2 * x2 - t3 * x3 - t4   # (33)
        if not math.isfinite(ud):
            raise self._signal_error(signals)

        # --- dead-zone inverse (46): u_d [r/min] -> v [mV] -> volts --------------------
        if p.dead_zone_inverse:
            v_mv = dead_zone_inverse_mv(ud, p.dz_right_break_mv, p.dz_left_break_mv,
                                        p.dz_right_slope_rpm_mv, p.dz_left_slope_rpm_mv, p.e0_rpm)
        else:
            v_mv = ud / self._mean_slope
        v_raw = 1e-3 * v_mv
        vmax = p.command_limit_v
        v = vmax if v_raw > vmax else (-vmax if v_raw < -vmax else v_raw)

        # --- adaptation (35), projected Euler step -------------------------------------
        if p.adaptation and (v == v_raw or p.adapt_when_saturated):
            r = self._rates
            regs = (x1, x2, x3, 1.0, w5)
            tau = self._tau
            lo, hi = self._lo, self._hi
            for i in range(5):
                val = tau[i] + dt_s * r[i] * s * regs[i]
                tau[i] = hi[i] if val > hi[i] else (lo[i] if val < lo[i] else val)
        self.last_s = s
        self.last_ud_rpm = ud
        return v
